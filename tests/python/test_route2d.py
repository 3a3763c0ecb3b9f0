"""The geometric route of a 2-D world (hpfvva.route2d): against the closed-form taut string about a disk (once
round and twice round: the class kept, not only the side), a path that dips into the margin, a gap narrower than
twice the margin refused with its reason, random worlds of disks (hypothesis) checked by closed-form distances
and winding numbers, and MovingAI instances against the visibility graph of bench/ompl_compare.py (an independent
algorithm)."""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest
import shapely
from conftest import ROOT
from hpfvva.route2d import _CHORD, Obstacles2D, geometric_route
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st

LOWER, UPPER = np.array([0.0, 0.0]), np.array([10.0, 6.0])


def disks(*items, margin=0.1):
    """Obstacles2D of exact disks (centre x, y, radius): each a polygon circumscribing its circle, as the loader's."""
    n = 64
    t = (np.arange(n) + 0.5) * 2 * math.pi / n
    k = 1 / math.cos(math.pi / n)
    polys = [shapely.Polygon(np.c_[x + k * r * np.cos(t), y + k * r * np.sin(t)]) for x, y, r in items]
    return Obstacles2D(shapely.union_all(polys), LOWER, UPPER, margin)


def winding(loop: np.ndarray, q: np.ndarray) -> np.ndarray | int:
    """The winding number of the closed polyline about q (one point: an int; an array of points: one each)."""
    q = np.asarray(q, float)
    a = loop[None, :, :] - np.atleast_2d(q)[:, None, :]
    b = np.roll(a, -1, axis=1)
    turn = np.arctan2(a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0], np.sum(a * b, axis=2)).sum(axis=1)
    w = np.rint(turn / (2 * math.pi)).astype(int)
    return int(w[0]) if q.ndim == 1 else w


def length(p):
    return float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)))


def disk_clearance(route, x, y, r):
    """The least distance of the polyline from the disk, in closed form (point to segment)."""
    c = np.array([x, y])
    best = math.inf
    for a, b in zip(route[:-1], route[1:], strict=True):
        d = b - a
        t = np.clip((c - a) @ d / (d @ d), 0, 1) if d @ d > 0 else 0.0
        best = min(best, float(np.linalg.norm(c - (a + t * d))) - r)
    return best


def arc_path(centre, radius, a0, a1, s, g, n=200):
    """A polyline from s to g by the circle about centre, from angle a0 to a1 (radians, either way)."""
    t = np.linspace(a0, a1, n)
    return np.vstack([s, centre + radius * np.c_[np.cos(t), np.sin(t)], g])


def taut_about_disk(d, big_r, turns):
    """The shortest path from a point to its mirror image d from a circle's centre on both sides, wrapping the
    circle of radius big_r: two tangents and the arc between them, plus `turns` full turns."""
    return 2 * math.sqrt(d * d - big_r * big_r) + big_r * (math.pi - 2 * math.acos(big_r / d) + 2 * math.pi * turns)


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_the_route_about_a_disk_is_the_closed_form_taut_string_on_the_paths_side(side):
    obs = disks((5.0, 3.0, 1.0), margin=0.1)
    s, g = np.array([1.0, 3.0]), np.array([9.0, 3.0])
    path = arc_path(np.array([5.0, 3.0]), 2.0, math.pi, 0.0 if side > 0 else 2 * math.pi, s, g)  # over or under
    r = geometric_route(path, obs)
    assert r.exact, r.why
    big = 1.0 + 0.1
    exact = taut_about_disk(4.0, big, 0)
    # the buffer's chords lie outside the true circles, by at most 1 / cos(pi / 64)^2 - 1 of the radius
    assert exact - 1e-9 <= length(r.points) <= taut_about_disk(4.0, big / _CHORD**2, 0) + 1e-9
    assert np.all(side * (r.points[:, 1] - 3.0) >= -1e-9)
    assert disk_clearance(r.points, 5.0, 3.0, 1.0) >= 0.1 * (1 - 1e-9)
    assert r.clearance == pytest.approx(disk_clearance(r.points, 5.0, 3.0, 1.0), abs=2e-3)


def test_a_path_that_winds_once_round_the_disk_keeps_its_turn():
    # start left, go over the top, all the way round underneath and over again, then on to the right: the
    # shortest path of that class wraps the circle once more than the plain one (a walk reduced too far would lose
    # the turn and give the plain taut string)
    obs = disks((5.0, 3.0, 1.0), margin=0.1)
    s, g = np.array([1.0, 3.0]), np.array([9.0, 3.0])
    path = arc_path(np.array([5.0, 3.0]), 2.0, math.pi, -2 * math.pi, s, g, n=600)  # clockwise, one and a half
    r = geometric_route(path, obs)
    assert r.exact, r.why
    big = 1.1
    assert taut_about_disk(4.0, big, 1) - 1e-9 <= length(r.points) <= taut_about_disk(4.0, big / _CHORD**2, 1) + 1e-9
    loop = np.concatenate([path, r.points[::-1]])
    assert winding(loop, np.array([5.0, 3.0])) == 0  # the same class: path and route enclose the disk 0 times


def test_a_path_that_dips_into_the_margin_gives_the_route_of_its_class():
    obs = disks((5.0, 3.0, 1.0), margin=0.3)
    s, g = np.array([1.0, 3.0]), np.array([9.0, 3.0])
    path = arc_path(np.array([5.0, 3.0]), 1.15, math.pi, 0.0, s, g)  # 0.15 from the disk: inside the margin 0.3
    r = geometric_route(path, obs)
    assert r.exact, r.why
    assert disk_clearance(r.points, 5.0, 3.0, 1.0) >= 0.3 * (1 - 1e-9)
    assert np.all(r.points[:, 1] >= 3.0 - 1e-9)
    assert length(r.points) >= taut_about_disk(4.0, 1.3, 0) - 1e-9


def test_a_gap_narrower_than_twice_the_margin_is_refused_with_its_reason():
    # two disks 0.4 apart with a margin of 0.3: the path between them has no route of its class at the margin
    obs = disks((5.0, 2.0, 0.8), (5.0, 4.2, 1.0), margin=0.3)
    s, g = np.array([1.0, 3.0]), np.array([9.0, 3.0])
    path = np.array([s, [5.0, 3.0], g])
    assert disk_clearance(path, 5.0, 2.0, 0.8) > 0 and disk_clearance(path, 5.0, 4.2, 1.0) > 0
    r = geometric_route(path, obs)
    assert not r.exact and "twice the margin" in r.why
    assert len(r.points) == 0


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(items=st.lists(st.tuples(st.floats(2.0, 8.0), st.floats(1.0, 5.0), st.floats(0.2, 0.9)), min_size=1,
                      max_size=6),
       via=st.lists(st.tuples(st.floats(0.5, 9.5), st.floats(0.5, 5.5)), min_size=1, max_size=5),
       margin=st.floats(0.0, 0.25))
def test_on_any_world_of_disks_the_route_keeps_the_margin_the_class_and_is_taut(items, via, margin):
    s, g = np.array([0.3, 3.0]), np.array([9.7, 3.0])
    path = np.vstack([s, np.array(via), g])
    path = np.vstack([np.linspace(a, b, 20, endpoint=False) for a, b in zip(path[:-1], path[1:], strict=True)]
                     + [g[None]])
    for x, y, r in items:  # the path itself clear of every disk by at least a hair
        assume(disk_clearance(path, x, y, r) > 1e-3)
        assume(min(np.linalg.norm(q - [x, y]) - r for q in (s, g)) > margin + 0.05)
    obs = disks(*items, margin=margin)
    r = geometric_route(path, obs)
    event("geometric" if r.exact else "refused")
    if not r.exact:
        assert r.why and len(r.points) == 0
        return
    route = r.points
    assert np.allclose(route[0], s) and np.allclose(route[-1], g)
    for x, y, rad in items:  # the margin from every disk, in closed form
        assert disk_clearance(route, x, y, rad) >= margin * (1 - 1e-9) - 1e-9
    for x, y, _ in items:  # the class: path and route enclose no disk
        assert winding(np.concatenate([path, route[::-1]]), np.array([x, y])) == 0
    assert np.all((route >= LOWER - 1e-9) & (route <= UPPER + 1e-9))
    # taut: every bend lies on the buffer's edge (within its chords' tolerance), at about the margin from a disk
    for q in route[1:-1]:
        near = min(float(np.linalg.norm(q - [x, y])) - rad for x, y, rad in items)
        assert margin * (1 - 1e-9) - 1e-9 <= near <= margin / _CHORD**3 + 2e-3, (q, near)


def test_on_a_turned_ros_map_the_route_keeps_the_margin_from_the_turned_pixels():
    # TurtleBot3's map with origin yaw 0.5 rad: every route point, taken into the map's frame by the inverse turn
    # (done here, by hand), lies at least the margin from every obstacle pixel's square
    import hpfvva
    from conftest import SCENARIOS

    sc = hpfvva.load_scenario(SCENARIOS / "turtlebot3-turned.toml")
    p = hpfvva.plan(sc)
    made = p.route_report
    assert p.status == "reached" and made.exact, made.why
    ob = sc.world.obstacles[0]
    occ = np.asarray(ob.occupied, bool)
    res, (ox, oy), yaw = 0.05, (-10.0, -10.0), 0.5
    rows, cols = occ.shape
    r, c = np.nonzero(occ)
    lo = np.c_[c * res, (rows - 1 - r) * res]  # each pixel's square in the map's frame, row 0 at the top
    hi = lo + res
    route = made.points
    steps = [np.linspace(a, b, max(2, int(np.ceil(np.linalg.norm(b - a) / (res / 10))) + 1))
             for a, b in zip(route[:-1], route[1:], strict=True)]
    pts = np.vstack(steps) - [ox, oy]
    cy, sy = math.cos(yaw), math.sin(yaw)
    local = np.c_[cy * pts[:, 0] + sy * pts[:, 1], -sy * pts[:, 0] + cy * pts[:, 1]]
    # the pixels within 1 m of the route's box (the nearest is closer: the least found is below 1 m)
    near = np.all((hi >= local.min(axis=0) - 1.0) & (lo <= local.max(axis=0) + 1.0), axis=1)
    lo, hi = lo[near], hi[near]
    least = math.inf
    for k in range(0, len(local), 200):
        q = local[k: k + 200, None, :]
        d = np.linalg.norm(np.maximum(np.maximum(lo - q, q - hi), 0.0), axis=2)
        least = min(least, float(d.min()))
    assert p.result.margin * (1 - 1e-9) <= least < 1.0
    assert least == pytest.approx(made.clearance, abs=res / 10)  # samples: at most a tenth of a cell apart


def test_an_end_on_an_edge_of_the_triangulation_gives_the_same_route_as_one_beside_it():
    # a start exactly on an edge of the free region's triangulation lies in two triangles: the funnel must not
    # open from a portal through the start (found on room-32-32-4, a cell centre on an edge: the route went back
    # to a corner behind the start, 7% longer). Every interior edge's midpoint near the start, against the same
    # start moved 1e-9 into a triangle
    obs = disks((5.0, 3.0, 1.0), (2.5, 4.6, 0.5), (7.0, 1.2, 0.6), margin=0.1)
    goal = np.array([9.0, 3.0])
    mesh = obs.mesh(goal)
    tried = 0
    for t in range(len(mesh.tri)):
        for k in range(3):
            if mesh.neighbour[t, k] < 0:
                continue
            mid = 0.5 * (mesh.corner[t, (k + 1) % 3] + mesh.corner[t, (k + 2) % 3])
            if not (0.5 < mid[0] < 3.0):
                continue
            inside = mesh.corner[t].mean(axis=0)
            beside = mid + 1e-9 * (inside - mid) / np.linalg.norm(inside - mid)
            for s in (mid, beside):
                assert mesh.locate(s) >= 0
            over = np.array([[5.0, 5.5]])  # both over the big disk, the same class
            a = geometric_route(np.vstack([mid, over, goal]), obs)
            b = geometric_route(np.vstack([beside, over, goal]), obs)
            if not (a.exact and b.exact):
                continue
            assert length(a.points) == pytest.approx(length(b.points), abs=1e-6), mid
            tried += 1
    assert tried >= 10


def test_the_route_of_a_room_map_instance_whose_start_lies_on_an_edge_is_the_visibility_graphs():
    # room-32-32-4, start (13, 3), goal (13, 13): the harmonic path's class holds the shortest route, which the
    # visibility graph of bench/ompl_compare.py (an independent algorithm) finds
    sys.path.insert(0, str(ROOT / "bench"))
    from hpfvva.movingai_bench import plan_goal
    from hpfvva.scenario.maps import OCCUPIED, read_movingai
    from ompl_compare import shortest_any_class

    maps = ROOT / "scenarios" / "maps"
    free = read_movingai(maps / "room-32-32-4.map", 1.0).state != OCCUPIED
    inst = {"start": (13, 3), "goal": (13, 13), "optimal": 20.242640687119287, "bucket": 5}
    row = plan_goal(maps / "room-32-32-4.map", 0.25, 32, inst["goal"], [(0, inst)])[0]
    assert row["route_geometric"]
    # the graph on the map's window x 8..22, y 10..32 (rows 0..21, columns 8..21), which holds both routes well
    # inside its edges: its coordinates are the map's less (8, 10)
    bound, path = shortest_any_class(free[:22, 8:22], [((5.5, 18.5), (5.5, 8.5))], 0.125 * math.sqrt(2.0),
                                     paths=True)[0]
    assert np.all((path[:, 0] > 2.0) & (path[:, 0] < 12.0) & (path[:, 1] > 2.0))
    assert bound <= row["route_length"] <= bound * (1 + 3e-3)


def test_on_an_image_map_the_route_threads_its_walls_at_the_margin(tmp_path):
    # two walls of dark pixels, the first hanging from the top, the second standing on the bottom: the route goes
    # under the first and over the second, at least the margin from both (a closed-form segment-to-box distance),
    # no shorter than the string through their four corners and no longer than the one through the corners moved
    # out diagonally by the margin's diagonal
    import hpfvva
    from PIL import Image
    from test_shorten import segment_box_distance

    img = np.full((60, 100), 255, np.uint8)
    img[0:42, 30:36] = 0  # x 3.0..3.6, y 1.8..6.0
    img[18:60, 62:68] = 0  # x 6.2..6.8, y 0.0..4.2
    Image.fromarray(img).save(tmp_path / "map.png")
    (tmp_path / "img.toml").write_text('[world]\ndims = 2\nlower = [0.0, 0.0]\nupper = [10.0, 6.0]\nresolution = 0.05\n'
                                       '[[world.obstacles]]\nshape = "image"\nfile = "map.png"\n[field]\n'
                                       'type = "harmonic"\ngoal = [9.0, 3.0]\n[vehicle]\nmodel = "spherical"\n'
                                       'position = [1.0, 3.0, 0.0]\n')
    p = hpfvva.plan(hpfvva.load_scenario(tmp_path / "img.toml"))
    made = p.route_report
    assert p.status == "reached" and made.exact, made.why
    walls = [(np.array([3.0, 1.8]), np.array([3.6, 6.0])), (np.array([6.2, 0.0]), np.array([6.8, 4.2]))]
    m = p.result.margin
    least = min(segment_box_distance(a, b, lo, hi) for a, b in zip(made.points[:-1], made.points[1:], strict=True)
                for lo, hi in walls)
    assert least >= m * (1 - 1e-9)
    assert least == pytest.approx(made.clearance, abs=1e-9)
    s, e = made.points[0], made.points[-1]
    d = m  # each corner moved out by m on both axes: m sqrt(2) from it, a string that keeps the margin
    corners = [np.array(c) for c in ((3.0, 1.8), (3.6, 1.8), (6.2, 4.2), (6.8, 4.2))]
    moved = [corners[0] + [-d, -d], corners[1] + [d, -d], corners[2] + [-d, d], corners[3] + [d, d]]
    assert length(np.array([s, *corners, e])) <= length(made.points) <= length(np.array([s, *moved, e]))
