"""Sweep cost against its floor, and its parallel speed-up, in one run (issue 13's targets).

A 100-run gain sweep of the quick-start scenario (controller.k_u from 1 to 10):
- floor: one plan (planning.solve) plus the 100 integrations run alone, one after the other in this process,
  each on that plan (simulation.run with the plan given);
- hpfvva.sweep with jobs=1 (in this process) and with jobs=2 (two forked worker processes).
Printed: the wall seconds of each and the ratios sweep(1) / floor (target <= 1.5) and sweep(1) / sweep(2)
(target >= 1.6 on 2 cores).

    python bench/sweep.py [--runs 100] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import hpfvva
import numpy as np
from hpfvva import planning, simulation
from hpfvva.sweeps import set_key, sweep


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=100)
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    sc = hpfvva.load_scenario(hpfvva.quickstart_scenario())
    gains = [float(g) for g in np.linspace(1.0, 10.0, args.runs)]

    t0 = time.perf_counter()
    hpfvva.translate.check(sc)
    shipped = planning.ShippedPlan(planning.solve(hpfvva.translate.prepare(sc), 0))
    t_plan = time.perf_counter() - t0
    t0 = time.perf_counter()
    one = hpfvva.load_scenario(sc.path)
    for g in gains:
        set_key(one, "controller.k_u", g)
        simulation.run(one, {0: shipped})
    t_runs = time.perf_counter() - t0
    floor = t_plan + t_runs

    t0 = time.perf_counter()
    d1 = sweep(sc, {"controller.k_u": gains}, jobs=1, progress=False)
    t1 = time.perf_counter() - t0
    t0 = time.perf_counter()
    d2 = sweep(sc, {"controller.k_u": gains}, jobs=2, progress=False)
    t2 = time.perf_counter() - t0
    same = d1.drop(columns="wall_seconds").equals(d2.drop(columns="wall_seconds"))
    out = {"runs": args.runs, "plan_seconds": t_plan, "integrations_seconds": t_runs, "floor_seconds": floor,
           "sweep_1_seconds": t1, "sweep_2_seconds": t2, "sweep_over_floor": t1 / floor,
           "speedup_2_workers": t1 / t2, "rows_identical": same,
           "statuses": d1["status"].value_counts().to_dict()}
    print(f"{args.runs} runs: plan {t_plan:.2f} s + integrations alone {t_runs:.2f} s = floor {floor:.2f} s")
    print(f"sweep, 1 worker: {t1:.2f} s = {t1 / floor:.2f} x the floor (target <= 1.5)")
    print(f"sweep, 2 workers: {t2:.2f} s: {t1 / t2:.2f} x faster than 1 (target >= 1.6); rows identical: {same}")
    if args.json:
        args.json.write_text(json.dumps(out, indent=2) + "\n")


if __name__ == "__main__":
    main()
