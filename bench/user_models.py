"""The built-in models written again as model files (examples/models/) against the built-ins (issue 30): every
bundled scenario whose vehicles fly `fixed_wing`, `fixed_wing_aero` or `spherical` with its default actuation (eq.
57), flown with the built-in and with the file, the whole run at the scenario's t_end. Prints, per scenario, the
largest difference of (t, P, lambda, u) over each column's largest value at rtol 1e-10 (and 1e-12 with --full), and
the ratio of the integration times (the core's `integration` figure of summary.json, the CVODE part) at the
scenario's own tolerances, the best of --repeat runs each (default 1). Issue 30's target: the file's integration
time at most 1.5 times the built-in's.

    python bench/user_models.py                 # every eligible bundled scenario (about 15 minutes here)
    python bench/user_models.py --full --repeat 3
    python bench/user_models.py antipodal/antipodal-02-fixed-wing quickstart
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import hpfvva
import numpy as np

ROOT = Path(__file__).resolve().parent.parent
EX = ROOT / "examples" / "models"
AS_FILE = {"fixed_wing": f"{EX / 'fixed_wing.py'}:FixedWing",
           "fixed_wing_aero": f"{EX / 'fixed_wing_aero.py'}:FixedWingAero",
           "spherical": f"{EX / 'spherical.py'}:Spherical"}


def eligible(sc: hpfvva.Scenario) -> bool:
    return sc.plant.type == "model" and all(
        f.vehicle.model in AS_FILE and "actuation" not in f.vehicle.params for f in sc.flights)


def fly(path: Path, as_file: bool, rtol: float | None = None) -> tuple[list[np.ndarray], float]:
    sc = hpfvva.load_scenario(path)
    for f in sc.flights:
        if as_file:
            f.vehicle.model = AS_FILE[f.vehicle.model]
    if rtol is not None:
        sc.simulation.rtol, sc.simulation.atol = rtol, rtol * 1e-2
    res = hpfvva.run(sc)
    seconds = sum(float(r.result.integrator.wall_seconds) for r in res.runs)
    return [np.column_stack([r.t, r.position, r.local_state, r.control]) for r in res.runs], seconds


def difference(a: list[np.ndarray], b: list[np.ndarray]) -> float:
    if [x.shape for x in a] != [x.shape for x in b]:
        return float("inf")
    return max(float(np.max(np.abs(x - y) / np.maximum(np.max(np.abs(x), axis=0), 1e-300)))
               for x, y in zip(a, b, strict=True))


def main() -> None:
    import argparse

    ap = argparse.ArgumentParser()
    ap.add_argument("names", nargs="*", help="scenarios (relative to scenarios/, without .toml); default: all")
    ap.add_argument("--full", action="store_true", help="also the difference at rtol 1e-12")
    ap.add_argument("--repeat", type=int, default=1)
    opt = ap.parse_args()
    os.environ.setdefault("HPFVVA_CACHE", tempfile.mkdtemp(prefix="hpfvva-bench-cache-"))
    print("| scenario | diff at rtol 1e-10 | diff at rtol 1e-12 | integration: file / built-in |")
    print("| --- | --- | --- | --- |", flush=True)
    ratios = []
    paths = [ROOT / "scenarios" / f"{n}.toml" for n in opt.names] or sorted(ROOT.glob("scenarios/**/*.toml"))
    for path in paths:
        try:
            sc = hpfvva.load_scenario(path)
        except Exception:
            continue
        if not eligible(sc) or sc.sensing is not None:
            continue
        d10 = difference(fly(path, False, 1e-10)[0], fly(path, True, 1e-10)[0])
        d12 = f"{difference(fly(path, False, 1e-12)[0], fly(path, True, 1e-12)[0]):.2g}" if opt.full else "-"
        tb = min(fly(path, False)[1] for _ in range(opt.repeat))
        tf = min(fly(path, True)[1] for _ in range(opt.repeat))  # compiled by the runs above: no compile here
        ratios.append(tf / tb)
        print(f"| {path.relative_to(ROOT / 'scenarios')} | {d10:.2g} | {d12} | {tf / tb:.2f} |", flush=True)
    print(f"\nintegration time ratio: median {np.median(ratios):.2f}, largest {max(ratios):.2f} "
          f"({'met' if max(ratios) <= 1.5 else 'NOT met'}: target at most 1.5)")


if __name__ == "__main__":
    main()
