"""OMPL's sampling planners against hpfvva's shortened route, on the same MovingAI instances, in one run.

    python bench/ompl_compare.py scenarios/maps/random-32-32-10.map scenarios/maps/random-32-32-10-random-1.scen \
        --every 20 [--times 1,5] [--jobs 2] [--doc]

Each instance is planned by OMPL (PyPI `ompl`, its own C++ through its bindings) with RRTConnect followed by
path simplification, RRT* and PRM*, each given 1 s and 5 s, on the map's continuous 2-D box. A state is valid in a
free map cell; a motion is valid when every map cell the segment meets is free, walked exactly through the cells
(the export's Amanatides and Woo walk, hpfvva.export.segment_blocked; a segment through a corner meets every cell
at the corner, so no corner is cut, as the 8-connected optimum of the .scen does not cut one). RRT* and PRM*
minimise path length. hpfvva plans the same instances (one field per goal, the route shortened within the path's
homotopy class: hpfvva bench movingai). Two lower bounds beside them, over every homotopy class: the shortest path
that keeps no clearance (what OMPL's planners approach) and the shortest that keeps the planner's margin, which
hpfvva's route keeps (shortest_any_class: a visibility graph with shapely).
Reported per planner: success, the median and largest length over the .scen optimum, seconds per query (one
instance per goal here, so each hpfvva query includes its field's solve), and for hpfvva its two parts: the
field's solve (per goal) and the trace and shortening on it (per query: what every further start of the same
goal costs, one field serving every start). --doc writes the table into
docs/benchmarks.md between its markers.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "benchmarks.md"
PLANNERS = ("RRTConnect+simplify", "RRT*", "PRM*")
# Lower bounds of every planner's length, over every homotopy class (shortest_any_class): with the clearance OMPL's
# validity allows (none: the infimum its planners approach) and with the planner's own margin (half a diagonal of
# the 0.25-cell grid), which hpfvva's route keeps.
BOUNDS = (("shortest route, any class, clearance 0 (a bound)", 1e-4),
          ("shortest route, any class, keeping the margin 0.177 (a bound)", 0.5 * 0.25 * math.sqrt(2.0)))


def cell_walk_free(free: np.ndarray, a: tuple[float, float], b: tuple[float, float]) -> bool:
    """Every map cell the segment ab meets is free (x a column, y up; free[row, col] with row 0 at the top). The
    export's exact walk (hpfvva.export.segment_blocked, Amanatides and Woo, every cell at a corner) on a grid whose
    node i lies at the centre of map cell i, its dual cells the map cells; points outside the map are not free."""
    from hpfvva.export import segment_blocked

    h, w = free.shape
    if not all(0.0 <= p[0] <= w and 0.0 <= p[1] <= h for p in (a, b)):
        return False
    grid = {"obstacle": ~free[::-1].T, "lower": np.array([0.5, 0.5]), "spacing": 1.0}  # index order x, y
    return segment_blocked(grid, 2, np.asarray(a, float), np.asarray(b, float)) is None


def shortest_any_class(free: np.ndarray, pairs: list, clearance: float, paths: bool = False) -> list:
    """The length of the shortest path from each (start, goal) that keeps `clearance` from every occupied cell and
    the map's edge, over every homotopy class: Dijkstra on the visibility graph of the free space's polygon (shapely:
    the occupied cells' union buffered by the clearance, its arcs as chords, so the polygon lies inside the true
    buffer and each length is a lower bound, to the chords' sagitta of 2% of the clearance). A segment is
    visible when it misses the polygon shrunk by 3e-6 (segments along an edge of it are free). paths: (length,
    polyline) pairs instead of lengths."""
    import heapq
    import itertools

    import shapely
    from shapely import prepared
    from shapely.geometry import LineString, Point, box
    from shapely.ops import unary_union

    h, w = free.shape
    cells = unary_union([box(c, h - 1 - r, c + 1, h - r) for r, c in np.argwhere(~free)])
    edge = box(0, 0, w, h).exterior

    def region(m: float):
        return unary_union([cells.buffer(m, quad_segs=4), edge.buffer(m, quad_segs=4)])

    shape = region(clearance)
    blocked = region(clearance - 3e-6)
    shapely.prepare(blocked)
    test = prepared.prep(blocked)
    vertices = []
    for g in getattr(shape, "geoms", [shape]):
        for ring in [g.exterior, *g.interiors]:
            for p in list(ring.coords)[:-1]:
                v = np.array(p)
                for d in ((1, 1), (1, -1), (-1, 1), (-1, -1), (1, 0), (-1, 0), (0, 1), (0, -1)):
                    q = v + 1e-6 * np.array(d)
                    if 0 < q[0] < w and 0 < q[1] < h and not test.contains(Point(q)):
                        vertices.append(q)
                        break

    def visible(a, b) -> bool:
        return not test.intersects(LineString([a, b]))

    adj: dict[int, list] = {i: [] for i in range(len(vertices))}
    pairs_ij = np.array(list(itertools.combinations(range(len(vertices)), 2)), dtype=np.int64).reshape(-1, 2)
    if len(pairs_ij):
        # every pair's segment tested in one vectorised call (shapely 2: GEOS's loop, the prepared region)
        pts = np.asarray(vertices)
        lines = shapely.linestrings(np.stack([pts[pairs_ij[:, 0]], pts[pairs_ij[:, 1]]], axis=1))
        seen = ~shapely.intersects(blocked, lines)
        for (i, j) in pairs_ij[seen]:
            d = float(np.linalg.norm(vertices[i] - vertices[j]))
            adj[int(i)].append((int(j), d))
            adj[int(j)].append((int(i), d))
    pts = np.asarray(vertices).reshape(-1, 2)

    def seen_from(p: np.ndarray) -> dict:
        """The vertices p sees, with their distances (one vectorised intersects call)."""
        lines = shapely.linestrings(np.stack([np.broadcast_to(p, pts.shape), pts], axis=1))
        ok = ~shapely.intersects(blocked, lines)
        return {int(k): float(np.linalg.norm(pts[k] - p)) for k in np.flatnonzero(ok)}

    out = []
    for s, g in pairs:
        s, g = np.asarray(s, float), np.asarray(g, float)
        if visible(s, g):
            out.append((float(np.linalg.norm(s - g)), np.array([s, g])) if paths else float(np.linalg.norm(s - g)))
            continue
        to_goal, dist = seen_from(g), seen_from(s)
        came = {k: -1 for k in dist}
        queue = [(d, k) for k, d in dist.items()]
        heapq.heapify(queue)
        best, last = math.inf, -1
        while queue:
            d, u = heapq.heappop(queue)
            if d > dist.get(u, math.inf) or d >= best:
                continue
            if u in to_goal and d + to_goal[u] < best:
                best, last = d + to_goal[u], u
            for v, wt in adj[u]:
                if d + wt < dist.get(v, math.inf):
                    dist[v] = d + wt
                    came[v] = u
                    heapq.heappush(queue, (d + wt, v))
        if not paths:
            out.append(best)
            continue
        chain = [g]
        while last != -1:
            chain.append(vertices[last])
            last = came[last]
        out.append((best, np.array([*chain, s][::-1])))
    return out


def winding(loop: np.ndarray, points: np.ndarray) -> np.ndarray:
    """The winding number of the closed polygon `loop` around each point (angle sums)."""
    total = np.zeros(len(points))
    for a, b in zip(loop, np.roll(loop, -1, axis=0), strict=True):
        u, v = a - points, b - points
        total += np.arctan2(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0], np.sum(u * v, axis=1))
    return np.rint(total / (2 * math.pi)).astype(int)


def route_clearance(free: np.ndarray, route: np.ndarray) -> float:
    """The least distance from the polyline to an occupied cell (shapely; the map must have one)."""
    from shapely.geometry import LineString, box
    from shapely.ops import unary_union

    h, _ = free.shape
    cells = unary_union([box(c, h - 1 - r, c + 1, h - r) for r, c in np.argwhere(~free)])
    return float(LineString(route).distance(cells))


def ompl_plan(free: np.ndarray, start, goal, planner: str, seconds: float) -> float | None:
    """The path length OMPL's planner finds within `seconds` (None when it finds none)."""
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util

    util.setLogLevel(util.LogLevel.LOG_WARN)
    h, w = free.shape
    space = ob.RealVectorStateSpace(2)
    bounds = ob.RealVectorBounds(2)
    bounds.setLow(0, 0.0)
    bounds.setHigh(0, float(w))
    bounds.setLow(1, 0.0)
    bounds.setHigh(1, float(h))
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)

    def valid(s) -> bool:
        c, r = int(math.floor(s[0])), int(math.floor(s[1]))
        return 0 <= c < w and 0 <= r < h and bool(free[h - 1 - r, c])

    class CellExact(ob.MotionValidator):
        def checkMotion(self, s1, s2, *rest):
            return cell_walk_free(free, (s1[0], s1[1]), (s2[0], s2[1]))

    si.setStateValidityChecker(valid)
    mv = CellExact(si)
    si.setMotionValidator(mv)
    si.setup()
    pdef = ob.ProblemDefinition(si)
    s, g = space.allocState(), space.allocState()
    s[0], s[1] = start
    g[0], g[1] = goal
    pdef.setStartAndGoalStates(s, g, 1e-9)
    pdef.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
    p = {"RRTConnect+simplify": og.RRTConnect, "RRT*": og.RRTstar, "PRM*": og.PRMstar}[planner](si)
    p.setProblemDefinition(pdef)
    p.setup()
    t0 = time.perf_counter()
    solved = p.solve(seconds)
    if not solved or not pdef.hasExactSolution():
        return None
    path = pdef.getSolutionPath()
    if planner == "RRTConnect+simplify":
        left = max(0.0, seconds - (time.perf_counter() - t0))
        og.PathSimplifier(si).simplify(path, max(left, 0.05))
    return float(path.length())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("map", type=Path)
    ap.add_argument("scen", type=Path)
    ap.add_argument("--every", type=int, default=20, help="every k-th instance of the .scen (default 20)")
    ap.add_argument("--times", default="1,5", help="OMPL's time budgets, seconds (default 1,5)")
    ap.add_argument("--doc", action="store_true", help="write the table into docs/benchmarks.md")
    args = ap.parse_args()
    from hpfvva.movingai_bench import plan_goal
    from hpfvva.scenario.maps import OCCUPIED, read_movingai, read_scen

    free = read_movingai(args.map, 1.0).state != OCCUPIED
    height = free.shape[0]
    scen = read_scen(args.scen)
    chosen = [(i, s) for i, s in enumerate(scen)][:: args.every]
    times = [float(t) for t in args.times.split(",")]
    results: dict[str, list] = {}
    t0 = time.perf_counter()
    ours = []
    for i, s in chosen:  # one instance per goal here: each row's seconds include its field
        ours += plan_goal(args.map, 0.25, height, s["goal"], [(i, s)])
    results["hpfvva (shortened route)"] = [(r["ratio"], r["seconds"]) for r in ours]
    parts = (float(np.mean([r["field_seconds"] for r in ours])), float(np.mean([r["trace_seconds"] for r in ours])))
    print(f"hpfvva: {time.perf_counter() - t0:.1f} s for {len(chosen)} instances", file=sys.stderr)
    pairs = [((s["start"][0] + 0.5, height - s["start"][1] - 0.5), (s["goal"][0] + 0.5, height - s["goal"][1] - 0.5))
             for _, s in chosen]
    bounds = {}
    for label, clearance in BOUNDS:
        t1 = time.perf_counter()
        found = shortest_any_class(free, pairs, clearance, paths=True)
        each = (time.perf_counter() - t1) / len(chosen)
        bounds[label] = [(length / s["optimal"], each) for (length, _), (_, s) in zip(found, chosen, strict=True)]
        bound_paths = [path for _, path in found]
    results.update(bounds)
    margin_bound = [r for r, _ in bounds[BOUNDS[1][0]]]
    close = sum(r["ratio"] is not None and r["ratio"] <= 1.01 * b for r, b in zip(ours, margin_bound, strict=True))
    # of the others, those whose route and the bound's path (the last bound's: the margin's) enclose an occupied
    # cell between them: another homotopy class
    centres = np.array([(c + 0.5, height - r - 0.5) for r, c in np.argwhere(~free)])
    other_class = sum(r["ratio"] is not None and r["ratio"] > 1.01 * b and "route" in r
                      and bool(np.any(winding(np.concatenate([r["route"], q[::-1]]), centres)))
                      for r, b, q in zip(ours, margin_bound, bound_paths, strict=True))
    clear = np.array([route_clearance(free, r["route"]) for r in ours if "route" in r])
    geometric = sum(bool(r.get("route_geometric")) for r in ours)
    for planner in PLANNERS:
        for budget in times:
            got = []
            for _, s in chosen:
                st = (s["start"][0] + 0.5, height - s["start"][1] - 0.5)
                gl = (s["goal"][0] + 0.5, height - s["goal"][1] - 0.5)
                t1 = time.perf_counter()
                length = ompl_plan(free, st, gl, planner, budget)
                got.append((None if length is None else length / s["optimal"], time.perf_counter() - t1))
            results[f"OMPL {planner}, {budget:g} s"] = got
            print(f"{planner} {budget:g} s done", file=sys.stderr)
    lines = [f"On `{args.map.name}`, {len(chosen)} instances of `{args.scen.name}` (every {args.every}th), one run of "
             f"`python bench/ompl_compare.py {args.map.relative_to(ROOT) if args.map.is_absolute() else args.map} "
             f"{args.scen.relative_to(ROOT) if args.scen.is_absolute() else args.scen} --every {args.every} "
             f"--times {args.times} --doc`:",
             "", "| planner | solved | length / optimal, median | largest | seconds per query | of which: field per "
             "goal | trace per query on the goal's field |", "| --- | --- | --- | --- | --- | --- | --- |"]
    for name, got in results.items():
        ratios = np.array([r for r, _ in got if r is not None], dtype=float)
        med = f"{np.median(ratios):.3f}" if len(ratios) else "-"
        mx = f"{ratios.max():.3f}" if len(ratios) else "-"
        split = f"{parts[0]:.3f} | {parts[1]:.4f}" if name.startswith("hpfvva") else "- | -"
        lines.append(f"| {name} | {len(ratios)} of {len(got)} | {med} | {mx} | {np.mean([t for _, t in got]):.3f} | "
                     f"{split} |")
    lines += ["", f"hpfvva's route is within 1% of the shortest route that keeps the margin on {close} of the "
              f"{len(chosen)} instances. Of the other {len(chosen) - close}, {other_class} take another homotopy class "
              "than that shortest route (an occupied cell lies between the two): the harmonic path's class, which the "
              "route keeps, as the vehicle flying the field does. "
              f"{geometric} of the {len(ours)} routes are the geometric route (at least the margin from every "
              f"occupied cell); the least distance of a route from an occupied cell, measured here by this script "
              f"(shapely, the cells of the map file): {clear.min():.4f} cells, against the margin {BOUNDS[1][1]:.4f}.",
              "", f"One field serves every start of its goal: a further start of the same goal costs the trace alone, "
              f"{parts[1]:.4f} s here, against {parts[0] + parts[1]:.3f} s for a query that solves its own field; OMPL "
              "plans every query afresh. `tests/python/test_docs_numbers.py` plans hpfvva's instances again and "
              "checks its row."]
    table = "\n".join(lines)
    print(table)
    if args.doc:
        from doc_table import write_between  # bench/ is on the path when a script of it runs

        write_between(("<!-- ompl_compare -->", "<!-- /ompl_compare -->"), table, DOC)


if __name__ == "__main__":
    main()
