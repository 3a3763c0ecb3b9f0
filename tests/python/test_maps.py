"""Maps made by other tools (contract v2, "Maps made by other tools"), on real maps others made: the TurtleBot3
world (ROS map_server, with unknown space), MovingAI benchmark maps and their .scen file, and OctoMap's geb079.bt.
Every check is against the map file itself, read here independently of the loader where the format allows
(PGM pixels by Pillow, MovingAI characters by hand)."""

from __future__ import annotations

import math
from pathlib import Path

import hpfvva
import numpy as np
import pytest
from hpfvva.scenario.load import parse_scenario
from hpfvva.scenario.maps import FREE, OCCUPIED, UNKNOWN, classify_ros, read_scen
from hypothesis import given, settings
from hypothesis import strategies as st
from PIL import Image

MAPS = Path(__file__).resolve().parents[2] / "scenarios" / "maps"
TB3 = MAPS / "turtlebot3_world.yaml"
TB3_PGM = MAPS / "turtlebot3_world.pgm"
TB3_ORIGIN = np.array([-10.0, -10.0])
TB3_RES = 0.05


def scenario(tmp_path: Path, world: dict, start, goal, name="m", **extra) -> hpfvva.Scenario:
    raw = {"name": name, "command": "plan", "world": world,
           "vehicle": {"model": "spherical", "position": list(start)},
           "field": {"type": "harmonic", "goal": list(goal)}, **extra}
    return parse_scenario(raw, tmp_path / f"{name}.toml")


def tb3_world(resolution=0.05, **ob) -> dict:
    return {"dims": 2, "resolution": resolution, "obstacles": [{"shape": "map", "file": str(TB3), **ob}]}


def tb3_pixels() -> np.ndarray:
    return np.asarray(Image.open(TB3_PGM), dtype=float)


def pixel_of(points: np.ndarray, origin: np.ndarray, res: float, rows: int) -> tuple[np.ndarray, np.ndarray]:
    """(row, col) of the map pixel holding each x-y point (row 0 at the top)."""
    col = np.floor((points[:, 0] - origin[0]) / res).astype(int)
    row = rows - 1 - np.floor((points[:, 1] - origin[1]) / res).astype(int)
    return row, col


def dense(path: np.ndarray, step: float) -> np.ndarray:
    """The polyline sampled every `step` or closer (its vertices included)."""
    out = [path[:1]]
    for a, b in zip(path[:-1], path[1:], strict=True):
        n = max(1, math.ceil(np.linalg.norm(b - a) / step))
        out.append(a + (b - a) * (np.arange(1, n + 1) / n)[:, None])
    return np.concatenate(out)


# ---- ROS map_server ---------------------------------------------------------------------------------------------


def test_turtlebot3_cells_are_classified_as_map_server_defines_them(tmp_path):
    # map.yaml: occupied_thresh 0.65, free_thresh 0.196, negate 0, mode trinary (the default)
    sc = scenario(tmp_path, tb3_world(), [-2.0, -0.5, 0.0], [1.5, 0.5])
    state = sc.world.obstacles[0].data.state
    v = tb3_pixels()
    p = (255.0 - v) / 255.0
    assert np.array_equal(state == OCCUPIED, p > 0.65)
    assert np.array_equal(state == FREE, p < 0.196)
    assert np.array_equal(state == UNKNOWN, (p >= 0.196) & (p <= 0.65))
    assert (state == UNKNOWN).sum() > 0.5 * state.size  # the map's grey 205 outside the arena


def test_world_bounds_default_to_the_map_extent_rounded_outward(tmp_path):
    # 384 px x 0.05 m = 19.2 m: 0.07 does not divide it; the world is rounded outward to whole cells
    sc = scenario(tmp_path, tb3_world(0.07), [-2.0, -0.5, 0.0], [1.5, 0.5])
    assert np.allclose(sc.world.lower, TB3_ORIGIN)
    cells = np.round((sc.world.upper - sc.world.lower) / 0.07)
    assert np.allclose(sc.world.lower + cells * 0.07, sc.world.upper)
    assert np.all(sc.world.upper >= TB3_ORIGIN + 19.2 - 1e-9)
    assert np.all(sc.world.upper < TB3_ORIGIN + 19.2 + 0.07)
    p = hpfvva.plan(sc)
    assert p.summary()["status"] == "reached"


@pytest.mark.parametrize("resolution", [0.05, 0.1, 0.07])
def test_a_grid_cell_is_an_obstacle_when_any_occupied_or_unknown_map_cell_overlaps_it(tmp_path, resolution):
    sc = scenario(tmp_path, tb3_world(resolution), [-2.0, -0.5, 0.0], [1.5, 0.5])
    p = hpfvva.plan(sc)
    obstacle = np.asarray(p.field.obstacle).astype(bool).reshape(p.field.kind.shape[:2])
    lower, h = np.asarray(p.field.lower)[:2], p.field.spacing
    v = tb3_pixels()
    blocked = (255.0 - v) / 255.0 >= 0.196  # every pixel occupied or unknown (the default unknown = "obstacle")
    rows = v.shape[0]
    must = np.zeros_like(obstacle)
    # node (i, j) at lower + (i, j) h; its cell is the square of side h around it. A pixel overlaps the cell when
    # the open boxes intersect: |node - pixel centre| < (h + r) / 2 on both axes.
    half = 0.5 * (h + TB3_RES) - 1e-9
    for r, c in np.argwhere(blocked):
        cx, cy = TB3_ORIGIN[0] + (c + 0.5) * TB3_RES, TB3_ORIGIN[1] + (rows - r - 0.5) * TB3_RES
        i0, i1 = math.ceil((cx - half - lower[0]) / h), math.floor((cx + half - lower[0]) / h)
        j0, j1 = math.ceil((cy - half - lower[1]) / h), math.floor((cy + half - lower[1]) / h)
        must[max(i0, 0): i1 + 1, max(j0, 0): j1 + 1] = True
    assert not np.any(must & ~obstacle), f"{np.sum(must & ~obstacle)} overlapped cells left free"


@pytest.mark.parametrize("unknown", ["obstacle", "free"])
def test_turtlebot3_plans_never_cross_occupied_and_by_default_unknown_cells(tmp_path, unknown):
    # From inside the arena to outside it: only through unknown space, so refused by default
    sc = scenario(tmp_path, tb3_world(0.05, unknown=unknown), [-2.0, -0.5, 0.0], [1.5, 0.5])
    p = hpfvva.plan(sc)
    assert p.summary()["status"] == "reached"
    assert p.summary()["flat_cells"] == 0
    state = sc.world.obstacles[0].data.state
    row, col = pixel_of(dense(p.path, 0.01), TB3_ORIGIN, TB3_RES, state.shape[0])
    cells = state[row, col]
    assert not np.any(cells == OCCUPIED)
    if unknown == "obstacle":
        assert np.all(cells == FREE)


def test_unknown_space_is_not_planned_through_unless_asked(tmp_path):
    # (7, 7) and (-7, -7) lie in the map's unknown grey outside the walled arena
    with pytest.raises(hpfvva.ScenarioError, match=r"\[field\] goal: lies in an unknown cell of the map"):
        hpfvva.plan(scenario(tmp_path, tb3_world(0.1), [-2.0, -0.5, 0.0], [7.0, 7.0]))
    p = hpfvva.plan(scenario(tmp_path, tb3_world(0.1, unknown="free"), [-7.0, -7.0, 0.0], [7.0, 7.0]))
    assert p.summary()["status"] == "reached"
    # the arena's occupied walls enclose it: no way out even through free unknown space
    p = hpfvva.plan(scenario(tmp_path, tb3_world(0.1, unknown="free"), [-2.0, -0.5, 0.0], [7.0, 7.0]))
    assert p.summary()["status"] == "not_reached"


def _map_server_pixel(v: float, alpha: float | None, occ: float, free: float, negate: bool, mode: str) -> int:
    """ROS 1 map_server's image_loader.cpp, one pixel at a time (value -1 unknown, 0 free, 100 occupied, else
    scaled), for comparison with the vectorized reader."""
    color = 255.0 - v if negate else v
    if mode == "raw":
        return int(round(color)) if round(color) <= 100 else -1
    p = (255.0 - color) / 255.0
    if p > occ:
        return 100
    if p < free:
        return 0
    if mode == "trinary" or (alpha is not None and alpha < 1.0):
        return -1
    return 1 + int(98 * (p - free) / (occ - free))


@settings(max_examples=60, deadline=None)
@given(pixels=st.lists(st.integers(0, 255), min_size=1, max_size=64),
       alphas=st.lists(st.sampled_from([0, 255]), min_size=64, max_size=64),
       occ=st.floats(0.3, 1.0), free=st.floats(0.0, 0.3), negate=st.booleans(),
       mode=st.sampled_from(["trinary", "scale", "raw"]), with_alpha=st.booleans())
def test_ros_classification_matches_map_server_pixel_by_pixel(pixels, alphas, occ, free, negate, mode, with_alpha):
    v = np.array(pixels, dtype=float)
    a = np.array(alphas[: len(pixels)], dtype=float) if with_alpha else None
    state = classify_ros(v, a, occ, free, negate, mode)
    for k, value in enumerate(pixels):
        ref = _map_server_pixel(value, None if a is None else a[k], occ, free, negate, mode)
        if mode == "raw":
            want = UNKNOWN if ref == -1 else (OCCUPIED if ref > occ * 100 else FREE)
        else:
            want = UNKNOWN if ref == -1 else (OCCUPIED if ref == 100 else FREE)
        assert state[k] == want, (value, ref)


def _yaml_map(tmp_path: Path, text: str, image: bool = True) -> Path:
    if image:
        Image.fromarray(np.array([[0, 254], [205, 254]], dtype=np.uint8)).save(tmp_path / "m.pgm")
    (tmp_path / "m.yaml").write_text(text)
    return tmp_path / "m.yaml"


@pytest.mark.parametrize(("text", "image", "says"), [
    ("image: m.pgm\norigin: [0, 0, 0]\n", True, "missing required key 'resolution'"),
    ("image: gone.pgm\nresolution: 0.5\norigin: [0, 0, 0]\n", True, "not found"),
    ("image: m.pgm\nresolution: 0.5\norigin: [0, 0, 0]\nmode: binary\n", True, "mode must be one of"),
    ("image: m.pgm\nresolution: 0.5\norigin: [0, 0, 0]\noccupied_thresh: 1.5\n", True, "occupied_thresh must lie"),
    ("image: m.pgm\nresolution: -1\norigin: [0, 0, 0]\n", True, "resolution must be positive"),
    ("image: [m.pgm\n", True, "not valid YAML"),
    ("image: m.pgm\nresolution: 0.5\norigin: [0, 0]\n", True, "origin must be [x, y, yaw]"),
])
def test_bad_ros_maps_are_one_line_exit_2_naming_file_table_and_key(cli, tmp_path, text, image, says):
    yaml = _yaml_map(tmp_path, text, image)
    toml = tmp_path / "s.toml"
    toml.write_text(f'name = "s"\ncommand = "plan"\n[world]\ndims = 2\nresolution = 0.5\n'
                    f'[[world.obstacles]]\nshape = "map"\nfile = "{yaml}"\n'
                    '[vehicle]\nmodel = "spherical"\nposition = [0.2, 0.2, 0]\n'
                    '[field]\ntype = "harmonic"\ngoal = [0.8, 0.8]\n')
    res = cli("plan", str(toml), "-o", str(tmp_path / "out"))
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in res.stderr
    assert f"{toml}: [world.obstacles.0] file:" in lines[0] and says in lines[0]
    assert not (tmp_path / "out").exists()


# ---- a nonzero origin yaw (issue 33): the map turned about its origin, exactly -------------------------------------


def _turned_tb3(tmp_path: Path, yaw: str, origin=(9.2, -10.0), pixels=None, name="t") -> Path:
    """The TurtleBot3 map (or `pixels`) with origin [x, y, yaw] as map_server reads it."""
    image = tmp_path / f"{name}.pgm"
    Image.fromarray((tb3_pixels() if pixels is None else pixels).astype(np.uint8)).save(image)
    text = TB3.read_text().replace("turtlebot3_world.pgm", image.name)
    text = text.replace("origin: [-10.000000, -10.000000, 0.000000]", f"origin: [{origin[0]}, {origin[1]}, {yaw}]")
    (tmp_path / f"{name}.yaml").write_text(text)
    return tmp_path / f"{name}.yaml"


def _turn(points, origin, yaw: float) -> np.ndarray:
    """Map-frame points (relative to nothing: absolute, the map placed at `origin`) turned about it."""
    p = np.asarray(points, dtype=float) - origin
    c, s = math.cos(yaw), math.sin(yaw)
    return np.column_stack([origin[0] + c * p[:, 0] - s * p[:, 1], origin[1] + s * p[:, 0] + c * p[:, 1]])


def test_a_quarter_turned_map_plans_as_its_image_turned_with_numpy(tmp_path):
    # map_server's origin yaw pi/2 about (9.2, -10) against the pixels turned by numpy.rot90 at yaw 0: the box the
    # turned map covers is x -10 .. 9.2, y -10 .. 9.2, the same for both, and so is the world's grid
    turned = _turned_tb3(tmp_path, "1.5707963267948966")
    rot90 = _turned_tb3(tmp_path, "0.0", origin=(9.2 - 19.2, -10.0), pixels=np.rot90(tb3_pixels()), name="r")
    # TB3's start and goal (map frame, origin -10, -10), placed where the turn puts them
    start, goal = _turn(np.array([[-2.0, -0.5], [1.5, 0.5]]) - TB3_ORIGIN + [9.2, -10.0], [9.2, -10.0], math.pi / 2)
    plans = []
    for yaml in (turned, rot90):
        world = {"dims": 2, "resolution": 0.05, "obstacles": [{"shape": "map", "file": str(yaml)}]}
        sc = scenario(tmp_path, world, [*start, 0.0], goal, name=yaml.stem)
        assert np.allclose(sc.world.lower, [-10.0, -10.0], atol=1e-9) and np.allclose(sc.world.upper, [9.2, 9.2])
        plans.append(hpfvva.plan(sc))
    a, b = plans
    assert a.summary()["status"] == b.summary()["status"] == "reached"
    assert np.array_equal(np.asarray(a.field.kind), np.asarray(b.field.kind))
    assert np.array_equal(np.asarray(a.field.potential), np.asarray(b.field.potential))  # the same W, bit for bit
    # the paths to the path integrator's tolerance (its steps see the map's distances, equal to rounding)
    assert len(a.path) == len(b.path) and np.allclose(a.path, b.path, atol=1e-4, rtol=0)
    assert a.result.path.length == pytest.approx(b.result.path.length, rel=1e-5)


def test_a_turned_map_keeps_the_path_out_of_its_turned_cells_and_says_where_it_lies(tmp_path, cli):
    rng = np.random.default_rng(4)
    pixels = np.full((40, 60), 254.0)
    for _ in range(14):  # blocks of occupied pixels
        r, c = rng.integers(0, 36), rng.integers(0, 54)
        pixels[r:r + 4, c:c + 6] = 0.0
    origin, yaw = np.array([1.0, -2.0]), 0.5
    yaml = _turned_tb3(tmp_path, repr(yaw), origin=tuple(origin), pixels=pixels)
    # hpfvva map info: the box around the turned corners, the yaw, and free points in free turned cells
    res = cli("map", "info", str(yaml))
    assert res.returncode == 0, res.stderr
    corners = _turn(origin + np.array([[0, 0], [3.0, 0], [3.0, 2.0], [0, 2.0]]), origin, yaw)
    lo, hi = corners.min(axis=0), corners.max(axis=0)
    assert f"x {lo[0]:.6g} .. {hi[0]:.6g}, y {lo[1]:.6g} .. {hi[1]:.6g}" in res.stdout, res.stdout
    assert "turned by its origin yaw 0.5 rad" in res.stdout
    from hpfvva.map_info import info

    d = info(yaml)

    def state_at(points):  # the pixel under each point, found by turning it back here
        q = _turn(points, origin, -yaw)
        row, col = pixel_of(q, origin, 0.05, 40)
        inside = (row >= 0) & (row < 40) & (col >= 0) & (col < 60)
        return np.where(inside, pixels[np.clip(row, 0, 39), np.clip(col, 0, 59)], -1.0)

    free = np.array(d["free_points"])
    assert len(free) >= 2 and np.all(state_at(free) == 254.0)
    # a plan between two of them stays out of every turned occupied pixel
    world = {"dims": 2, "resolution": 0.025, "obstacles": [{"shape": "map", "file": str(yaml)}]}
    p = hpfvva.plan(scenario(tmp_path, world, [*free[0], 0.0], free[1]))
    assert p.summary()["status"] == "reached"
    pts = dense(p.path[:, :2], 0.005)
    got = state_at(pts)  # free pixels, or the free world outside the turned map (its box's corners)
    assert np.all(got != 0.0) and np.any(got == 254.0), np.unique(got, return_counts=True)
    # a start in an occupied pixel, or in the map's box but outside the turned map (no map there: free world)
    r, c = np.argwhere(pixels == 0.0)[0]
    inside = _turn(origin + [[(c + 0.5) * 0.05, (39 - r + 0.5) * 0.05]], origin, yaw)[0]
    with pytest.raises(hpfvva.ScenarioError, match="lies inside an obstacle"):
        hpfvva.plan(scenario(tmp_path, world, [*inside, 0.0], free[1]))


def test_the_bundled_turned_turtlebot3_plan_is_the_plan_turned(scenarios_dir):
    # scenarios/turtlebot3-turned.toml: the TurtleBot3 map turned by 0.5 rad about its origin, start and goal with
    # it. The grid does not turn, so the plans agree to about a grid cell, not to rounding.
    turned = hpfvva.plan(hpfvva.load_scenario(scenarios_dir / "turtlebot3-turned.toml"))
    plain = hpfvva.plan(hpfvva.load_scenario(scenarios_dir / "turtlebot3-world.toml"))
    back = _turn(turned.path[:, :2], TB3_ORIGIN, -0.5)
    gaps = np.min(np.linalg.norm(back[:, None, :] - dense(plain.path[:, :2], 0.005)[None, :, :], axis=2), axis=1)
    assert turned.summary()["status"] == "reached" and gaps.max() < 0.05, gaps.max()
    assert turned.result.path.length == pytest.approx(plain.result.path.length, rel=0.01)


@settings(max_examples=60, deadline=None)
@given(yaw=st.floats(-20.0, 20.0), x0=st.floats(-50, 50), y0=st.floats(-50, 50), rows=st.integers(1, 40),
       cols=st.integers(1, 40), res=st.floats(0.01, 2.0))
def test_any_yaw_turns_the_map_about_its_origin_and_its_box_holds_it(yaw, x0, y0, rows, cols, res):
    from hpfvva.scenario.maps import MapData

    lower = np.array([x0, y0])
    d = MapData("ros", np.zeros((rows, cols), np.uint8), lower, lower + [cols * res, rows * res], res, [],
                math.remainder(yaw, 2 * math.pi))
    corners = lower + np.array([[0, 0], [cols, 0], [cols, rows], [0, rows]]) * res
    turned = _turn(corners, lower, yaw)  # the test's own rotation
    assert np.allclose(d.to_world(corners), turned, atol=1e-9)
    assert np.allclose(d.to_map(turned), corners, atol=1e-9)
    lo, hi = d.bounds()
    assert np.allclose(lo, turned.min(axis=0), atol=1e-9) and np.allclose(hi, turned.max(axis=0), atol=1e-9)


def test_a_yaw_of_a_whole_turn_is_no_turn(tmp_path):
    sc = scenario(tmp_path, {"dims": 2, "resolution": 0.05, "obstacles": [
        {"shape": "map", "file": str(_turned_tb3(tmp_path, repr(2 * math.pi), origin=(-10.0, -10.0)))}]},
        [-2.0, -0.5, 0.0], [1.5, 0.5])
    assert sc.world.obstacles[0].data.yaw == 0.0 and np.allclose(sc.world.lower, [-10.0, -10.0])


def test_world_bounds_are_required_without_a_map(tmp_path):
    with pytest.raises(hpfvva.ScenarioError, match=r"\[world\] lower: missing required key"):
        scenario(tmp_path, {"dims": 2, "resolution": 0.5}, [0.2, 0.2, 0.0], [0.8, 0.8])


def test_a_2d_map_in_a_3d_world_is_extruded_and_mixed_with_shapes(tmp_path):
    # a sphere on the straight route inside the arena, in the map's extruded walls
    world = {"dims": 3, "lower": [-3.0, -3.0, 0.0], "upper": [3.0, 3.0, 2.0], "resolution": 0.1,
             "obstacles": [{"shape": "map", "file": str(TB3), "z_min": 0.0, "z_max": 2.0},
                           {"shape": "sphere", "center": [0.0, 0.5, 0.5], "radius": 0.4}]}
    sc = scenario(tmp_path, world, [-2.0, -0.5, 0.5], [1.5, 0.5, 0.5])
    p = hpfvva.plan(sc)
    assert p.summary()["status"] == "reached"
    pts = dense(p.path, 0.01)
    assert np.all(np.linalg.norm(pts - [0.0, 0.5, 0.5], axis=1) > 0.4)
    state = sc.world.obstacles[0].data.state
    row, col = pixel_of(pts, TB3_ORIGIN, TB3_RES, state.shape[0])
    assert np.all(state[row, col] == FREE)


def test_extrusion_leaves_the_air_above_the_map_free(tmp_path):
    world = {"dims": 3, "lower": [-3.0, -3.0, 0.0], "upper": [3.0, 3.0, 2.0], "resolution": 0.1,
             "obstacles": [{"shape": "map", "file": str(TB3), "z_min": 0.0, "z_max": 1.0}]}
    sc = scenario(tmp_path, world, [-2.0, -0.5, 0.5], [1.5, 0.5, 1.5])
    p = hpfvva.plan(sc)
    assert p.summary()["status"] == "reached"
    state = sc.world.obstacles[0].data.state
    pts = dense(p.path, 0.01)
    low = pts[pts[:, 2] <= 1.0]
    row, col = pixel_of(low, TB3_ORIGIN, TB3_RES, state.shape[0])
    assert np.all(state[row, col] == FREE)  # below z_max only through the map's free cells
    assert pts[:, 2].max() > 1.0  # and it leaves the arena over its wall


# ---- MovingAI ---------------------------------------------------------------------------------------------------


def read_movingai_by_hand(path: Path) -> np.ndarray:
    lines = path.read_text().splitlines()
    assert lines[0] == "type octile" and lines[3] == "map"
    h, w = int(lines[1].split()[1]), int(lines[2].split()[1])
    grid = np.array([list(r) for r in lines[4: 4 + h]])
    assert grid.shape == (h, w)
    return np.isin(grid, list("@OTW"))


def test_movingai_scen_instances_are_reached_near_the_optimal_length_and_never_cut_a_blocked_cell(tmp_path):
    blocked = read_movingai_by_hand(MAPS / "random-32-32-10.map")
    height = blocked.shape[0]
    world = {"dims": 2, "resolution": 0.25, "obstacles": [{"shape": "map", "file": str(MAPS / "random-32-32-10.map")}]}
    sc = scenario(tmp_path, world, [0.5, 0.5, 0.0], [0.5, 31.5])
    assert np.allclose(sc.world.lower, [0, 0]) and np.allclose(sc.world.upper, [32, 32])
    ratios = []
    for inst in read_scen(MAPS / "random-32-32-10-random-1.scen")[::40]:
        (sx, sy), (gx, gy) = inst["start"], inst["goal"]
        sc.vehicle.position = np.array([sx + 0.5, height - sy - 0.5, 0.0])
        sc.field.goal = np.array([gx + 0.5, height - gy - 0.5])
        p = hpfvva.plan(sc)
        assert p.summary()["status"] == "reached", inst
        pts = dense(p.path, 0.01)
        row, col = pixel_of(pts, np.zeros(2), 1.0, height)
        assert not np.any(blocked[row, col]), inst
        length = p.summary()["path_length"] + np.linalg.norm(p.path[-1] - sc.field.goal)
        ratios.append(length / inst["optimal"])
    # any-angle paths may beat the 8-connected optimum; none is far longer (bench/movingai.py: all instances)
    assert 0.85 < min(ratios) and max(ratios) < 1.3, ratios


def test_movingai_resolution_map_scales_the_map(tmp_path):
    world = {"dims": 2, "resolution": 0.5,
             "obstacles": [{"shape": "map", "file": str(MAPS / "maze-32-32-2.map"), "resolution_map": 2.0}]}
    sc = scenario(tmp_path, world, [1.0, 1.0, 0.0], [3.0, 1.0])
    assert np.allclose(sc.world.upper, [64, 64])


def test_bad_movingai_maps_name_the_line(tmp_path):
    bad = tmp_path / "bad.map"
    bad.write_text("type octile\nheight 2\nwidth 3\nmap\n...\n.x.\n")
    world = {"dims": 2, "resolution": 0.5, "obstacles": [{"shape": "map", "file": str(bad)}]}
    with pytest.raises(hpfvva.ScenarioError, match=r"\[world.obstacles.0\] file: .*row 1 \(line 6\): unknown cell 'x'"):
        scenario(tmp_path, world, [0.2, 0.2, 0.0], [2.5, 1.5])
    bad.write_text("type octile\nheight 3\nwidth 3\nmap\n...\n...\n")
    with pytest.raises(hpfvva.ScenarioError, match="2 map rows, the header says 3"):
        scenario(tmp_path, world, [0.2, 0.2, 0.0], [2.5, 1.5])
    world["obstacles"][0]["resolution_map"] = 2.0
    world["obstacles"][0]["file"] = str(TB3)
    with pytest.raises(hpfvva.ScenarioError, match="resolution_map applies to MovingAI"):
        scenario(tmp_path, world, [0.2, 0.2, 0.0], [2.5, 1.5])


# ---- OctoMap ----------------------------------------------------------------------------------------------------

GEB = MAPS / "geb079.bt"


def test_octomap_geb079_plan_stays_in_the_trees_free_leaves(tmp_path):
    world = {"dims": 3, "resolution": 0.16, "obstacles": [{"shape": "map", "file": str(GEB)}]}
    sc = scenario(tmp_path, world, [-6.36, 0.2, 2.04], [27.8, -0.84, 0.6])
    data = sc.world.obstacles[0].data
    assert data.resolution == pytest.approx(0.08)
    assert np.allclose(sc.world.lower, data.lower)
    counts = data.counts()
    assert counts["occupied"] > 0 and counts["free"] > 0 and counts["unknown"] > 0
    p = hpfvva.plan(sc)
    s = p.summary()
    assert s["status"] == "reached" and s["flat_cells"] == 0
    pts = dense(p.path, 0.02)
    r = data.resolution
    c = np.floor((pts[:, 0] - data.lower[0]) / r).astype(int)
    row = data.state.shape[1] - 1 - np.floor((pts[:, 1] - data.lower[1]) / r).astype(int)
    layer = np.floor((pts[:, 2] - data.lower[2]) / r).astype(int)
    assert np.all(data.state[layer, row, c] == FREE)


def test_octomap_errors_are_one_line(cli, tmp_path):
    cut = tmp_path / "cut.bt"
    cut.write_bytes(GEB.read_bytes()[:5000])
    toml = tmp_path / "s.toml"
    for file, dims, says in ((cut, 3, "OctoMap could not read the tree"),
                             (GEB, 2, "is a 3-D OctoMap; it needs a 3-D world")):
        toml.write_text(f'name = "s"\ncommand = "plan"\n[world]\ndims = {dims}\nresolution = 0.24\n'
                        f'[[world.obstacles]]\nshape = "map"\nfile = "{file}"\n'
                        '[vehicle]\nmodel = "spherical"\nposition = [-6.36, 0.2, 2.04]\n'
                        f'[field]\ntype = "harmonic"\ngoal = {[27.8, -0.84, 0.6][:dims]}\n')
        res = cli("plan", str(toml), "-o", str(tmp_path / "out"))
        assert res.returncode == 2, res.stderr
        assert len(res.stderr.strip().splitlines()) == 1, res.stderr
        assert says in res.stderr and "[world.obstacles.0] file:" in res.stderr
        assert not (tmp_path / "out").exists()


def test_nav2_depot_at_a_resolution_that_does_not_divide_it(tmp_path):
    # 604 x 307 px at 0.05 m: 15.35 m is not a whole number of 0.1 m cells (refused before maps came in)
    world = {"dims": 2, "resolution": 0.1, "obstacles": [{"shape": "map", "file": str(MAPS / "nav2_depot.yaml")}]}
    sc = scenario(tmp_path, world, [2.0, 7.5, 0.0], [28.0, 7.5])
    assert np.allclose(sc.world.lower, [0, 0]) and np.allclose(sc.world.upper, [30.2, 15.4])
    p = hpfvva.plan(sc)
    assert p.summary()["status"] == "reached" and p.summary()["flat_cells"] == 0
    data = sc.world.obstacles[0].data
    row, col = pixel_of(dense(p.path, 0.01), np.zeros(2), 0.05, data.state.shape[0])
    assert np.all(data.state[row, col] == FREE)


@pytest.mark.parametrize(("origin", "says"), [
    ({"lat": 91.0, "lon": 0.0}, "[world.origin] lat: must lie in [-90, 90] degrees, got 91"),
    ({"lat": 10.0, "lon": -190.0}, "[world.origin] lon: must lie in [-180, 180] degrees, got -190"),
    ({"lon": 0.0}, "[world.origin] lat: missing required key"),
    ({"lat": 1.0, "lon": 2.0, "height": 3.0}, "[world.origin] height: unknown key"),
])
def test_bad_geodetic_origins_name_the_key(tmp_path, origin, says):
    world = {"dims": 2, "lower": [0.0, 0.0], "upper": [1.0, 1.0], "resolution": 0.1, "origin": origin}
    with pytest.raises(hpfvva.ScenarioError) as err:
        scenario(tmp_path, world, [0.2, 0.2, 0.0], [0.8, 0.8])
    assert says in str(err.value)


@settings(max_examples=60, deadline=None)
@given(text=st.text(alphabet=".@GSTOWx\n 0123456789typemaphigtwdoc", max_size=120))
def test_any_movingai_text_loads_or_is_one_scenario_error(tmp_path_factory, text):
    tmp = tmp_path_factory.mktemp("mai")
    f = tmp / "m.map"
    f.write_text(text)
    world = {"dims": 2, "resolution": 0.5, "obstacles": [{"shape": "map", "file": str(f)}]}
    try:
        scenario(tmp, world, [0.25, 0.25, 0.0], [0.25, 0.25])
    except hpfvva.ScenarioError as exc:
        assert "\n" not in str(exc) and "[world.obstacles.0]" in str(exc)


@settings(max_examples=60, deadline=None)
@given(doc=st.dictionaries(st.sampled_from(["image", "resolution", "origin", "occupied_thresh", "free_thresh",
                                            "negate", "mode", "other"]),
                           st.one_of(st.none(), st.booleans(), st.integers(-5, 300), st.floats(allow_nan=True),
                                     st.text(max_size=8), st.lists(st.floats(-10, 10), max_size=4)), max_size=8))
def test_any_ros_yaml_loads_or_is_one_scenario_error(tmp_path_factory, doc):
    import yaml

    tmp = tmp_path_factory.mktemp("ros")
    Image.fromarray(np.array([[0, 254], [205, 254]], dtype=np.uint8)).save(tmp / "m.pgm")
    doc.setdefault("image", "m.pgm")  # mostly the real image, so that the other keys are what is tested
    (tmp / "m.yaml").write_text(yaml.safe_dump(doc))
    world = {"dims": 2, "resolution": 0.5, "obstacles": [{"shape": "map", "file": str(tmp / "m.yaml")}]}
    try:
        scenario(tmp, world, [0.25, 0.25, 0.0], [0.75, 0.75])
    except hpfvva.ScenarioError as exc:
        assert "\n" not in str(exc) and "[world.obstacles.0]" in str(exc)


# ---- contract v3, "Missions and maps, round two" ---------------------------------------------------------------


def test_map_info_counts_bounds_and_free_points_agree_with_the_image_itself(cli):
    import json

    r = cli("map", "info", str(TB3), "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    p = (255.0 - tb3_pixels()) / 255.0  # map_server's trinary rule, from the PGM here
    free, occupied = p < 0.196, p > 0.65
    assert d["counts"] == {"free": int(free.sum()), "occupied": int(occupied.sum()),
                           "unknown": int((~free & ~occupied).sum())}
    assert d["areas"]["free"] == pytest.approx(free.sum() * TB3_RES**2)
    rows, cols = free.shape
    assert d["lower"] == pytest.approx(TB3_ORIGIN) and d["upper"] == pytest.approx(TB3_ORIGIN + [cols * TB3_RES,
                                                                                                  rows * TB3_RES])
    pts = np.array(d["free_points"])
    assert len(pts) == 5
    row, col = pixel_of(pts, TB3_ORIGIN, TB3_RES, rows)
    assert free[row, col].all()
    blocked = np.argwhere(~free)
    centres = np.column_stack([TB3_ORIGIN[0] + (blocked[:, 1] + 0.5) * TB3_RES,
                               TB3_ORIGIN[1] + (rows - 1 - blocked[:, 0] + 0.5) * TB3_RES])
    for q in pts:  # at least 4 cells from any cell that is not free (brute force over every one)
        assert np.min(np.linalg.norm(centres - q, axis=1)) >= 4 * TB3_RES
    text = cli("map", "info", str(TB3)).stdout
    assert "384 x 384 cells of 0.05 m" in text and "bounds: x -10 .. 9.2, y -10 .. 9.2" in text


def test_map_info_of_a_movingai_map_counts_its_characters(cli):
    text = (MAPS / "den312d.map").read_text().splitlines()
    rows = text[text.index("map") + 1:]
    r = cli("map", "info", str(MAPS / "den312d.map"), "--resolution-map", "0.5")
    assert r.returncode == 0, r.stderr
    n_free = sum(ch in ".GS" for row in rows for ch in row)
    import re

    assert re.search(rf"free:\s+{n_free:,} cells\s+{n_free * 0.25:.6g} m\^2", r.stdout), r.stdout


def test_a_16_bit_pgm_or_png_reads_as_its_8_bit_original(tmp_path):
    eight = tb3_pixels().astype(np.uint16)
    for name in ("m16.pgm", "m16.png"):
        Image.fromarray(eight * 257).save(tmp_path / name)  # 0..255 -> 0..65535
        with Image.open(tmp_path / name) as img:
            assert img.mode.startswith("I")  # 16 bits per pixel
        (tmp_path / "m16.yaml").write_text(TB3.read_text().replace("turtlebot3_world.pgm", name))
        from hpfvva.scenario.maps import read_map  # the reader the loader uses

        assert np.array_equal(read_map(tmp_path / "m16.yaml").state, read_map(TB3).state)


def test_an_image_given_without_its_yaml_is_told_what_to_write(cli, tmp_path):
    r = cli("map", "info", str(TB3_PGM))
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1
    assert "turtlebot3_world.yaml holding 'image: turtlebot3_world.pgm', 'resolution:" in lines[0]


def test_a_free_thresh_that_turns_map_saver_s_unknown_grey_free_is_warned_of(cli, tmp_path):
    # nav2's map_saver default free_thresh 0.25 exceeds the grey 205's occupancy 0.196: unknown space becomes free
    import shutil

    shutil.copy(TB3_PGM, tmp_path)
    (tmp_path / "m.yaml").write_text(TB3.read_text().replace("free_thresh: 0.196", "free_thresh: 0.25"))
    r = cli("map", "info", str(tmp_path / "m.yaml"))
    assert r.returncode == 0 and "unknown:" in r.stdout
    warn = [ln for ln in r.stderr.splitlines() if ln.startswith("hpfvva: warning:")]
    assert len(warn) == 1 and "free_thresh 0.25 makes the image's" in warn[0] and "at most 0.196" in warn[0]
    sc = scenario(tmp_path, {"dims": 2, "resolution": 0.1, "obstacles": [{"shape": "map", "file": str(tmp_path /
                                                                                                     "m.yaml")}]},
                  [-2.0, -0.5, 0.0], [1.5, 0.5])
    assert any("free_thresh 0.25" in w for w in hpfvva.plan(sc).summary()["warnings"])
