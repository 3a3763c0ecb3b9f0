"""The planner's two linear solvers on the bundled planning scenarios: [solver] method = "direct" (CHOLMOD)
and "multigrid" (HYPRE PFMG-PCG), one after the other in the same process. Printed per scenario and method:
status, path length, flat cells, CG iterations, solve levels and wall seconds; then the largest difference of
ln W between the two fields and of the paths' end points.

    python bench/solver_methods.py
"""

from __future__ import annotations

import time
from pathlib import Path

import hpfvva
import numpy as np

ROOT = Path(__file__).resolve().parent.parent / "scenarios"
NAMES = ["maze-2d.toml", "room-3d.toml", "weighted-detour.toml", "quickstart.toml"]


def main() -> None:
    for name in NAMES:
        plans = {}
        for method in ("direct", "multigrid"):
            sc = hpfvva.load_scenario(ROOT / name)
            sc.solver.method = method
            t0 = time.perf_counter()
            p = hpfvva.plan(sc)
            wall = time.perf_counter() - t0
            s = p.summary()
            plans[method] = p
            print(f"{name:>22} {method:>9}: {s['status']}, path {s['path_length']:.4f}, flat {s['flat_cells']}, "
                  f"iterations {s['solver']['iterations']}, levels {s['solver']['levels']}, {wall:.2f} s")
        a, b = plans["direct"].field.log_attraction, plans["multigrid"].field.log_attraction
        ok = np.isfinite(a) & np.isfinite(b)
        end = np.linalg.norm(plans["direct"].path[-1] - plans["multigrid"].path[-1])
        print(f"{'':>22} max |ln W difference| {np.max(np.abs(a[ok] - b[ok])):.3g}, path end points {end:.3g} apart")


if __name__ == "__main__":
    main()
