"""Benchmark (issue 34): how many CG iterations a replan's first iterate saves, on the moving sphere of
bench/multigrid_scale.py (65^3, a box obstacle, a sphere of radius 0.1 moved 20 times by 1.68 cells).

Each world is replanned by the Replanner (its node kinds and its field, solved to the planner's 1e-10); then, for
each step k >= 2, CG on the new operator (the same PFMG-CG as the planner's, `_core.planner.MultigridSolver`) is
started from three first iterates and run to the planner's relative residual 1e-10 of the cold right-hand side:

- `previous`: the last field (what the Replanner does);
- `extrapolated`: the last field plus the last change (linear in time);
- `shifted`: the last field plus the last change moved with the sphere (the displacement it made, by linear
  interpolation), a first iterate that follows the obstacle.

    python bench/replan_first_iterates.py
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from multigrid_scale import settings  # noqa: E402

N = 65
COUNT = 20


def world():
    """The static world (the box) as the Replanner takes it."""
    from hpfvva import _core

    st = settings(3, N, "multigrid")
    st.obstacles = [_core.geometry.BoxShape(3, [0.3, 0.3, 0.0], [0.45, 0.7, 0.6])]
    st.margin = -1.0
    return st


def cg_from(mg, dirichlet: np.ndarray, values: np.ndarray, b_norm: float, x0: np.ndarray) -> int:
    """CG iterations from x0 (its Dirichlet nodes at their values) to 1e-10 of the cold right-hand side."""
    x0 = np.where(dirichlet == 1, values, x0).ravel()
    r = -np.asarray(mg.apply(x0)[0])
    tol = 1e-10 * b_norm / float(np.linalg.norm(r))
    if tol >= 1.0:
        return 0
    mg.solve_source(r, tol)
    return int(mg.iterations)


def measure() -> dict:
    """The mean CG iterations (and each replan's) from each first iterate."""
    from hpfvva import _core
    from scipy import ndimage

    _core.planner.mpi_world()
    h = 1.0 / (N - 1)
    g = _core.geometry.Grid.from_box(3, [0.0, 0.0, 0.0], [1.0, 1.0, 1.0], h)
    centres = [[0.2 + 0.5 * k / (COUNT - 1), 0.5, 0.75] for k in range(COUNT)]
    step = 0.5 / (COUNT - 1) / h  # the sphere's displacement a replan, in cells
    fields: list[np.ndarray] = []
    iterations: dict[str, list[int]] = {"previous": [], "extrapolated": [], "shifted": []}
    rp = _core.planner.Replanner(world())
    for k, c in enumerate(centres):
        f = rp.replan([c], [0.1])
        kind = np.asarray(f.kind()).reshape(N, N, N)
        dirichlet = (kind != 0).astype(np.uint8)
        values = (kind == 2).astype(float)
        w = np.exp(np.asarray(f.log_attraction()).reshape(kind.shape))  # W at the free nodes (0 where -inf)
        x = np.where(kind == 0, w, values)
        if k >= 2:
            mg = _core.planner.MultigridSolver(g, 1e-10, 500)
            mg.set_operator(dirichlet)
            b_norm = float(np.linalg.norm(mg.apply(values.ravel())[0]))
            change = fields[-1] - fields[-2]
            moved = ndimage.shift(change, (step, 0.0, 0.0), order=1, mode="nearest")
            for name, x0 in (("previous", fields[-1]), ("extrapolated", fields[-1] + change),
                             ("shifted", fields[-1] + moved)):
                iterations[name].append(cg_from(mg, dirichlet, values, b_norm, x0))
        fields.append(x)
    return {k: {"mean": float(np.mean(v)), "each": v} for k, v in iterations.items()}


def main() -> None:
    print(json.dumps(measure()))


if __name__ == "__main__":
    main()
