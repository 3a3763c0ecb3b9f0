"""Benchmark (issue 34): the planner's multigrid solve on a real world against its baselines, in one run.

The world: bench/worlds.py's city (60 random buildings, seed 3) at 0.5 m, a 129^3 grid of 1.75 M unknowns, and
at 1 m (65^3). Every measurement runs in a child process of its own, so that its peak resident memory
(ru_maxrss) is its own; the same run measures:

- `certified`: `hpfvva.plan` with [solver] method = "multigrid" (the default, certify = true): the planner's
  `solve_seconds` (assembly, PFMG set-up, CG to 1e-10, the certificate's solve, the deep remainders);
- `floor`: the same with certify = false (every node below 10^3 x tolerance re-solved: the algorithm before);
- `mpiexec -n 2`: the certified plan split over two ranks;
- `pyamg SA-CG`: pyamg's smoothed aggregation as the preconditioner of CG to the same relative residual, on the
  identical matrix (the plan's node kinds), set-up and solve;
- `HYPRE alone`: `_core.planner.MultigridSolver` on the same mask (set-up and PCG to 1e-10 from zero, no
  remainder, no certificate): the floor under the planner's solve;
- at 65^3, the direct extended-range solve (CHOLMOD), the truth the fields are compared with: the largest
  relative difference of W at the free nodes against levels x 1e-3 (the bound docs/planner.md proves).
Then the replans of bench/multigrid_scale.py (a moving sphere) and bench/sensing.py (the 65^3 city flown with
[sensing] at 5 Hz, one process), each against a cold plan of the same world. The paths are compared as the
largest distance from a point of one to the other polyline.

    python bench/solver_floor.py                 # prints the table
    python bench/solver_floor.py --doc           # and writes it into docs/benchmarks.md between its markers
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

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from doc_table import write_between  # noqa: E402
from multigrid_scale import child_of  # noqa: E402
from worlds import CITY_SEED, city  # noqa: E402

DOC = HERE.parent / "docs" / "benchmarks.md"
MARKS = ("<!-- solver_floor -->", "<!-- /solver_floor -->")


def scenario(resolution: float, method: str, certify: bool, work: Path) -> Path:
    import tomli_w

    raw = city(10.0, CITY_SEED, resolution)
    raw.pop("sensing")
    raw["solver"] = {"method": method, "certify": certify}
    path = work / f"city-{resolution:g}-{method}-{int(certify)}.toml"
    path.write_text(tomli_w.dumps(raw))
    return path


def peak_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def one_plan(path: Path, save: Path, tag: str) -> dict:
    import hpfvva
    from hpfvva import _core

    p = hpfvva.plan(hpfvva.load_scenario(path))
    s = p.summary()
    rank = _core.planner.mpi_world()[0] if s["solver"]["method"] == "multigrid" else 0
    if rank == 0:
        np.save(save / f"kind-{tag}.npy", p.field.kind)
        np.save(save / f"lnw-{tag}.npy", p.field.log_attraction)
        np.save(save / f"path-{tag}.npy", np.asarray(p.path))
    sv = s["solver"]
    return {"seconds": s["solve_seconds"], "status": s["status"], "flat_cells": s["flat_cells"],
            "iterations": sv["iterations"], "certificate_iterations": sv.get("certificate_iterations"),
            "levels": sv["levels"], "deep_unknowns": sv["deep_unknowns"], "ranks": sv["ranks"],
            "unknowns": sv["unknowns"], "peak_mib": peak_mib(), "rank": rank}


def laplacian(kind: np.ndarray, spacing: float):
    """The plan's matrix over its free nodes (the planner's own assembly) and b, the couplings to the goal."""
    import scipy.sparse as sp
    from hpfvva import _core

    g = _core.geometry.Grid.from_box(3, [0.0, 0.0, 0.0], [64.0, 64.0, 64.0], spacing)
    assert tuple(g.shape) == kind.shape
    dirichlet = (kind != 0).astype(np.uint8).ravel()
    goal = (kind == 2).ravel()
    colptr, rowind, vals, nodes = _core.planner.assemble_laplacian(g, dirichlet, False)
    m = len(colptr) - 1
    upper = sp.csc_matrix((vals, rowind, colptr), shape=(m, m))
    a = (upper + upper.T - sp.diags(upper.diagonal())).tocsr()
    unk = np.full(g.size, -1)
    unk[nodes] = np.arange(m)
    idx = np.arange(g.size).reshape(kind.shape)
    b = np.zeros(m)
    for axis in range(3):
        for lo, hi in ((slice(None, -1), slice(1, None)), (slice(1, None), slice(None, -1))):
            src, dst = [slice(None)] * 3, [slice(None)] * 3
            src[axis], dst[axis] = lo, hi
            s, d = idx[tuple(src)].ravel(), idx[tuple(dst)].ravel()
            sel = (unk[s] >= 0) & goal[d]
            np.add.at(b, unk[s[sel]], 1.0)
    return g, a, b, dirichlet, goal


def one_pyamg(save: Path, spacing: float) -> dict:
    import pyamg

    _, a, b, _, _ = laplacian(np.load(save / "kind-certified.npy"), spacing)
    t = time.perf_counter()
    ml = pyamg.smoothed_aggregation_solver(a, symmetry="symmetric")
    residuals: list[float] = []
    x = ml.solve(b, tol=1e-10, accel="cg", maxiter=500, residuals=residuals)
    return {"seconds": time.perf_counter() - t, "iterations": len(residuals) - 1,
            "relative_residual": float(np.linalg.norm(b - a @ x) / np.linalg.norm(b)), "peak_mib": peak_mib()}


def one_hypre(save: Path, spacing: float) -> dict:
    from hpfvva import _core

    kind = np.load(save / "kind-certified.npy")
    g = _core.geometry.Grid.from_box(3, [0.0, 0.0, 0.0], [64.0, 64.0, 64.0], spacing)
    _core.planner.mpi_world()  # MPI's start is not the solve's, as in plan()
    t = time.perf_counter()
    mg = _core.planner.MultigridSolver(g, 1e-10, 500)
    mg.set_operator((kind != 0).astype(np.uint8))
    mg.solve((kind == 2).astype(float))
    return {"seconds": time.perf_counter() - t, "iterations": mg.iterations, "peak_mib": peak_mib()}


def child(args: list[str], timeout: float, mpi: int = 0) -> dict:
    return child_of(Path(__file__), args, timeout, mpi)


def path_gap(a: np.ndarray, b: np.ndarray) -> float:
    """The largest distance from a point of either path to the other polyline (a symmetric Hausdorff distance
    of the points to the segments)."""
    def to_polyline(p: np.ndarray, q: np.ndarray) -> float:
        worst = 0.0
        s0, s1 = q[:-1], q[1:]
        d = s1 - s0
        dd = np.maximum(np.einsum("ij,ij->i", d, d), 1e-300)
        for x in p:
            t = np.clip(np.einsum("ij,ij->i", x - s0, d) / dd, 0.0, 1.0)
            worst = max(worst, float(np.min(np.linalg.norm(s0 + t[:, None] * d - x, axis=1))))
        return worst

    return max(to_polyline(a, b), to_polyline(b, a))


def fmt(v, spec=".2f") -> str:
    return "-" if v is None else format(v, spec)


def fastest(runs: list[dict]) -> dict:
    timed = [r for r in runs if r.get("seconds")]
    if not timed:
        return runs[0]
    best = dict(min(timed, key=lambda r: r["seconds"]))
    best["all_seconds"] = [r["seconds"] for r in timed]
    return best


def measure(timeout: float, repeats: int = 2) -> tuple[list[str], dict]:
    work = Path(tempfile.mkdtemp(prefix="hpfvva-floor-"))
    out: dict = {}
    try:
        # 129^3: the certified plan, the floor plan, two ranks, pyamg, HYPRE alone
        # each measured `repeats` times, alternating, and its fastest run kept (the least disturbed by the
        # machine's other load)
        runs: dict[str, list[dict]] = {k: [] for k in ("certified", "floor", "mpi2", "pyamg", "hypre")}
        for _ in range(repeats):
            runs["certified"].append(child(["plan", str(scenario(0.5, "multigrid", True, work)), str(work),
                                            "certified"], timeout))
            runs["floor"].append(child(["plan", str(scenario(0.5, "multigrid", False, work)), str(work), "floor"],
                                       timeout))
            runs["mpi2"].append(child(["plan", str(scenario(0.5, "multigrid", True, work)), str(work), "mpi2"],
                                      timeout, mpi=2))
            runs["pyamg"].append(child(["pyamg", str(work), "0.5"], timeout))
            runs["hypre"].append(child(["hypre", str(work), "0.5"], timeout))
        cert, floor, two, amg, bare = (fastest(runs[k]) for k in ("certified", "floor", "mpi2", "pyamg", "hypre"))
        gap_floor = path_gap(np.load(work / "path-certified.npy"), np.load(work / "path-floor.npy"))
        gap_mpi = path_gap(np.load(work / "path-certified.npy"), np.load(work / "path-mpi2.npy"))
        out["129"] = {"certified": cert, "floor": floor, "mpi2": two, "pyamg": amg, "hypre": bare,
                      "path_gap_floor": gap_floor, "path_gap_mpi2": gap_mpi}
        # 65^3: the certified plan against the direct extended-range solve
        for f in work.glob("*.npy"):
            f.unlink()
        c65 = child(["plan", str(scenario(1.0, "multigrid", True, work)), str(work), "certified"], timeout)
        f65 = child(["plan", str(scenario(1.0, "multigrid", False, work)), str(work), "floor"], timeout)
        d65 = child(["plan", str(scenario(1.0, "direct", True, work)), str(work), "direct"], timeout)
        kind = np.load(work / "kind-certified.npy")
        free = kind == 0
        a, b = np.load(work / "lnw-certified.npy")[free], np.load(work / "lnw-direct.npy")[free]
        rel = float(np.max(np.abs(np.expm1(a - b))))
        gap65 = path_gap(np.load(work / "path-certified.npy"), np.load(work / "path-direct.npy"))
        out["65"] = {"certified": c65, "floor": f65, "direct": d65, "max_relative_w": rel, "path_gap_direct": gap65,
                     "min_log10_w": float(np.min(b) / np.log(10.0))}
        # the replans: bench/multigrid_scale.py's moving sphere, and the sensing city flown in one process
        done = subprocess.run([sys.executable, str(HERE / "multigrid_scale.py"), "--one", "replans", "20"],
                              capture_output=True, text=True, timeout=timeout)
        out["replans"] = json.loads([ln for ln in done.stdout.splitlines() if ln.startswith("{")][0])
        import sensing

        out["sensing"] = sensing.measure(city(20.0), 1, work)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    c, f, t2, p, h = (out["129"][k] for k in ("certified", "floor", "mpi2", "pyamg", "hypre"))

    def ratio(x, y):
        return x["seconds"] / y["seconds"] if x.get("seconds") and y.get("seconds") else None

    lines = [f"129^3 city (seed {CITY_SEED}, {fmt(c.get('unknowns'), ',')} unknowns), one run "
             f"({time.strftime('%Y-%m-%d')}, {os.cpu_count()} cores; seconds: the fastest of {repeats} alternating "
             "runs):", "",
             "| solve | seconds | CG iterations | levels | deep unknowns | peak MiB | flat cells | pyamg / this |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for name, r in (("hpfvva, certified (default)", c), ("hpfvva, certify = false (the floor)", f),
                    ("hpfvva, certified, mpiexec -n 2", t2)):
        its = f"{r.get('iterations')} ({r.get('certificate_iterations')} certificate)" if r.get("iterations") else "-"
        lines.append(f"| {name} | {fmt(r.get('seconds'))} | {its} | {r.get('levels', '-')} | "
                     f"{fmt(r.get('deep_unknowns'), ',')} | {fmt(r.get('peak_mib'), '.0f')} | "
                     f"{r.get('flat_cells', '-')} | {fmt(ratio(p, r), '.1f')} |")
    lines.append(f"| pyamg SA-CG, same matrix | {fmt(p.get('seconds'))} | {p.get('iterations', '-')} | - | - | "
                 f"{fmt(p.get('peak_mib'), '.0f')} | - | 1 |")
    lines.append(f"| HYPRE alone (set-up and PCG to 1e-10) | {fmt(h.get('seconds'))} | {h.get('iterations', '-')} | "
                 f"- | - | {fmt(h.get('peak_mib'), '.0f')} | - | {fmt(ratio(p, h), '.1f')} |")
    c65, d65, f65 = out["65"]["certified"], out["65"]["direct"], out["65"]["floor"]
    lines += ["",
              f"- certified against the floor: {fmt(ratio(f, c), '.1f')} times faster; the paths differ by at most "
              f"{out['129']['path_gap_floor']:.2g} m (two ranks against one: {out['129']['path_gap_mpi2']:.2g} m).",
              f"- 65^3 (W down to 1e{out['65']['min_log10_w']:.0f}): certified {fmt(c65.get('seconds'), '.3f')} s "
              f"({c65.get('levels')} levels, {fmt(c65.get('deep_unknowns'), ',')} deep unknowns; the floor "
              f"{fmt(f65.get('seconds'), '.3f')} s, {fmt(f65.get('deep_unknowns'), ',')}), "
              f"the direct extended-range solve {fmt(d65.get('seconds'))} s. Largest relative difference of W at a "
              f"free node "
              f"{out['65']['max_relative_w']:.2g} (the bound: {c65.get('levels')} x 1e-3); the paths differ by at "
              f"most {out['65']['path_gap_direct']:.2g} m."]
    rp, se = out["replans"], out["sensing"]
    lines += [f"- Replans (bench/multigrid_scale.py's 65^3 box and moving sphere, {rp['replans']} steps): mean replan "
              f"{rp['mean_replan']:.3f} s ({rp['replan_iterations']:.1f} CG iterations) against a cold plan of "
              f"{rp['mean_cold']:.3f} s ({rp['cold_iterations']:.1f}): {rp['mean_cold'] / rp['mean_replan']:.2f} times "
              f"cheaper; max |ln W| difference {rp['max_ln_w_difference']:.2g}.",
              f"- Sensing (bench/sensing.py's 65^3 city, [sensing] rate 5 Hz, one process): {se['replans']} replans in "
              f"{se['flown_seconds']:g} s flown, mean {se['replan_seconds']:.4f} s ({se['iterations']:.1f} CG "
              f"iterations): {se['rate_allowed_hz']:.1f} Hz against the 5 Hz asked; the cold full-knowledge solve "
              f"{se['cold_solve_seconds']:.4f} s, {se['ratio_cold_over_replan']:.2f} times a replan."]
    return lines, out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--one", nargs="+", help=argparse.SUPPRESS)
    ap.add_argument("--doc", action="store_true", help="write the table into docs/benchmarks.md")
    ap.add_argument("--json", type=Path)
    ap.add_argument("--timeout", type=float, default=900.0)
    ap.add_argument("--repeats", type=int, default=2, help="runs of each 129^3 measurement (the fastest kept)")
    args = ap.parse_args()
    if args.one:
        kind, rest = args.one[0], args.one[1:]
        if kind == "plan":
            r = one_plan(Path(rest[0]), Path(rest[1]), rest[2])
        elif kind == "pyamg":
            r = one_pyamg(Path(rest[0]), float(rest[1]))
        else:
            r = one_hypre(Path(rest[0]), float(rest[1]))
        if r.get("rank", 0) == 0:
            print(json.dumps(r))
        return
    lines, out = measure(args.timeout, args.repeats)
    table = "\n".join(lines)
    print(table)
    if args.json:
        args.json.write_text(json.dumps(out, indent=1))
    missing = [k for k in ("certified", "floor", "mpi2", "pyamg", "hypre") if not out["129"][k].get("seconds")]
    if args.doc and missing:
        # a docs table without its baselines would carry ratios of nothing
        notes = "; ".join(f"{k}: {out['129'][k].get('note', 'no time')}" for k in missing)
        sys.exit(f"solver_floor: not written into {DOC.name}, these did not run: {notes} "
                 "(pyamg is the `bench` extra: pip install '.[bench]')")
    if args.doc:
        write_between(MARKS, table, DOC)


if __name__ == "__main__":
    main()
