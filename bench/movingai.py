"""The planner on MovingAI grid benchmarks (movingai.com/benchmarks): per map, the fraction of instances reached,
the ratio of the planned path length to the optimal 8-connected length, and the time per plan.

The instances of random-32-32-10 are the benchmark's own .scen file (bundled in scenarios/maps/). For the other
bundled maps no .scen file is shipped: instances are drawn at random (seeded) from the largest connected free
region and their optimal 8-connected lengths (diagonal sqrt 2, no corner cutting, as the benchmark defines them)
come from Dijkstra's algorithm in scipy.sparse.csgraph. That Dijkstra is first checked against the official
.scen optima of random-32-32-10 (every instance, to 1e-6).

The planned length is the traced path's arc length plus the straight remainder from its end to the goal (the
path stops at the goal region). A ratio below 1 is possible: the field's path is not bound to the 8 grid
directions.

    python bench/movingai.py                 # every 8th official instance, 12 per other map
    python bench/movingai.py --every 1 --per-map 40 --resolution 0.25
    python bench/movingai.py --json out.json
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import hpfvva
import numpy as np
from hpfvva.movingai_bench import cell_centre, scenario
from hpfvva.scenario.maps import OCCUPIED, read_movingai, read_scen

MAPS = Path(__file__).resolve().parent.parent / "scenarios" / "maps"
OFFICIAL = {"random-32-32-10.map": "random-32-32-10-random-1.scen"}
OTHERS = ["maze-32-32-2.map", "room-32-32-4.map", "den312d.map", "maze-128-128-2.map"]


def octile_dijkstra(free: np.ndarray, start: tuple[int, int]) -> np.ndarray:
    """Optimal 8-connected lengths from start = (x, y) = (column, row) to every cell (inf where unreachable);
    a diagonal step needs both orthogonal neighbours free (MovingAI's rule)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    h, w = free.shape
    idx = np.arange(h * w).reshape(h, w)
    rows, cols, wts = [], [], []
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
        r0, r1 = max(0, -dr), h - max(0, dr)
        c0, c1 = max(0, -dc), w - max(0, dc)
        a = free[r0:r1, c0:c1] & free[r0 + dr:r1 + dr, c0 + dc:c1 + dc]
        if dr and dc:
            a &= free[r0 + dr:r1 + dr, c0:c1] & free[r0:r1, c0 + dc:c1 + dc]
        u, v = idx[r0:r1, c0:c1][a], idx[r0 + dr:r1 + dr, c0 + dc:c1 + dc][a]
        rows += [u, v]
        cols += [v, u]
        wts += [np.full(len(u), math.sqrt(2.0) if dr and dc else 1.0)] * 2
    g = coo_matrix((np.concatenate(wts), (np.concatenate(rows), np.concatenate(cols))), shape=(h * w, h * w)).tocsr()
    return dijkstra(g, indices=idx[start[1], start[0]]).reshape(h, w)


def run_map(map_file: Path, instances: list[dict], resolution: float) -> dict:
    sc = scenario(map_file, resolution, [0.5, 0.5], [0.5, 0.5])
    height = sc.world.obstacles[0].data.state.shape[0]
    reached, ratios, seconds = 0, [], []
    for inst in instances:
        (sx, sy), (gx, gy) = inst["start"], inst["goal"]
        sc.vehicle.position = np.array(cell_centre((sx, sy), height) + [0.0])
        sc.field.goal = np.array(cell_centre((gx, gy), height))
        t0 = time.perf_counter()
        p = hpfvva.plan(sc)
        seconds.append(time.perf_counter() - t0)
        s = p.summary()
        if s["status"] == "reached":
            reached += 1
            length = s["path_length"] + float(np.linalg.norm(p.path[-1] - sc.field.goal))
            ratios.append(length / inst["optimal"])
    r = np.array(ratios)
    return {"map": map_file.name, "instances": len(instances), "reached": reached,
            "fraction_reached": reached / max(len(instances), 1),
            "ratio_mean": float(r.mean()) if len(r) else None, "ratio_min": float(r.min()) if len(r) else None,
            "ratio_max": float(r.max()) if len(r) else None, "seconds_per_plan": float(np.mean(seconds)),
            "resolution": resolution}


def check_dijkstra(map_file: Path, scen: list[dict]) -> float:
    free = read_movingai(map_file, 1.0).state != OCCUPIED
    worst = 0.0
    by_start: dict = {}
    for inst in scen:
        by_start.setdefault(inst["start"], []).append(inst)
    for start, group in by_start.items():
        dist = octile_dijkstra(free, start)
        for inst in group:
            gx, gy = inst["goal"]
            worst = max(worst, abs(dist[gy, gx] - inst["optimal"]))
    return worst


def drawn(map_file: Path, n: int, rng: np.random.Generator) -> list[dict]:
    from scipy import ndimage

    free = read_movingai(map_file, 1.0).state != OCCUPIED
    lab, _ = ndimage.label(free, structure=np.ones((3, 3)))
    sizes = np.bincount(lab.ravel())
    sizes[0] = 0
    cells = np.argwhere(lab == np.argmax(sizes))
    out = []
    while len(out) < n:
        (sr, sc_), (gr, gc) = cells[rng.choice(len(cells), 2, replace=False)]
        d = octile_dijkstra(free, (int(sc_), int(sr)))[gr, gc]
        if np.isfinite(d) and d >= 4:
            out.append({"start": (int(sc_), int(sr)), "goal": (int(gc), int(gr)), "optimal": float(d)})
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--every", type=int, default=8, help="take every k-th official instance (default 8)")
    ap.add_argument("--per-map", type=int, default=12, help="instances drawn per other map (default 12)")
    ap.add_argument("--resolution", type=float, default=0.25, help="grid spacing in map cells (default 0.25)")
    ap.add_argument("--json", type=Path, help="also write the rows as JSON")
    args = ap.parse_args()
    rows = []
    for name, scen_name in OFFICIAL.items():
        scen = read_scen(MAPS / scen_name)
        print(f"Dijkstra vs the official optima of {name}: max |difference| "
              f"{check_dijkstra(MAPS / name, scen):.2e} over {len(scen)} instances")
        rows.append(run_map(MAPS / name, scen[:: args.every], args.resolution))
    rng = np.random.default_rng(12)
    for name in OTHERS:
        rows.append(run_map(MAPS / name, drawn(MAPS / name, args.per_map, rng), args.resolution))
    print(f"{'map':>22} {'instances':>9} {'reached':>8} {'length / optimal (mean, min, max)':>34} {'s/plan':>8}")
    for r in rows:
        ratio = ("-" if r["ratio_mean"] is None else
                 f"{r['ratio_mean']:.3f} ({r['ratio_min']:.3f}, {r['ratio_max']:.3f})")
        print(f"{r['map']:>22} {r['instances']:>9} {r['fraction_reached']:>8.0%} {ratio:>34} "
              f"{r['seconds_per_plan']:>8.3f}")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2) + "\n")


if __name__ == "__main__":
    main()
