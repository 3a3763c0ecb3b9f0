"""The Python API on the harmonic planner: mazes, image maps, sampling the field anywhere."""

from __future__ import annotations

import math

import hpfvva
import numpy as np
import pytest
from conftest import assert_bad_input
from PIL import Image


def maze_scenario(tmp_path, n_walls: int, cells: int, formulation: str = "scaled"):
    """A zig-zag maze on the unit square (the docs/paper.md, pitfall 7 construction), as a scenario file."""
    h = 1.0 / cells
    lines = [f'name = "maze{n_walls}"', "[world]", "dims = 2", "lower = [0.0, 0.0]", "upper = [1.0, 1.0]",
             f"resolution = {h!r}"]
    gap = 0.12
    for w in range(n_walls):
        y = (w + 1) / (n_walls + 1)
        x0, x1 = (-0.0, 1.0 - gap) if w % 2 == 0 else (gap, 1.0)
        lines += ["[[world.obstacles]]", 'shape = "box"', f"min = [{x0!r}, {y - h!r}]", f"max = [{x1!r}, {y + h!r}]"]
    lines += ["[field]", 'type = "harmonic"', f"goal = [0.5, {1 - 0.5 / (n_walls + 1)!r}]", f"goal_radius = {3 * h!r}",
              f'formulation = "{formulation}"', "[vehicle]", 'model = "spherical"',
              f"position = [0.5, {0.5 / (n_walls + 1)!r}, 0.0]"]
    path = tmp_path / f"maze{n_walls}-{formulation}.toml"
    path.write_text("\n".join(lines) + "\n")
    return hpfvva.load_scenario(path)


@pytest.mark.parametrize("walls,cells", [(4, 128), (16, 512)])
def test_maze_has_no_flat_cells_and_reaches(tmp_path, walls, cells):
    p = hpfvva.plan(maze_scenario(tmp_path, walls, cells))
    s = p.summary()
    assert s["flat_cells"] == 0
    assert s["status"] == "reached"
    # The information is far below double precision: V itself rounds to 1 there.
    assert s["solver"]["min_log_attraction"] < math.log(1e-30)
    if walls == 16:
        assert s["solver"]["min_log_attraction"] < math.log(1e-308)


def test_printed_formulation_goes_flat_on_the_maze(tmp_path):
    # Eq. (1) as printed (V = 1 on walls, 0 at the goal, in double): most of the maze has no direction,
    # which flat_cells must report (docs/paper.md, pitfall 7), and the path cannot arrive.
    p = hpfvva.plan(maze_scenario(tmp_path, 4, 128, "direct"))
    s = p.summary()
    assert s["flat_cells"] > 0.4 * s["reachable_cells"]
    assert s["status"] == "not_reached"
    assert s["message"]


def test_field_sampling_matches_finite_differences(tmp_path, scenarios_dir):
    sc = hpfvva.load_scenario(scenarios_dir / "room-3d.toml")
    p = hpfvva.plan(sc)
    f = p.field
    # At free interior nodes away from walls, the direction is that of the central-difference gradient
    # of ln(1 - V) (an independent estimate from the node values).
    lw = f.log_attraction
    rng = np.random.default_rng(0)
    free = np.argwhere(f.kind == 0)
    free = free[np.all((free > 2) & (free < np.array(f.kind.shape) - 3), axis=1)]
    picked = free[rng.choice(len(free), 200, replace=False)]
    steps = [s * e for e in np.eye(3, dtype=int) for s in (-1, 1)]
    ok_nodes = [i for i in picked if all(f.kind[tuple(i + st)] == 0 for st in steps)]
    assert len(ok_nodes) > 100
    idx = np.array(ok_nodes)
    grad = np.stack([(lw[tuple((idx + e).T)] - lw[tuple((idx - e).T)]) for e in np.eye(3, dtype=int)], axis=1)
    grad /= np.linalg.norm(grad, axis=1, keepdims=True)
    pts = f.lower + idx * f.spacing
    d, ok = f.direction(pts)
    assert ok.all()
    cosines = np.sum(d * grad, axis=1)
    assert np.median(cosines) > 0.999
    assert cosines.min() > 0.95
    # Reference velocity: speed times the ramp, along the direction.
    sample = f.sample(pts)
    speed = np.linalg.norm(sample["reference_velocity"], axis=1)
    dist = np.linalg.norm(pts - sc.field.goal, axis=1)
    assert np.allclose(speed, sc.field.speed * np.minimum(1, dist / sc.field.slow_radius))
    assert np.all(sample["potential"] <= 1.0) and np.all(sample["potential"] >= 0.0)


def test_image_map_path_avoids_dark_pixels(tmp_path):
    img = np.full((60, 100), 255, np.uint8)
    img[0:42, 30:36] = 0
    img[18:60, 62:68] = 0
    Image.fromarray(img).save(tmp_path / "map.png")
    (tmp_path / "img.toml").write_text("""
[world]
dims = 2
lower = [0.0, 0.0]
upper = [10.0, 6.0]
resolution = 0.05
[[world.obstacles]]
shape = "image"
file = "map.png"
[field]
type = "harmonic"
goal = [9.0, 3.0]
[vehicle]
model = "spherical"
position = [1.0, 3.0, 0.0]
""")
    p = hpfvva.plan(hpfvva.load_scenario(tmp_path / "img.toml"))
    assert p.status == "reached"
    # Independent check on the pixel grid: no path point lies in a dark pixel (row 0 at y = upper).
    cols = np.floor(p.path[:, 0] / 0.1).astype(int)
    rows = np.floor((6.0 - p.path[:, 1]) / 0.1).astype(int)
    assert np.all(img[rows.clip(0, 59), cols.clip(0, 99)] == 255)
    # The path threads both gaps: the first wall (x 3.0-3.6) covers y >= 1.8, the second (x 6.2-6.8) y <= 4.2.
    y_at = np.interp([3.3, 6.5], p.path[:, 0], p.path[:, 1])
    assert y_at[0] < 1.8 and y_at[1] > 4.2


def test_open_boundary_and_unreachable(tmp_path):
    (tmp_path / "open.toml").write_text("""
[world]
dims = 2
lower = [0.0, 0.0]
upper = [6.0, 6.0]
resolution = 0.1
boundary = "open"
[[world.obstacles]]
shape = "box"
min = [2.5, 0.0]
max = [3.5, 5.0]
[field]
type = "harmonic"
goal = [5.0, 1.0]
[vehicle]
model = "spherical"
position = [1.0, 1.0, 0.0]
""")
    p = hpfvva.plan(hpfvva.load_scenario(tmp_path / "open.toml"))
    assert p.status == "reached"
    assert p.path[:, 1].max() > 5.0  # over the top of the wall
    text = (tmp_path / "open.toml").read_text().replace("max = [3.5, 5.0]", "max = [3.5, 6.0]")
    (tmp_path / "closed.toml").write_text(text)
    p = hpfvva.plan(hpfvva.load_scenario(tmp_path / "closed.toml"))
    assert p.status == "not_reached"
    assert "not connected" in p.summary()["message"]
    assert p.path.shape[0] == 1


def test_an_open_world_without_obstacles_is_refused_in_one_line(tmp_path, cli):
    # Eq. (1) sets V = 1 on the obstacles only: an open world without any would plan a constant field (before
    # this check the path integrator took 203,735 steps on it and reported 1,668 flat cells of 1,681).
    text = """name = "open-empty"
[world]
dims = 2
lower = [0.0, 0.0]
upper = [10.0, 10.0]
resolution = 0.25
boundary = "open"
[field]
type = "harmonic"
goal = [8.0, 8.0]
[vehicle]
model = "spherical"
position = [1.0, 1.0, 0.0]
"""
    (tmp_path / "open.toml").write_text(text)
    assert_bad_input(tmp_path / "open.toml", ["[world] boundary", "no obstacles", "constant field"])
    r = cli("plan", str(tmp_path / "open.toml"), "-o", str(tmp_path / "out"))
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and not (tmp_path / "out").exists()
    # With an obstacle, or with the closed boundary (V = 1 on the walls), the same world plans.
    (tmp_path / "walled.toml").write_text(text.replace('boundary = "open"', 'boundary = "obstacle"'))
    assert hpfvva.plan(hpfvva.load_scenario(tmp_path / "walled.toml")).status == "reached"
    # A post off the diagonal: on it the start would sit on the saddle's line behind the post (by symmetry).
    (tmp_path / "post.toml").write_text(text + '[[world.obstacles]]\nshape = "sphere"\ncenter = [6.0, 3.0]\n'
                                               'radius = 1.0\n')
    assert hpfvva.plan(hpfvva.load_scenario(tmp_path / "post.toml")).status == "reached"


def test_one_way_corridor_is_taken_with_its_direction_and_refused_against_it(scenarios_dir):
    fwd = hpfvva.plan(hpfvva.load_scenario(scenarios_dir / "one-way-forward.toml"))
    back = hpfvva.plan(hpfvva.load_scenario(scenarios_dir / "one-way-against.toml"))
    assert fwd.status == "reached" and back.status == "reached"

    def y_at_wall(path):  # where the path crosses the wall's plane x = 5
        i = np.argmax(np.diff(np.sign(path[:, 0] - 5.0)) != 0)
        return path[i, 1]

    assert 1.0 < y_at_wall(fwd.path) < 2.0  # through the one-way corridor
    assert y_at_wall(back.path) > 4.5  # around through the wide gap
    d_f, d_b = fwd.summary()["directional"], back.summary()["directional"]
    # With the trip, the iteration ends in the 2-cycle on a few nodes that docs/paper.md, pitfall 9 measured; it is
    # detected and reported, not iterated forever.
    assert d_f["status"] == "cycle" and d_f["cycle_period"] == 2 and d_f["changed_nodes"] <= 4
    # Against the trip, most of the corridor's nodes end up at sigma_backward; with it, few do.
    assert d_b["backward_nodes"] > 0.8 * d_b["region_nodes"]
    assert d_f["backward_nodes"] < 0.2 * d_f["region_nodes"]
    assert fwd.summary()["flat_cells"] == 0 and back.summary()["flat_cells"] == 0
    # Where the pattern still moves is reported, and it lies in the one-way corridor (box 4..6 x 1..2).
    for d in (d_f, d_b):
        if d["status"] != "settled":
            lo, hi = np.array(d["changed_box"])
            assert np.all(lo >= [4.0 - 1e-9, 1.0 - 1e-9]) and np.all(hi <= [6.0 + 1e-9, 2.0 + 1e-9])
            assert np.all(lo <= hi)


def test_weighted_planner_detours_around_low_fitness_and_never_enters_zero_fitness(scenarios_dir, tmp_path):
    text = (scenarios_dir / "weighted-detour.toml").read_text()
    p = hpfvva.plan(hpfvva.load_scenario(scenarios_dir / "weighted-detour.toml"))
    assert p.status == "reached" and p.summary()["flat_cells"] == 0
    inside = (p.path[:, 0] > 3.0) & (p.path[:, 0] < 7.0) & (p.path[:, 1] < 4.6)
    assert not inside.any()  # the long bright detour, not the short dark crossing
    assert p.summary()["path_length"] > 10.0
    # With a uniform fitness the same trip is (close to) the straight line.
    (tmp_path / "flat.toml").write_text(text.replace("value = 0.05", "value = 1.0"))
    flat = hpfvva.plan(hpfvva.load_scenario(tmp_path / "flat.toml"))
    assert flat.summary()["path_length"] < 8.3
    # beta = 0: the region drops out of the problem and the path never enters it.
    (tmp_path / "zero.toml").write_text(text.replace("value = 0.05", "value = 0.0"))
    z = hpfvva.plan(hpfvva.load_scenario(tmp_path / "zero.toml"))
    assert z.status == "reached"
    assert z.summary()["weighted"]["excluded_cells"] > 0
    inside = (z.path[:, 0] >= 3.0) & (z.path[:, 0] <= 7.0) & (z.path[:, 1] <= 4.6)
    assert not inside.any()
    assert z.summary()["min_clearance"] > 0  # measured to the beta = 0 region as given
