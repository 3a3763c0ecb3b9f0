"""Benchmark: the planner's solvers at scale, every solver on the same matrix in one run.

The problem of bench/planner_vs_spsolve.py (unit box, walls and a sphere of radius 0.2 as obstacles, a goal
region of radius 0.03 at (0.85, ...)). Each measurement runs in its own child process, so that its peak resident
memory (ru_maxrss) is its own:

- `hpfvva multigrid`: `_core.planner.plan` with [solver] method = "multigrid" (node classification, stencil
  assembly, PFMG set-up, PCG to 1e-10, the deep remainders): the planner solve (`timings.solve`). It saves its
  Dirichlet mask and solution for the others.
- `mpiexec -n 2`: the same plan split over 2 MPI ranks (rank 0's figures), its solution compared with 1 rank's.
- `pyamg SA-CG`: pyamg's smoothed aggregation as the preconditioner of CG, to the same relative residual 1e-10, on
  the identical matrix (the planner's Dirichlet mask, assembled by `_core.planner.assemble_laplacian`): set-up and
  solve, not the assembly.
- `direct`: the planner with method = "direct" (CHOLMOD), where its factor fits in memory.
- `HYPRE alone`: `_core.planner.MultigridSolver` on the planner's Dirichlet mask (set-up and PCG to 1e-10, from
  zero), in one process and under `mpiexec -n 2`: no classification, no extended range, no deep remainder. The
  floor under the planner's multigrid solve on this machine.

Then the replan benchmark: a 65^3 world with a static obstacle and a moving sphere, 20 replans by the Replanner
(warm-started multigrid) against 20 cold plans of the same worlds.

    python bench/multigrid_scale.py             # 3-D 65^3, 129^3, 257^3; 2-D 1025^2; the replans
    python bench/multigrid_scale.py --quick     # 3-D 65^3 and the replans only
    python bench/multigrid_scale.py --grids 2:1025,3:129   # these grids only
    python bench/multigrid_scale.py --maze      # the 64-wall maze on 1024^2 cells with method = "auto"
    python bench/multigrid_scale.py --flight    # the replans of a 65^3 flight (bench/scenarios/replan-65.toml)
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
MPI_ENV = {"OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1",
           "OMPI_MCA_rmaps_base_oversubscribe": "1"}


def settings(dims: int, n: int, method: str):
    from hpfvva import _core

    h = 1.0 / (n - 1)
    st = _core.planner.PlannerSettings()
    st.grid = _core.geometry.Grid.from_box(dims, [0.0, 0.0, 0.0], [1.0, 1.0, 1.0 if dims == 3 else 0.0], h)
    pad = [0.0] * (3 - dims)
    st.obstacles = [_core.geometry.SphereShape(dims, [0.5] * dims + pad, 0.2)]
    st.goal = [0.85] * dims + pad
    st.goal_radius = 0.03
    st.start = [0.15] * dims + pad
    st.margin = 0.0
    st.compute_path = False
    st.method = getattr(_core.planner.SolverMethod, method)
    return st


def peak_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def run_planner(dims: int, n: int, method: str, save: str | None) -> dict:
    import numpy as np
    from hpfvva import _core

    st = settings(dims, n, method)
    t = time.perf_counter()
    r = _core.planner.plan(st)
    wall = time.perf_counter() - t
    rank = _core.planner.mpi_world()[0] if r.solver.method.name == "multigrid" else 0
    out = {"seconds": r.timings.solve, "wall": wall, "method": r.solver.method.name, "ranks": r.solver.ranks,
           "iterations": r.solver.iterations, "levels": r.solver.levels, "unknowns": r.nodes.unknowns,
           "flat_cells": r.nodes.flat_cells, "rank": rank,
           "assemble": r.timings.assemble, "setup": r.timings.factor, "cg": r.timings.triangular}
    if save and rank == 0:
        kind = r.field.kind().ravel()
        np.save(Path(save) / "dirichlet.npy", (kind != 0).astype(np.uint8))
        np.save(Path(save) / "goal.npy", kind == 2)
        np.save(Path(save) / f"w-{method}-{r.solver.ranks}.npy", np.exp(r.field.log_attraction().ravel()))
    out["peak_mib"] = peak_mib()
    return out


def run_pyamg(dims: int, n: int, save: str) -> dict:
    import numpy as np
    import pyamg
    import scipy.sparse as sp
    from hpfvva import _core

    st = settings(dims, n, "multigrid")
    dirichlet = np.load(Path(save) / "dirichlet.npy")
    goal = np.load(Path(save) / "goal.npy")
    colptr, rowind, vals, nodes = _core.planner.assemble_laplacian(st.grid, dirichlet, False)
    m = len(colptr) - 1
    upper = sp.csc_matrix((vals, rowind, colptr), shape=(m, m))
    a = (upper + upper.T - sp.diags(upper.diagonal())).tocsr()
    del upper
    # b: the couplings of the unknowns to the goal nodes (W = 1), from the 2d-point stencil of unit weights
    unk = np.full(st.grid.size, -1)
    unk[nodes] = np.arange(m)
    shape = tuple(st.grid.shape)[:dims]
    idx = np.arange(st.grid.size).reshape(shape)
    b = np.zeros(m)
    for axis in range(dims):
        for lo, hi in ((slice(None, -1), slice(1, None)), (slice(1, None), slice(None, -1))):
            src = [slice(None)] * dims
            dst = [slice(None)] * dims
            src[axis], dst[axis] = lo, hi
            s, d = idx[tuple(src)].ravel(), idx[tuple(dst)].ravel()
            sel = (unk[s] >= 0) & goal[d]
            np.add.at(b, unk[s[sel]], 1.0)
    t = time.perf_counter()
    ml = pyamg.smoothed_aggregation_solver(a, symmetry="symmetric")
    setup = time.perf_counter() - t
    residuals: list[float] = []
    x = ml.solve(b, tol=1e-10, accel="cg", maxiter=500, residuals=residuals)
    seconds = time.perf_counter() - t
    w = np.where(goal, 1.0, 0.0)
    w[nodes] = x
    np.save(Path(save) / "w-pyamg.npy", w)
    return {"seconds": seconds, "setup": setup, "iterations": len(residuals) - 1,
            "relative_residual": float(np.linalg.norm(b - a @ x) / np.linalg.norm(b)), "peak_mib": peak_mib()}


def run_hypre(dims: int, n: int, save: str) -> dict:
    """HYPRE alone: `_core.planner.MultigridSolver` (PFMG-preconditioned CG to 1e-10) on the planner's own Dirichlet
    mask, from zero: its set-up and solve, without the node classification, the extended range, the deep
    remainders or the field. The floor under the planner's multigrid solve on this machine."""
    import numpy as np
    from hpfvva import _core

    st = settings(dims, n, "multigrid")
    dirichlet = np.load(Path(save) / "dirichlet.npy")
    goal = np.load(Path(save) / "goal.npy")
    rank = _core.planner.mpi_world()[0]  # MPI's start (once a process) is not the solve's, as in plan()
    t = time.perf_counter()
    mg = _core.planner.MultigridSolver(st.grid, 1e-10, 500)
    mg.set_operator(dirichlet)
    setup = time.perf_counter() - t
    x = mg.solve(goal.astype(float)).ravel()
    seconds = time.perf_counter() - t
    if rank == 0:
        np.save(Path(save) / f"w-hypre-{mg.ranks}.npy", np.where(dirichlet == 1, goal.astype(float), np.maximum(x, 0)))
    return {"seconds": seconds, "setup": setup, "iterations": mg.iterations, "ranks": mg.ranks,
            "relative_residual": mg.relative_residual, "peak_mib": peak_mib(), "rank": rank}


def child(args: list[str], timeout: float, mpi: int = 0) -> dict:
    return child_of(Path(__file__), args, timeout, mpi)


def child_of(script: Path, args: list[str], timeout: float, mpi: int = 0) -> dict:
    """`python SCRIPT --one ARGS` (under `mpiexec -n MPI` when given) in a process of its own: the JSON line it
    prints, or {"seconds": None, "note": why} when it timed out or failed."""
    cmd = [sys.executable, str(script), "--one", *args]
    env = dict(os.environ)
    if mpi:  # each rank its share of the cores for its threads (OpenBLAS), as the CLI sets it under mpiexec
        cmd = ["mpiexec", "-n", str(mpi), *cmd]
        env.update(MPI_ENV)
        env.setdefault("OMP_NUM_THREADS", str(max(1, (os.cpu_count() or 1) // mpi)))
    try:
        res = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env)
    except subprocess.TimeoutExpired:
        return {"seconds": None, "note": f"timeout {timeout:.0f} s"}
    if res.returncode != 0:
        return {"seconds": None, "note": (res.stderr.strip().splitlines() or ["failed"])[-1][:160]}
    lines = [ln for ln in res.stdout.splitlines() if ln.startswith("{")]
    return json.loads(lines[0])


def difference(save: str, a: str, b: str) -> float | None:
    import numpy as np

    pa, pb = Path(save) / a, Path(save) / b
    if not (pa.exists() and pb.exists()):
        return None
    return float(np.max(np.abs(np.load(pa) - np.load(pb))))


def fmt(v, spec=".3f") -> str:
    return "-" if v is None else format(v, spec)


def scale(grids: list[tuple[int, int]], timeout: float) -> list[dict]:
    rows = []
    print(f"{'grid':>7} {'nodes':>10} | {'hpfvva s':>8} {'MiB':>6} {'its':>4} | {'mpi-2 s':>7} {'MiB':>6} | "
          f"{'pyamg s':>8} {'MiB':>6} {'its':>4} | {'direct s':>8} {'MiB':>6} | {'pyamg/hpfvva':>12} "
          f"{'pyamg/mpi-2':>11} {'1/2 ranks':>9} | {'HYPRE s':>7} {'-n 2 s':>7} | max|dW| mpi, pyamg, HYPRE",
          flush=True)
    for dims, n in grids:
        save = tempfile.mkdtemp(prefix="hpfvva-bench-")
        try:
            g = [str(dims), str(n)]
            ours = child(["planner", *g, "multigrid", save], timeout)
            mpi2 = child(["planner", *g, "multigrid", save], timeout, mpi=2) if n ** dims > 65 ** 3 else {}
            # pyamg beyond 129^3 and the direct factor beyond 65^3 (3-D) would need more memory than the machine has
            amg = child(["pyamg", *g, save], timeout) if n ** dims <= 129 ** 3 else {"note": "not run (memory)"}
            fits = n ** dims <= (65 ** 3 if dims == 3 else 1025 ** 2)
            direct = child(["planner", *g, "direct", ""], timeout) if fits else {"note": "not run (memory)"}
            # HYPRE alone on the same mask: the floor under the planner's solve (one process, and two ranks)
            bare = child(["hypre", *g, save], timeout)
            bare2 = child(["hypre", *g, save], timeout, mpi=2) if n ** dims > 65 ** 3 else {}
            d_mpi = difference(save, "w-multigrid-1.npy", "w-multigrid-2.npy")
            d_bare = difference(save, "w-multigrid-1.npy", "w-hypre-1.npy")
            d_amg = difference(save, "w-multigrid-1.npy", "w-pyamg.npy")
        finally:
            shutil.rmtree(save, ignore_errors=True)
        ratio = amg["seconds"] / ours["seconds"] if amg.get("seconds") and ours.get("seconds") else None
        ratio2 = amg["seconds"] / mpi2["seconds"] if amg.get("seconds") and mpi2.get("seconds") else None
        speed2 = ours["seconds"] / mpi2["seconds"] if mpi2.get("seconds") and ours.get("seconds") else None
        label = f"{n}^{dims}"
        print(f"{label:>7} {n ** dims:>10} | {fmt(ours.get('seconds')):>8} {fmt(ours.get('peak_mib'), '.0f'):>6} "
              f"{ours.get('iterations', '-'):>4} | {fmt(mpi2.get('seconds')):>7} "
              f"{fmt(mpi2.get('peak_mib'), '.0f'):>6} | "
              f"{fmt(amg.get('seconds')):>8} {fmt(amg.get('peak_mib'), '.0f'):>6} {amg.get('iterations', '-'):>4} | "
              f"{fmt(direct.get('seconds')):>8} {fmt(direct.get('peak_mib'), '.0f'):>6} | {fmt(ratio, '.1f'):>12} "
              f"{fmt(ratio2, '.1f'):>11} "
              f"{fmt(speed2, '.2f'):>9} | {fmt(bare.get('seconds')):>7} {fmt(bare2.get('seconds')):>7} | "
              f"{fmt(d_mpi, '.2g')}, {fmt(d_amg, '.2g')}, {fmt(d_bare, '.2g')}", flush=True)
        for name, r in (("hpfvva", ours), ("mpiexec -n 2", mpi2), ("pyamg", amg), ("direct", direct),
                        ("HYPRE alone", bare), ("HYPRE alone, -n 2", bare2)):
            if r.get("note"):
                print(f"{'':>7} {name}: {r['note']}", flush=True)
        rows.append({"grid": label, "hpfvva": ours, "mpi2": mpi2, "pyamg": amg, "direct": direct,
                     "pyamg_over_hpfvva": ratio, "pyamg_over_mpi2": ratio2, "one_over_two_ranks": speed2,
                     "hypre_alone": bare, "hypre_alone_mpi2": bare2, "max_dw_mpi": d_mpi, "max_dw_pyamg": d_amg,
                     "max_dw_hypre_alone": d_bare})
    return rows


def run_replans(count: int, tolerance: float = 1e-10) -> dict:
    """20 replans of a 65^3 world (a box obstacle, a sphere of radius 0.1 moving across) by the Replanner against
    a cold plan of each of the same worlds. `tolerance`: the replans' CG tolerance (the cold plans keep 1e-10),
    a cheaper stopping rule whose field the certificate still guards."""
    import numpy as np
    from hpfvva import _core

    st = settings(3, 65, "multigrid")
    st.obstacles = [_core.geometry.BoxShape(3, [0.3, 0.3, 0.0], [0.45, 0.7, 0.6])]
    st.margin = -1.0
    st.tolerance = tolerance
    t = time.perf_counter()
    rp = _core.planner.Replanner(st)
    build = time.perf_counter() - t
    centres = [[0.2 + 0.5 * k / (count - 1), 0.5, 0.75] for k in range(count)]
    replan, cold, its, diff = [], [], [], 0.0
    for c in centres:
        t = time.perf_counter()
        f = rp.replan([c], [0.1])
        replan.append(time.perf_counter() - t)
        moved = settings(3, 65, "multigrid")
        moved.obstacles = [*st.obstacles, _core.geometry.SphereShape(3, c, 0.1)]
        moved.margin = -1.0
        t = time.perf_counter()
        r = _core.planner.plan(moved)
        cold.append(time.perf_counter() - t)
        its.append(r.solver.iterations)
        a, b = f.log_attraction(), r.field.log_attraction()
        ok = np.isfinite(a) & np.isfinite(b) & (f.kind() == r.field.kind())
        diff = max(diff, float(np.max(np.abs(a[ok] - b[ok]))))
    return {"replans": count, "method": rp.method.name, "replanner_build": build,
            "mean_replan": float(np.mean(replan)), "mean_cold": float(np.mean(cold)),
            "replan_iterations": rp.iterations / count, "cold_iterations": float(np.mean(its)),
            "max_ln_w_difference": diff, "last_flat_cells": rp.last_flat_cells, "peak_mib": peak_mib()}


def flight() -> dict:
    """The replans of a real run: bench/scenarios/replan-65.toml (65^3 nodes, a wall with a window, one vehicle
    avoiding another that crosses its route), as summary.json reports them."""
    import hpfvva

    s = hpfvva.run(hpfvva.load_scenario(HERE / "scenarios" / "replan-65.toml")).summary()
    r = s["replanning"]["a"]
    return {"status": s["status"], "min_separation": s["min_separation"], **r,
            "cold_over_replan": r["cold_solve_seconds"] / r["replan_seconds"]}


def deep_maze() -> dict:
    """The zig-zag maze of tests/python/test_planner_api.py with 64 walls on 1024^2 cells (1 - V down to about
    10^-5216), planned with method = "auto"."""
    import math

    import hpfvva

    sys.path.insert(0, str(HERE.parent / "tests" / "python"))
    from test_planner_api import maze_scenario

    sc = maze_scenario(Path(tempfile.mkdtemp(prefix="hpfvva-maze-")), 64, 1024)
    t = time.perf_counter()
    s = hpfvva.plan(sc).summary()
    return {"seconds": time.perf_counter() - t, "method": s["solver"]["method"], "levels": s["solver"]["levels"],
            "flat_cells": s["flat_cells"], "status": s["status"],
            "min_log10_attraction": s["solver"]["min_log_attraction"] / math.log(10.0), "peak_mib": peak_mib()}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--one", nargs="+")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--grids", help="only these grids, e.g. 3:129,2:1025 (and no replans)")
    ap.add_argument("--flight", action="store_true",
                    help="only the replans of a flight: bench/scenarios/replan-65.toml (summary.json's figures)")
    ap.add_argument("--maze", action="store_true",
                    help="only the deep maze at scale: 64 walls on 1024^2 cells, [solver] method = auto")
    ap.add_argument("--timeout", type=float, default=900.0)
    ap.add_argument("--json", help="write the results here too")
    args = ap.parse_args()
    if args.one:
        kind, rest = args.one[0], args.one[1:]
        if kind == "planner":
            out = run_planner(int(rest[0]), int(rest[1]), rest[2], rest[3] or None)
            if out["rank"] == 0:
                print(json.dumps(out))
        elif kind == "hypre":
            out = run_hypre(int(rest[0]), int(rest[1]), rest[2])
            if out["rank"] == 0:
                print(json.dumps(out))
        elif kind == "pyamg":
            print(json.dumps(run_pyamg(int(rest[0]), int(rest[1]), rest[2])))
        else:
            print(json.dumps(run_replans(int(rest[0]), *(float(t) for t in rest[1:2]))))
        return
    if args.maze:
        print(json.dumps(deep_maze()))
        return
    if args.flight:
        print(json.dumps(flight()))
        return
    grids = [(3, 65)] if args.quick else [(3, 65), (3, 129), (3, 257), (2, 1025)]
    if args.grids:
        grids = [(int(d), int(n)) for d, n in (g.split(":") for g in args.grids.split(","))]
    rows = scale(grids, args.timeout)
    rep = child(["replans", "20"], args.timeout) if not args.grids else {"note": "not run (--grids)"}
    if rep.get("note"):
        print(f"replans: {rep['note']}")
    else:
        print(f"\n65^3, {rep['replans']} replans ({rep['method']}): mean replan {rep['mean_replan']:.3f} s "
              f"({rep['replan_iterations']:.1f} CG iterations), mean cold plan {rep['mean_cold']:.3f} s "
              f"({rep['cold_iterations']:.1f} iterations): {rep['mean_cold'] / rep['mean_replan']:.2f}x; "
              f"max |ln W| difference {rep['max_ln_w_difference']:.2g}; "
              f"replanner set-up {rep['replanner_build']:.2f} s")
    if args.json:
        Path(args.json).write_text(json.dumps({"scale": rows, "replans": rep}, indent=2))
    print(f"\nmachine: {os.cpu_count()} cores; seconds: the planner's timings.solve (hpfvva, direct), set-up + "
          "solve (pyamg, HYPRE alone); MiB: each child's peak resident memory.")


if __name__ == "__main__":
    main()
