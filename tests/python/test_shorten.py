"""The shortened route (contract v3): against the closed-form taut string around a box, and as a property on random
worlds: never longer than the path, every segment clear by the export's exact cell walk, the same ends, and the
same homotopy class (the loop path + reversed route winds around no obstacle node)."""

from __future__ import annotations

import math

import hpfvva
import numpy as np
import pytest
from hpfvva.export import segment_blocked
from hpfvva.scenario.load import parse_scenario
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st


def _plan(tmp_path, boxes, start, goal, upper=(10.0, 6.0), resolution=0.1):
    raw = {"name": "s", "command": "plan",
           "world": {"dims": 2, "lower": [0.0, 0.0], "upper": list(upper), "resolution": resolution,
                     "obstacles": [{"shape": "box", "min": list(lo), "max": list(hi)} for lo, hi in boxes]},
           "vehicle": {"model": "spherical", "position": [*start, 0.0]},
           "field": {"type": "harmonic", "goal": list(goal), "goal_radius": 0.2}}
    return hpfvva.plan(parse_scenario(raw, tmp_path / "s.toml"))


def winding(loop: np.ndarray, points: np.ndarray) -> np.ndarray:
    """The winding number of the closed polygon `loop` around each point (angle sums)."""
    total = np.zeros(len(points))
    for a, b in zip(loop, np.roll(loop, -1, axis=0), strict=True):
        u, v = a - points, b - points
        total += np.arctan2(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0], np.sum(u * v, axis=1))
    return np.rint(total / (2 * math.pi)).astype(int)


def _check(p):
    route = p.route
    grid = {"obstacle": p.field.obstacle, "lower": p.field.lower, "spacing": p.field.spacing}
    assert np.allclose(route[0], p.path[0][:2]) and np.allclose(route[-1], p.path[-1][:2])
    assert p.route_length <= p.result.path.length + 1e-9
    for a, b in zip(route[:-1], route[1:], strict=True):
        assert segment_blocked(grid, 2, a, b) is None, (a, b)
    nodes = np.argwhere(p.field.obstacle)
    inner = nodes[(nodes > 0).all(axis=1) & (nodes < np.array(p.field.obstacle.shape) - 1).all(axis=1)]
    centres = p.field.lower + inner * p.field.spacing
    loop = np.concatenate([p.path[:, :2], route[::-1]])
    assert not np.any(winding(loop, centres)), "the route left the path's homotopy class"


def test_the_route_around_a_box_is_the_taut_string_of_closed_form(tmp_path):
    # a wall across the middle with room above and below: the path goes round one end; the shortest route on that
    # side runs straight to the wall's corners (inflated by the free space's edge, at most margin + a cell) and on
    p = _plan(tmp_path, [((4.0, 1.0), (6.0, 5.0))], (1.0, 3.0), (9.0, 3.0))
    assert p.status == "reached"
    _check(p)
    side = 1.0 if np.mean(p.path[:, 1]) > 3.0 else -1.0
    assert np.all(side * (p.route[:, 1] - 3.0) >= -1e-9)  # the path's side, the whole way
    end = np.array(p.path[-1][:2])

    def taut(delta):
        y = 3.0 + side * (2.0 + delta)
        c1, c2 = np.array([4.0 - delta, y]), np.array([6.0 + delta, y])
        return np.linalg.norm(c1 - [1.0, 3.0]) + np.linalg.norm(c2 - c1) + np.linalg.norm(end - c2)

    h = p.field.spacing
    margin = 0.5 * math.sqrt(2.0) * h  # the planner's default: half a cell diagonal
    assert taut(0.0) <= p.route_length <= taut(margin + h)
    assert p.route_length < 0.97 * p.result.path.length  # and well shorter than the bowed harmonic path


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                 HealthCheck.function_scoped_fixture])
@given(boxes=st.lists(st.tuples(st.floats(1.5, 8.0), st.floats(0.5, 4.5), st.floats(0.3, 1.5), st.floats(0.3, 1.5)),
                      min_size=1, max_size=5))
def test_on_any_world_of_boxes_the_route_is_shorter_clear_and_homotopic(tmp_path, boxes):
    obs = [((x, y), (x + w, y + hgt)) for x, y, w, hgt in boxes]
    start, goal = (0.6, 3.0), (9.4, 3.0)
    for lo, hi in obs:
        for q in (start, goal):
            if lo[0] - 0.4 <= q[0] <= hi[0] + 0.4 and lo[1] - 0.4 <= q[1] <= hi[1] + 0.4:
                return  # an end inside or at an obstacle: not this property's case
    p = _plan(tmp_path, obs, start, goal, resolution=0.1)
    if p.status != "reached":
        return
    _check(p)


def test_export_writes_the_shortened_route_and_plan_reports_its_length(cli, tmp_path):
    import json

    from conftest import SCENARIOS

    out = tmp_path / "o"
    assert cli("plan", str(SCENARIOS / "maze-2d.toml"), "-o", str(out), "--no-plots", "--no-view").returncode == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["route_length"] < s["path_length"]
    from conftest import ROOT  # docs/export.md quotes this run

    doc = (ROOT / "docs" / "export.md").read_text()
    assert f"path length {s['path_length']:.2f}, route length {s['route_length']:.2f}" in doc
    r = cli("export", str(out), "--format", "csv", "--route", "shortened", "--tolerance", "0", "-o",
            str(tmp_path / "w.csv"))
    assert r.returncode == 0 and "shortened plan points" in r.stdout, r.stderr
    w = np.loadtxt(tmp_path / "w.csv", delimiter=",", skiprows=1)
    assert float(np.sum(np.linalg.norm(np.diff(w[:, :2], axis=0), axis=1))) == pytest.approx(s["route_length"])


def test_a_thin_3d_triangle_is_answered_without_nan():
    # Its Gram determinant g11 g22 - g12^2 rounds to 0 though its cross product does not: the barycentrics used to
    # come out inf and NaN (numpy's "invalid value" on a 257^3 city) and the NaN test passed for free.
    from hpfvva.shorten import FreeSpace

    blocked = np.zeros((40, 8, 8), dtype=bool)
    blocked[20, 4, 4] = True  # a node on the triangle's long edge, inside its thin sliver
    space = FreeSpace(blocked, np.zeros(3), 0.25, 3)
    a = np.array([0.25, 1.0, 1.0])
    b = a + np.array([9.0, 0.0, 0.0])
    c = a + np.array([9.0, 1e-8, 0.0])
    e1, e2 = b - a, c - a
    assert (e1 @ e1) * (e2 @ e2) - (e1 @ e2) ** 2 <= 0.0 < np.linalg.norm(np.cross(e1, e2))
    with np.errstate(all="raise"):
        assert space.triangle_free(a, b, c, edges=False) is False  # (5, 1, 1) lies on ab: in the triangle
    far = np.zeros_like(blocked)
    far[20, 1, 1] = True  # 0.75 off the plane of the triangle: nowhere near it
    with np.errstate(all="raise"):
        assert FreeSpace(far, np.zeros(3), 0.25, 3).triangle_free(a, b, c, edges=False) is True
