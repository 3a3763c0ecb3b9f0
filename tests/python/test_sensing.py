"""Flying on what the vehicle has seen (contract v2, "Unknown environments, local sensing"): benchmark maps and
random mazes explored to their goals, the unreachable goal, the outputs, fleets sharing a map, bad input."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import hpfvva
import numpy as np
import pytest
from conftest import SCENARIOS, assert_bad_input
from hpfvva.scenario.load import parse_scenario
from hpfvva.scenario.maps import read_scen

MAPS = SCENARIOS / "maps"


def maze(map_file: Path, start, goal, tmp_path: Path, **sensing) -> hpfvva.Scenario:
    raw = {"name": map_file.stem, "world": {"dims": 2, "resolution": 0.5,
                                            "obstacles": [{"shape": "map", "file": str(map_file)}]},
           "vehicle": {"model": "spherical", "position": [*start, 0.0],
                       "state": {"v": 0.05, "theta": 1.5707963267948966}},
           "field": {"type": "harmonic", "goal": list(goal), "goal_radius": 0.5, "speed": 1.0},
           "controller": {"k_u": 4.0, "k_lambda": 4.0},
           "sensing": {"range": 3.0, "rate": 5.0, **sensing},
           "simulation": {"t_end": 400.0, "output_dt": 0.05, "goal_tolerance": 0.3, "stop_on_arrival": True}}
    return parse_scenario(raw, tmp_path / f"{map_file.stem}.toml")


def centre(x: int, y: int, height: int = 32) -> list[float]:
    return [x + 0.5, height - y - 0.5]


def check_arrived(res: hpfvva.RunResult, optimal: float | None = None) -> dict:
    """Arrived, never inside a true obstacle, after some replans. The flown path against a bound: with MovingAI's
    optimal (8-connected) length, at least the any-angle shortest path it allows (optimal / 1.0824, less the
    goal tolerance at each end); else (one route, a perfect maze) no shorter than the full-knowledge path."""
    s = res.summary()
    assert s["status"] == "converged", s["message"]
    assert s["min_clearance"] > 0  # never inside a true obstacle (that run would be `collided`)
    se = s["sensing"]
    assert se["replans"] >= 1 and 0 < se["known_fraction"] < 1
    if optimal is not None:
        # On a map with several routes the explored one can be shorter than eq. (2)'s on the whole map (a harmonic
        # path is not a shortest path): pick 3 flies 31.7 against 34.1. Nothing flies shorter than the shortest.
        assert se["path_length"] >= optimal / math.sqrt(4 - 2 * math.sqrt(2)) - 2 * 0.3  # 8-connected / any-angle
    else:
        assert se["flown_over_full_knowledge"] >= 0.95  # no shorter than the full-knowledge path (to the grid)
    return se


# MovingAI's own instances of random-32-32-10 (start and goal connected by construction), a spread of lengths.
SCEN = read_scen(MAPS / "random-32-32-10-random-1.scen")
PICKS = [SCEN[k] for k in (20, 150, 300, 450)]


@pytest.mark.parametrize("k", range(len(PICKS)))
def test_benchmark_instances_are_flown_to_their_goal_on_local_sensing(tmp_path, k):
    """The guarantee the paper relies on: unknown space taken as free, the known map only grows, so replanning
    cannot cycle; a reachable goal is reached, and never through a true obstacle."""
    inst = PICKS[k]
    check_arrived(hpfvva.run(maze(MAPS / "random-32-32-10.map", centre(*inst["start"]), centre(*inst["goal"]),
                                  tmp_path)), optimal=inst["optimal"])


def perfect_maze(cells: int, seed: int) -> list[str]:
    """A random perfect maze (depth-first carving: every cell reachable from every other) as MovingAI rows: a
    cells x cells lattice of 2 x 2 passages with walls one map cell thick."""
    rng = np.random.default_rng(seed)
    size = 3 * cells + 1
    grid = np.full((size, size), "@")
    seen = np.zeros((cells, cells), bool)
    stack = [(0, 0)]
    seen[0, 0] = True
    grid[1:3, 1:3] = "."
    while stack:
        r, c = stack[-1]
        nbrs = [(r + dr, c + dc) for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1))
                if 0 <= r + dr < cells and 0 <= c + dc < cells and not seen[r + dr, c + dc]]
        if not nbrs:
            stack.pop()
            continue
        nr, nc = nbrs[rng.integers(len(nbrs))]
        seen[nr, nc] = True
        r0, r1 = sorted((3 * r + 1, 3 * nr + 1))
        c0, c1 = sorted((3 * c + 1, 3 * nc + 1))
        grid[r0:r1 + 2, c0:c1 + 2] = "."  # the passage from one cell to the next, the wall between opened
        stack.append((nr, nc))
    return ["".join(row) for row in grid]


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_random_mazes_are_explored_to_their_goal(tmp_path, seed):
    """Random perfect mazes, walls unknown, a sensor range of a few grid cells (3 m at 0.5 m): every run
    arrives."""
    rows = perfect_maze(6, seed)
    size = len(rows)
    f = tmp_path / f"maze-{seed}.map"
    f.write_text(f"type octile\nheight {size}\nwidth {size}\nmap\n" + "\n".join(rows) + "\n")
    far = 3 * 5 + 2.0  # the centre of the far corner cell's passage, in map units
    se = check_arrived(hpfvva.run(maze(f, [2.0, size - 2.0], [far, size - far], tmp_path)))
    assert se["replans"] > 5


def test_a_goal_walled_off_is_reported_trapped_with_the_known_fraction(tmp_path):
    raw = {"name": "walled", "world": {"dims": 2, "lower": [0.0, 0.0], "upper": [10.0, 6.0], "resolution": 0.1,
                                       "obstacles": [{"shape": "box", "min": [6.0, 1.0], "max": [9.0, 1.4]},
                                                     {"shape": "box", "min": [6.0, 4.6], "max": [9.0, 5.0]},
                                                     {"shape": "box", "min": [6.0, 1.0], "max": [6.4, 5.0]},
                                                     {"shape": "box", "min": [8.6, 1.0], "max": [9.0, 5.0]}]},
           "vehicle": {"model": "spherical", "position": [1.0, 3.0, 0.0], "state": {"v": 0.05, "theta": 1.5708}},
           "field": {"type": "harmonic", "goal": [7.5, 3.0], "speed": 1.0},
           "controller": {"k_u": 4.0, "k_lambda": 4.0},
           "sensing": {"range": 1.5, "rate": 5.0},
           "simulation": {"t_end": 120.0, "output_dt": 0.05}}
    res = hpfvva.run(parse_scenario(raw, tmp_path / "walled.toml"))
    s = res.summary()
    assert s["status"] == "trapped"
    assert "unreachable" in s["message"] and "% of the grid known" in s["message"]
    se = s["sensing"]
    assert se["unreachable_at"] is not None and s["t_final"] < 120.0
    assert 0 < se["known_fraction"] < 1
    # the outputs: known-map.png, known_map.npz (what was seen is the truth), summary.json's sensing
    out = tmp_path / "out"
    res.write(out, plots=True)
    assert (out / "known-map.png").stat().st_size > 0
    z = np.load(out / "known_map.npz")
    state, truth = z["state"], z["truth"].astype(bool)
    assert state.shape == truth.shape == (101, 61)
    assert np.all(truth[state == 2]) and not np.any(truth[state == 1]) and (state == 2).any()
    assert np.all((z["seen_time"] >= 0) == (state > 0))
    assert float((state > 0).mean()) == pytest.approx(se["known_fraction"])
    assert z["flown"].shape == (len(res.runs[0].t), 2)
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary["sensing"]) >= {"replans", "known_fraction", "path_length", "replan_seconds"}


def test_unknown_as_obstacle_flies_only_through_what_was_seen(tmp_path):
    """unknown = "obstacle": a goal within sight is reached through seen free space; one beyond it is never
    connected to what was seen, and the run says so."""
    def room(goal, reach):
        raw = {"name": "room", "world": {"dims": 2, "lower": [0.0, 0.0], "upper": [10.0, 6.0], "resolution": 0.1,
                                         "obstacles": [{"shape": "sphere", "center": [6.5, 3.2], "radius": 0.8}]},
               "vehicle": {"model": "spherical", "position": [1.0, 3.0, 0.0], "state": {"v": 0.05, "theta": 1.5708}},
               "field": {"type": "harmonic", "goal": goal, "speed": 1.0},
               "controller": {"k_u": 4.0, "k_lambda": 4.0},
               "sensing": {"range": reach, "rate": 5.0, "unknown": "obstacle"},
               "simulation": {"t_end": 15.0, "output_dt": 0.05}}
        return hpfvva.run(parse_scenario(raw, tmp_path / "room.toml")).summary()

    near = room([4.0, 3.0], 4.0)
    assert near["status"] == "converged"
    far = room([9.0, 3.0], 2.0)
    assert far["status"] != "converged" and far["arrival_time"] is None
    assert "no seen free route leads to the goal" in far["message"]


def test_fleet_shares_what_it_sees(tmp_path):
    """Two vehicles that avoid each other (replanned around each other and around what they saw), with one map
    or one each."""
    base = {"world": {"dims": 2, "lower": [0.0, 0.0], "upper": [12.0, 8.0], "resolution": 0.1,
                      "obstacles": [{"shape": "box", "min": [5.0, 2.0], "max": [7.0, 6.0]}]},
            "simulation": {"t_end": 40.0, "output_dt": 0.05, "goal_tolerance": 0.3, "stop_on_arrival": True}}

    def fleet(share: bool) -> hpfvva.RunResult:
        vehicles = [{"name": n, "model": "spherical", "position": [1.0, y, 0.0], "radius": 0.3, "avoid": True,
                     "state": {"v": 0.05, "theta": 1.5708},
                     "field": {"type": "harmonic", "goal": [11.0, y], "speed": 1.0},
                     "controller": {"k_u": 4.0, "k_lambda": 4.0}} for n, y in (("a", 1.0), ("b", 7.0))]
        raw = {**base, "name": f"fleet-{share}", "vehicles": vehicles,
               "sensing": {"range": 2.0, "rate": 5.0, "share": share}}
        return hpfvva.run(parse_scenario(raw, tmp_path / "fleet.toml"))

    shared, own = fleet(True), fleet(False)
    assert shared.status == own.status == "converged"
    assert shared.runs[0].sensing.known_map is shared.runs[1].sensing.known_map
    assert own.runs[0].sensing.known_map is not own.runs[1].sensing.known_map
    each = [np.asarray(r.sensing.known_map.state) > 0 for r in own.runs]
    assert (each[0] & ~each[1]).any() and (each[1] & ~each[0]).any()  # each saw what the other did not
    out = tmp_path / "own"
    own.write(out, plots=False)
    assert (out / "known_map-a.npz").exists() and (out / "known_map-b.npz").exists()
    out = tmp_path / "shared"
    shared.write(out, plots=False)
    assert (out / "known_map.npz").exists() and set(shared.summary()["sensing"]) == {"a", "b"}


BAD = {
    "fov": ("fov = 400.0", ["[sensing]", "fov", "(0, 360]"]),
    "fov zero": ("fov = 0.0", ["[sensing]", "fov", "(0, 360] degrees, got 0"]),
    "range": ("range = 0.0", ["[sensing]", "range", "positive"]),
    "unknown": ('unknown = "maybe"', ["[sensing]", "unknown", "free"]),
    "share alone": ("share = true", ["[sensing]", "share", "several vehicles"]),
    "rate": ("rate = -5.0", ["[sensing]", "rate", "positive"]),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_sensing_input_is_one_line(tmp_path, case):
    line, needles = BAD[case]
    key = line.split(" =")[0]
    text = (SCENARIOS / "sensing" / "maze-explore.toml").read_text()
    text = re.sub(rf"(?m)^{key} = .*$", "", text).replace("[sensing]", f"[sensing]\n{line}")
    text = text.replace("../maps/maze-32-32-2.map", str(MAPS / "maze-32-32-2.map"))
    path = tmp_path / "s.toml"
    path.write_text(text)
    assert_bad_input(path, needles)


def test_sensing_needs_a_world_and_a_harmonic_field(cli, tmp_path):
    text = (SCENARIOS / "wind" / "crosswind-line.toml").read_text() + "\n[sensing]\nrange = 2.0\n"
    path = tmp_path / "s.toml"
    path.write_text(text)
    res = cli("run", str(path), "-o", str(tmp_path / "out"))
    assert res.returncode == 2 and len(res.stderr.strip().splitlines()) == 1, res.stderr
    assert "[sensing]" in res.stderr and "[world]" in res.stderr
    text = (SCENARIOS / "wind" / "two-routes-drift.toml").read_text() + "\n[sensing]\nrange = 2.0\n"
    path.write_text(text.replace("two-routes-wind.npz", str(SCENARIOS / "wind" / "two-routes-wind.npz")))
    with pytest.raises(hpfvva.ScenarioError, match=r"\[field\] type: .*harmonic field"):
        hpfvva.load_scenario(path)


def test_an_open_boundary_needs_unknown_space_taken_as_obstacle(cli, tmp_path):
    # Eq. (1) with zero flux outside and nothing seen has V = 1 nowhere: a constant field, no direction to fly
    # (a vehicle flew noise for a million CVODE steps a simulated second before this was refused).
    text = (SCENARIOS / "sensing" / "maze-explore.toml").read_text()
    text = text.replace("../maps/maze-32-32-2.map", str(MAPS / "maze-32-32-2.map"))
    text = text.replace("[world]", '[world]\nboundary = "open"', 1)
    path = tmp_path / "s.toml"
    path.write_text(re.sub(r'(?m)^unknown = .*$', "", text))
    res = cli("run", str(path), "-o", str(tmp_path / "out"))
    assert res.returncode == 2 and len(res.stderr.strip().splitlines()) == 1, res.stderr
    assert "[sensing] unknown" in res.stderr and 'boundary = "open"' in res.stderr
    assert not (tmp_path / "out").exists()
    path.write_text(re.sub(r'(?m)^unknown = .*$', "", text).replace("[sensing]", '[sensing]\nunknown = "obstacle"'))
    assert hpfvva.load_scenario(path).sensing.unknown == "obstacle"
