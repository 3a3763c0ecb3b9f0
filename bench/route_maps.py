"""hpfvva's shortened route against OMPL's PRM* (5 s) on MovingAI maps of every kind, in one run (issue 33's target:
the route's median length over the optimum at most PRM*'s).

    python bench/route_maps.py [--per-map 10] [--seconds 5] [--doc]

The maps: those of bench/movingai.py (random, maze, room, the Dragon Age den312d), and five more of other kinds,
bundled in scenarios/maps/ from Kei18/lacam3 (scenarios/maps/README.md): a warehouse, a city street map (Berlin),
an empty room, a Dragon Age 2 map (ht_chantry) and a second Dragon Age map (lak303d). random-32-32-10's instances
are every 40th of its official .scen; on every other map `--per-map` instances are drawn (numpy's default_rng(33))
from the largest connected free region, their optimal 8-connected lengths from Dijkstra (bench/movingai.py's, which
it checks against the official optima). hpfvva plans each instance (grid 0.25 map cells, the route shortened within
the path's homotopy class and ended at the goal: hpfvva bench movingai's plan_goal) and OMPL's PRM* is given
`--seconds` on the same instance with bench/ompl_compare.py's cell-exact motion validator (no corner cut, no
clearance). On the maps of at most 64 x 64 cells the table adds a lower bound over every homotopy class: the
shortest path keeping the margin (bench/ompl_compare.py's visibility graph over the cells buffered by it), so that
a miss of the target shows whether the class or the margin decides it. --doc writes the table into
docs/benchmarks.md between its markers.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
MAPS = ROOT / "scenarios" / "maps"
DOC = ROOT / "docs" / "benchmarks.md"
MARGIN = 0.5 * 0.25 * 2 ** 0.5  # the planner's default margin on the 0.25-cell grid: half a cell diagonal
MARKS = ("<!-- route_maps -->", "<!-- /route_maps -->")
OFFICIAL = ("random-32-32-10.map", "random-32-32-10-random-1.scen", 40)
THEIRS = ["maze-32-32-2.map", "room-32-32-4.map", "den312d.map", "maze-128-128-2.map"]  # bench/movingai.py's
MORE = ["warehouse-10-20-10-2-1.map", "Berlin_1_256.map", "empty-48-48.map", "ht_chantry.map", "lak303d.map"]
KIND = {"random-32-32-10.map": "random", "maze-32-32-2.map": "maze", "room-32-32-4.map": "room",
        "den312d.map": "game (Dragon Age)", "maze-128-128-2.map": "maze", "warehouse-10-20-10-2-1.map": "warehouse",
        "Berlin_1_256.map": "street", "empty-48-48.map": "empty", "ht_chantry.map": "game (Dragon Age 2)",
        "lak303d.map": "game (Dragon Age)"}


def instances(name: str, per_map: int, rng: np.random.Generator) -> list[dict]:
    from hpfvva.scenario.maps import read_scen
    from movingai import drawn

    if name == OFFICIAL[0]:
        return read_scen(MAPS / OFFICIAL[1])[:: OFFICIAL[2]]
    return [{**s, "bucket": int(s["optimal"] // 4)} for s in drawn(MAPS / name, per_map, rng)]  # MovingAI's buckets


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--per-map", type=int, default=10, help="instances drawn per map (default 10)")
    ap.add_argument("--seconds", type=float, default=5.0, help="PRM*'s time per query (default 5)")
    ap.add_argument("--doc", action="store_true", help="write the table into docs/benchmarks.md")
    args = ap.parse_args()
    sys.path.insert(0, str(ROOT / "bench"))
    from hpfvva.movingai_bench import plan_goal
    from hpfvva.scenario.maps import OCCUPIED, read_movingai
    from ompl_compare import ompl_plan, route_clearance, shortest_any_class

    rng = np.random.default_rng(33)
    rows = []
    for name in [OFFICIAL[0], *THEIRS, *MORE]:
        insts = instances(name, args.per_map, rng)
        free = read_movingai(MAPS / name, 1.0).state != OCCUPIED
        height = free.shape[0]
        ours, prm, t_ours, t_prm, clear = [], [], 0.0, 0.0, []
        for k, inst in enumerate(insts):
            t = time.perf_counter()
            r = plan_goal(MAPS / name, 0.25, height, inst["goal"], [(k, inst)])[0]
            t_ours += time.perf_counter() - t
            ours.append(r["ratio"])
            if "route" in r and (~free).any():  # measured here, on the map file's cells, not by the route's report
                clear.append(route_clearance(free, r["route"]))
            st = (inst["start"][0] + 0.5, height - inst["start"][1] - 0.5)
            gl = (inst["goal"][0] + 0.5, height - inst["goal"][1] - 0.5)
            t = time.perf_counter()
            length = ompl_plan(free, st, gl, "PRM*", args.seconds)
            t_prm += time.perf_counter() - t
            prm.append(None if length is None else length / inst["optimal"])
        bound = None
        if free.size <= 64 * 64:  # the visibility graph's cost grows with the square of the polygon's vertices
            pairs = [((i["start"][0] + 0.5, height - i["start"][1] - 0.5),
                      (i["goal"][0] + 0.5, height - i["goal"][1] - 0.5)) for i in insts]
            lengths = shortest_any_class(free, pairs, MARGIN)
            bound = float(np.median([x / i["optimal"] for x, i in zip(lengths, insts, strict=True)]))
        a = np.array([x for x in ours if x is not None])
        b = np.array([x for x in prm if x is not None])
        rows.append({"map": name, "kind": KIND[name], "size": f"{free.shape[1]} x {free.shape[0]}", "n": len(insts),
                     "ours_solved": len(a), "ours_median": float(np.median(a)) if len(a) else None,
                     "prm_solved": len(b), "prm_median": float(np.median(b)) if len(b) else None,
                     "bound_median": bound, "ours_s": t_ours / len(insts), "prm_s": t_prm / len(insts),
                     "clearance": min(clear) if clear else None})
        print(f"{name}: hpfvva {rows[-1]['ours_median']}, PRM* {rows[-1]['prm_median']}", file=sys.stderr)
    medians = [(r["ours_median"], r["prm_median"]) for r in rows if r["ours_median"] and r["prm_median"]]
    at_most = sum(o <= p for o, p in medians)
    every_ours = [r for r in rows]
    lines = [f"One run of `python bench/route_maps.py --per-map {args.per_map} --seconds {args.seconds:g} --doc` "
             f"(instances: every {OFFICIAL[2]}th official one of random-32-32-10, {args.per_map} drawn on each other "
             "map with default_rng(33)):", "",
             "| map | kind | cells | instances | hpfvva route / optimal, median | PRM* " + f"{args.seconds:g}"
             + " s, median | any class keeping the margin (a bound), median | hpfvva s per query | PRM* s per query "
             "| route's least clearance, cells |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in every_ours:
        def med(v, n, m):
            return f"none of {m} solved" if v is None else f"{v:.3f}" + ("" if n == m else f" ({n} of {m} solved)")
        lines.append(f"| {r['map'].removesuffix('.map')} | {r['kind']} | {r['size']} | {r['n']} | "
                     f"{med(r['ours_median'], r['ours_solved'], r['n'])} | "
                     f"{med(r['prm_median'], r['prm_solved'], r['n'])} | "
                     f"{'-' if r['bound_median'] is None else format(r['bound_median'], '.3f')} | "
                     f"{r['ours_s']:.3f} | {r['prm_s']:.2f} | "
                     f"{'-' if r['clearance'] is None else format(r['clearance'], '.4f')} |")
    least = min(r["clearance"] for r in rows if r["clearance"] is not None)
    bounded = [r for r in rows if r["bound_median"] is not None and r["ours_median"] is not None]
    at_bound = [r["map"].removesuffix(".map") for r in bounded if r["ours_median"] <= r["bound_median"] + 5e-4]
    lines += ["", f"hpfvva's median is at most PRM*'s on {at_most} of the {len(medians)} maps. The least clearance "
              f"of any route: {least:.4f} cells, against the margin {0.125 * 2 ** 0.5:.4f} (half a diagonal of the "
              "0.25-cell grid). On the maps with a bound, hpfvva's median is the bound's to the table's three "
              f"decimals on {', '.join(at_bound) or 'none'} (the shortest margin-keeping route lies in the harmonic "
              "path's class there), and above it elsewhere."]
    table = "\n".join(lines)
    print(table)
    if args.doc:
        from doc_table import write_between

        write_between(MARKS, table, DOC)


if __name__ == "__main__":
    main()
