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


def segment_box_distance(a, b, lo, hi) -> float:
    """The distance between segment ab and the axis-aligned box lo..hi, in closed form: 0 when they meet (Liang
    and Barsky's clip), else the least of the ends' distances to the box and the corners' to the segment (two
    disjoint convex polygons are nearest at a vertex of one of them)."""
    t0, t1, d = 0.0, 1.0, b - a
    for k in range(2):
        for p_, q_ in ((-d[k], a[k] - lo[k]), (d[k], hi[k] - a[k])):
            if p_ == 0:
                if q_ < 0:
                    t0, t1 = 1.0, 0.0
            elif p_ < 0:
                t0 = max(t0, q_ / p_)
            else:
                t1 = min(t1, q_ / p_)
    if t0 <= t1:
        return 0.0
    ends = [float(np.linalg.norm(x - np.clip(x, lo, hi))) for x in (a, b)]
    corners = [np.array(c) for c in ((lo[0], lo[1]), (lo[0], hi[1]), (hi[0], lo[1]), (hi[0], hi[1]))]
    L2 = float(d @ d)
    to_seg = [float(np.linalg.norm(c - (a + np.clip((c - a) @ d / L2, 0, 1) * d))) if L2 > 0
              else float(np.linalg.norm(c - a)) for c in corners]
    return min(ends + to_seg)


def _check(p, boxes):
    route, made = p.route, p.route_report
    grid = {"obstacle": p.field.obstacle, "lower": p.field.lower, "spacing": p.field.spacing}
    assert np.allclose(route[0], p.path[0][:2]) and np.allclose(route[-1], p.path[-1][:2])
    assert p.route_length <= p.result.path.length + 1e-9
    if made.exact:  # the geometric route: at least the margin from every box, in closed form
        least = min(segment_box_distance(a, b, np.array(lo), np.array(hi))
                    for a, b in zip(route[:-1], route[1:], strict=True) for lo, hi in boxes)
        assert least >= p.result.margin * (1 - 1e-9), least
        assert made.clearance == pytest.approx(least, rel=1e-9, abs=1e-12)
    else:  # the grid's: every point's nearest node free
        for a, b in zip(route[:-1], route[1:], strict=True):
            assert segment_blocked(grid, 2, a, b) is None, (a, b)
    # the same homotopy class: the loop of path and route winds around no box
    centres = np.array([[(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2] for lo, hi in boxes])
    loop = np.concatenate([p.path[:, :2], route[::-1]])
    assert not np.any(winding(loop, centres)), "the route left the path's homotopy class"


def test_the_route_around_a_box_is_the_taut_string_of_closed_form(tmp_path):
    # a wall across the middle with room above and below: the path goes round one end; the shortest route on that
    # side runs straight to the wall's corners (inflated by the free space's edge, at most margin + a cell) and on
    p = _plan(tmp_path, [((4.0, 1.0), (6.0, 5.0))], (1.0, 3.0), (9.0, 3.0))
    assert p.status == "reached"
    _check(p, [((4.0, 1.0), (6.0, 5.0))])
    assert p.route_report.exact
    side = 1.0 if np.mean(p.path[:, 1]) > 3.0 else -1.0
    assert np.all(side * (p.route[:, 1] - 3.0) >= -1e-9)  # the path's side, the whole way
    end = np.array(p.path[-1][:2])

    # the taut string at the margin m from the wall: tangent from the start to the circle of radius m about the
    # near corner, its arc, the straight run along the wall's side, the far corner's arc, the tangent to the end
    m = p.result.margin
    c1, c2 = np.array([4.0, 3.0 + 2.0 * side]), np.array([6.0, 3.0 + 2.0 * side])

    def wrap(q, c, sign):
        d = float(np.linalg.norm(q - c))
        alpha = math.atan2(*(q - c)[::-1])
        theta = alpha + sign * side * math.acos(m / d)
        arc = abs((theta - side * math.pi / 2 + math.pi) % (2 * math.pi) - math.pi)
        return math.sqrt(d * d - m * m) + m * arc

    exact = wrap(np.array([1.0, 3.0]), c1, -1.0) + 2.0 + wrap(end, c2, 1.0)
    # the buffer's chords lie outside the circles (at most 1 - cos(pi / 64) = 0.12% of m farther): no shorter
    assert exact - 1e-9 <= p.route_length <= exact + 2e-3 * m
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
    _check(p, obs)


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
    # the geometric route: every exported segment at least the margin from every wall of the file, in closed form
    import tomllib

    walls = tomllib.loads((SCENARIOS / "maze-2d.toml").read_text())["world"]["obstacles"]
    assert s["route_geometric"] is True and s["route_clearance"] >= 0.5 * math.sqrt(2.0) * 0.04 * (1 - 1e-9)
    least = min(segment_box_distance(a, b, np.array(o["min"]), np.array(o["max"]))
                for a, b in zip(w[:-1, :2], w[1:, :2], strict=True) for o in walls)
    assert least >= 0.5 * math.sqrt(2.0) * 0.04 - 1e-8  # the CSV keeps 10 digits
    # the default tolerance drops points within a cell of the route; a segment that would cut into the margin is
    # split, so the waypoints keep it too
    r = cli("export", str(out), "--format", "csv", "--route", "shortened", "-o", str(tmp_path / "v.csv"))
    assert r.returncode == 0, r.stderr
    v = np.loadtxt(tmp_path / "v.csv", delimiter=",", skiprows=1)
    assert len(v) < len(w)
    least = min(segment_box_distance(a, b, np.array(o["min"]), np.array(o["max"]))
                for a, b in zip(v[:-1, :2], v[1:, :2], strict=True) for o in walls)
    assert least >= 0.5 * math.sqrt(2.0) * 0.04 - 1e-8  # the CSV keeps 10 digits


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


@pytest.mark.parametrize("key, value", [("obstacles_wkb", np.frombuffer(b"not a polygon's wkb", np.uint8)),
                                        ("margin", np.float64("nan")), ("margin", np.float64(-1.0))])
def test_export_of_a_field_with_damaged_obstacle_polygons_is_one_line_and_exit_2(cli, tmp_path, key, value):
    from conftest import SCENARIOS

    out = tmp_path / "o"
    assert cli("plan", str(SCENARIOS / "maze-2d.toml"), "-o", str(out), "--no-plots", "--no-view").returncode == 0
    with np.load(out / "field.npz") as z:
        arrays = dict(z)
    assert {"obstacles_wkb", "margin"} <= set(arrays)
    arrays[key] = value
    np.savez(out / "field.npz", **arrays)
    r = cli("export", str(out), "--format", "csv", "--route", "shortened", "-o", str(tmp_path / "w.csv"))
    assert r.returncode == 2 and not (tmp_path / "w.csv").exists()
    assert len(r.stderr.strip().splitlines()) == 1 and "field.npz" in r.stderr and "Traceback" not in r.stderr
    # the path itself does not need the polygons: its export is unaffected
    assert cli("export", str(out), "--format", "csv", "-o", str(tmp_path / "p.csv")).returncode == 0
