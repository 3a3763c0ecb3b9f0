"""The kinematic deviation of a run's summary (proposition 3; issue 15): computed in the core against the former
numpy code, on the same rows, in one process, beside the integration it summarises.

    python bench/run_overhead.py
"""

from __future__ import annotations

import time
from pathlib import Path

import hpfvva
import numpy as np
from hpfvva import _core

ROOT = Path(__file__).resolve().parents[1]


def numpy_deviation(points, path):
    a, b = path[:-1], path[1:]
    ab = b - a
    L2 = np.maximum(np.sum(ab * ab, axis=1), 1e-300)
    best = np.full(len(points), np.inf)
    for start in range(0, len(points), 256):
        q = points[start : start + 256, None, :]
        t = np.clip(np.sum((q - a[None]) * ab[None], axis=2) / L2[None], 0.0, 1.0)
        best[start : start + 256] = np.linalg.norm(q - (a[None] + t[..., None] * ab[None]), axis=2).min(axis=1)
    return best


def best_of(f, n=7):
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    print(f"{'scenario':<32} {'rows':>5} {'path pts':>8} {'integration ms':>14} {'numpy dev ms':>12} "
          f"{'core dev ms':>11} {'ratio':>6}")
    for rel in ("scenarios/quickstart.toml", "scenarios/paper/fig43-45-kinematic-vs-dynamic.toml",
                "scenarios/paper/fig46-matched-start.toml"):
        sc = hpfvva.load_scenario(ROOT / rel)
        run = hpfvva.run(sc).runs[0]
        integ = run.result.integrator.wall_seconds
        dims = run.setup.plan.field.dims
        pts = np.ascontiguousarray(run.position[:, :dims])
        path = np.vstack([run.setup.plan.path, run.setup.vehicle.field.goal[None, :]])
        old = best_of(lambda pts=pts, path=path: numpy_deviation(pts, path))
        new = best_of(lambda pts=pts, path=path: _core.planner.polyline_distances(pts, path))
        print(f"{Path(rel).stem:<32} {len(pts):>5} {len(path):>8} {integ * 1e3:>14.1f} {old * 1e3:>12.2f} "
              f"{new * 1e3:>11.2f} {old / new:>6.1f}")
    print("\nnumpy dev / core dev: the summary's kinematic deviation (proposition 3) on the same trajectory rows and "
          "path,\nthe former numpy code against _core.planner.polyline_distances (best of 7).")


if __name__ == "__main__":
    main()
