"""Replan time of a sensing vehicle (issue 16's benchmark), against a cold solve of the same grid, in one run.

Two worlds, each flown for --seconds with [sensing] rate 5 Hz (unknown space free):
- maze: MovingAI's maze-128-128-2 (scenarios/maps/) at 0.5 cells, a 257 x 257 grid;
- city: bench/worlds.py's 64 m cube of random buildings at 1 m, a 65 x 65 x 65 grid.
Both replan by warm-started multigrid (what `auto` picks for a sensing vehicle); the cold solve is the
full-knowledge plan of the same grid, by what `auto` picks for it.
Each world is flown by the command line, `hpfvva run` in one process and `mpiexec -n 2 hpfvva run` (the replans'
multigrid solves split over two ranks), one after the other. Printed per world and ranks: replans, mean replan
seconds, the cold solve of the full-knowledge plan (the same grid) and their ratio, and the replan rate the mean
allows against the 5 Hz asked for.

    python bench/sensing.py [--seconds 20] [--ranks 1,2] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import tomli_w
from multigrid_scale import MPI_ENV  # bench/ is on the path when a script of it runs
from worlds import city

ROOT = Path(__file__).resolve().parents[1]


def maze(seconds: float) -> dict:
    raw = {"name": "maze-257", "world": {"dims": 2, "resolution": 0.5, "obstacles": [
        {"shape": "map", "file": str(ROOT / "scenarios" / "maps" / "maze-128-128-2.map")}]},
           "vehicle": {"model": "spherical", "position": [2.0, 126.0, 0.0], "state": {"v": 0.05, "theta": 1.5708}},
           "field": {"type": "harmonic", "goal": [123.0, 3.0], "goal_radius": 0.5, "speed": 1.0},
           "controller": {"k_u": 4.0, "k_lambda": 4.0},
           "sensing": {"range": 3.0, "rate": 5.0},
           "simulation": {"t_end": seconds, "output_dt": 0.05}}
    return raw


def measure(raw: dict, ranks: int, work: Path) -> dict:
    """One flight of the world by the command line, `hpfvva run` (ranks 1) or `mpiexec -n RANKS hpfvva run`,
    its figures from summary.json."""
    scenario, out = work / f"{raw['name']}.toml", work / f"{raw['name']}-{ranks}"
    scenario.write_text(tomli_w.dumps(raw))
    exe = Path(sys.executable).with_name("hpfvva")
    cmd = [str(exe) if exe.exists() else "hpfvva", "run", str(scenario), "-o", str(out), "--no-plots"]
    env = dict(os.environ)
    if ranks > 1:
        cmd = ["mpiexec", "-n", str(ranks), *cmd]
        env.update(MPI_ENV)
    t0 = time.perf_counter()
    done = subprocess.run(cmd, capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t0
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)}: exit {done.returncode}: {done.stderr.strip()[-300:]}")
    s = json.loads((out / "summary.json").read_text())
    se, f = s["sensing"], s["field"]
    return {"world": raw["name"], "ranks": se["replan_ranks"], "grid": f["grid"]["shape"],
            "method": se["replan_method"],
            "iterations": se["replan_iterations"], "cold_method": f["solver"]["method"], "status": s["status"],
            "replans": se["replans"], "replan_seconds": se["replan_seconds"], "cold_solve_seconds": f["solve_seconds"],
            "ratio_cold_over_replan": f["solve_seconds"] / se["replan_seconds"],
            "rate_allowed_hz": 1.0 / se["replan_seconds"], "known_fraction": se["known_fraction"],
            "run_seconds": wall, "flown_seconds": s["t_final"]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=20.0, help="flight time per world (default 20)")
    ap.add_argument("--json", type=Path)
    ap.add_argument("--ranks", default="1,2",
                    help="fly each world with these numbers of MPI ranks (1: hpfvva run; N: mpiexec -n N hpfvva run)")
    ap.add_argument("--write", type=Path, metavar="DIR",
                    help="only write the two worlds as scenario files into DIR (for mpiexec -n N hpfvva run)")
    args = ap.parse_args()
    if args.write:
        args.write.mkdir(parents=True, exist_ok=True)
        for raw in (maze(args.seconds), city(args.seconds)):
            path = args.write / f"{raw['name']}.toml"
            path.write_text(tomli_w.dumps(raw))
            print(path)
        return
    ranks = [int(r) for r in args.ranks.split(",")]
    rows = []
    with tempfile.TemporaryDirectory(prefix="hpfvva-sensing-") as work:
        for raw in (maze(args.seconds), city(args.seconds)):
            rows += [measure(raw, r, Path(work)) for r in ranks]  # one world's runs one after the other
    for r in rows:
        print(f"{r['world']}, {r['ranks']} rank{'s' if r['ranks'] > 1 else ''}: grid "
              f"{' x '.join(map(str, r['grid']))}, {r['replans']} replans in "
              f"{r['flown_seconds']:g} s flown: mean replan {r['replan_seconds']:.4f} s ({r['method']}, "
              f"{r['iterations']:.1f} CG iterations), cold solve {r['cold_solve_seconds']:.4f} s ({r['cold_method']}; "
              f"x{r['ratio_cold_over_replan']:.1f}); the mean allows "
              f"{r['rate_allowed_hz']:.1f} Hz against 5 Hz; known {100 * r['known_fraction']:.1f}%")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
