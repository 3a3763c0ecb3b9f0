"""Benchmark: the harmonic planner's solve against scipy.sparse.linalg.spsolve on the same grids.

Each measurement runs in a child process so that its peak memory (ru_maxrss) is its own. The grids are a
unit box with the outer boundary and a spherical obstacle as V = 1 and a small goal region as V = 0.

    python bench/planner_vs_spsolve.py            # all grids: 2-D 257^2, 513^2, 1025^2; 3-D 33^3, 65^3
    python bench/planner_vs_spsolve.py --quick    # 2-D 257^2 and 3-D 33^3 only
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time

GRIDS = [(2, 257), (2, 513), (2, 1025), (3, 33), (3, 65)]


def problem(dims: int, n: int):
    import numpy as np
    from hpfvva import _core

    h = 1.0 / (n - 1)
    hi = [1.0, 1.0, 1.0 if dims == 3 else 0.0]
    grid = _core.geometry.Grid.from_box(dims, [0.0, 0.0, 0.0], hi, h)
    shape = grid.shape
    coords = np.meshgrid(*[np.arange(k) * h for k in shape], indexing="ij")
    pts = np.stack([c.ravel() for c in coords], axis=1)
    centre = np.array([0.5] * dims)
    goal = np.array([0.85] * dims)
    obstacle = np.linalg.norm(pts - centre, axis=1) < 0.2
    boundary = np.any((pts <= 0.5 * h) | (pts >= 1 - 0.5 * h), axis=1)
    is_goal = np.linalg.norm(pts - goal, axis=1) < 0.03
    dirichlet = (obstacle | boundary | is_goal).astype(np.uint8)
    values = np.where(is_goal, 1.0, 0.0)  # W = 1 - V: 1 on the goal, 0 on obstacles and walls
    return grid, dirichlet, values, obstacle, goal, centre


def run_one(solver: str, dims: int, n: int) -> dict:
    import numpy as np
    from hpfvva import _core

    grid, dirichlet, values, _obstacle, goal, centre = problem(dims, n)
    out: dict = {"solver": solver, "dims": dims, "n": n, "nodes": int(grid.size)}
    if solver == "planner":
        st = _core.planner.PlannerSettings()
        st.grid = grid
        st.obstacles = [_core.geometry.SphereShape(dims, list(centre) + [0.0] * (3 - dims), 0.2)]
        st.goal = list(goal) + [0.0] * (3 - dims)
        st.goal_radius = 0.03
        st.start = [0.15] * dims + [0.0] * (3 - dims)
        st.compute_path = False
        t = time.perf_counter()
        r = _core.planner.plan(st)
        out["seconds"] = time.perf_counter() - t
        out["solve_seconds"] = r.timings.solve
        out["factor_seconds"] = r.timings.factor
        out["triangular_seconds"] = r.timings.triangular
        out["unknowns"] = r.nodes.unknowns
        out["factor_nonzeros"] = r.solver.factor_nonzeros
        out["flat_cells"] = r.nodes.flat_cells
    elif solver == "cholmod-plain":
        t = time.perf_counter()
        _core.planner.solve_laplacian(grid, dirichlet, values, False, False)
        out["seconds"] = time.perf_counter() - t
    else:
        import scipy.sparse as sp
        from scipy.sparse.linalg import spsolve

        colptr, rowind, vals, nodes = _core.planner.assemble_laplacian(grid, dirichlet, False)
        m = len(colptr) - 1
        upper = sp.csc_matrix((vals, rowind, colptr), shape=(m, m))
        a = (upper + upper.T - sp.diags(upper.diagonal())).tocsc()
        # b: couplings to the goal nodes (W = 1) from the stencil
        full = np.zeros(grid.size)
        full[nodes] = 1.0
        b = np.zeros(m)
        idx = np.arange(grid.size).reshape(grid.shape)
        for axis in range(dims):
            for step in (-1, 1):
                nb = np.roll(idx, -step, axis=axis)
                valid = np.ones(grid.shape, bool)
                sl = [slice(None)] * dims
                sl[axis] = -1 if step == 1 else 0
                valid[tuple(sl)] = False
                src = idx[valid]
                dst = nb[valid]
                unk = np.full(grid.size, -1)
                unk[nodes] = np.arange(m)
                sel = (unk[src] >= 0) & (values[dst] > 0) & (dirichlet[dst] == 1)
                np.add.at(b, unk[src[sel]], values[dst[sel]])
        t = time.perf_counter()
        x = spsolve(a, b)
        out["seconds"] = time.perf_counter() - t
        out["min_solution"] = float(x.min())
    out["peak_rss_mib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    return out


def child(solver: str, dims: int, n: int, timeout: float) -> dict:
    cmd = [sys.executable, __file__, "--one", solver, str(dims), str(n)]
    try:
        res = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return {"solver": solver, "dims": dims, "n": n, "seconds": None, "note": f"timeout {timeout:.0f} s"}
    if res.returncode != 0:
        return {"solver": solver, "dims": dims, "n": n, "seconds": None, "note": res.stderr.strip()[-200:]}
    return json.loads(res.stdout)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--one", nargs=3)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--timeout", type=float, default=900.0)
    ap.add_argument("--json", help="write the results here too")
    args = ap.parse_args()
    if args.one:
        print(json.dumps(run_one(args.one[0], int(args.one[1]), int(args.one[2]))))
        return
    grids = [(2, 257), (3, 33)] if args.quick else GRIDS
    rows = []
    print(f"{'grid':>8} {'nodes':>9} {'planner s':>10} {'(factor)':>9} {'(extended solves)':>18} {'cholmod s':>10} "
          f"{'spsolve s':>10} {'speed-up':>9} {'planner MiB':>12} {'spsolve MiB':>12}", flush=True)
    for dims, n in grids:
        ours = child("planner", dims, n, args.timeout)
        plain = child("cholmod-plain", dims, n, args.timeout)
        ref = child("spsolve", dims, n, args.timeout)
        label = f"{n}^{dims}"
        ratio = (ref["seconds"] / ours["solve_seconds"]) if ref.get("seconds") and ours.get("solve_seconds") else None

        def fmt(v, spec=".3f"):
            return "-" if v is None else format(v, spec)

        ref_s = fmt(ref.get("seconds")) if ref.get("seconds") else ref.get("note")
        print(f"{label:>8} {ours.get('nodes', 0):>9} {fmt(ours.get('solve_seconds')):>10} "
              f"{fmt(ours.get('factor_seconds')):>9} {fmt(ours.get('triangular_seconds')):>18} "
              f"{fmt(plain.get('seconds')):>10} {ref_s:>10} {fmt(ratio, '.1f'):>9} "
              f"{fmt(ours.get('peak_rss_mib'), '.0f'):>12} {fmt(ref.get('peak_rss_mib'), '.0f'):>12}",
              flush=True)
        rows.append({"grid": label, "planner": ours, "cholmod_plain": plain, "spsolve": ref, "speedup": ratio})
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=2)
    print(f"\nmachine: {os.cpu_count()} cores; planner = assemble + CHOLMOD analyze/factorize + extended-range "
          "triangular solves; speed-up = spsolve seconds / planner seconds, both run in this script.")


if __name__ == "__main__":
    main()
