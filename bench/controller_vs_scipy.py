"""Benchmark: the VVA integration (CVODE, C++) against scipy's solve_ivp on the same equations and tolerances.

    python bench/controller_vs_scipy.py

Cases: a 60 s fixed-wing line-following flight (eq. 6, K_u = 5, K_lambda = 2) and a 30 s flight of the
redundant spherical vehicle (eq. 56-57) to an attractor. Each is timed as the best of several repeats in
this one process; the scipy version is the numpy implementation of tests/python/test_run.py.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "python"))
import hpfvva  # noqa: E402
import test_run as ref  # noqa: E402

CASES = {
    "fixed-wing line, 60 s": (ref.FW_LINE.replace("t_end = 20.0", "t_end = 60.0"), "fw"),
    "spherical attractor, 30 s": (ref.SPH_ATTRACTOR.replace("t_end = 15.0", "t_end = 30.0"), "sph"),
}


def scipy_rhs(kind):
    if kind == "fw":
        rhs = ref.vva(ref.fw_G, ref.fw_F, ref.fw_Jl, ref.fw_Ju,
                      lambda P: ref.line_ref(P, np.array([0, 2, 2.0]), np.array([1, 0, 0.0])), 5.0, 2.0, 3, 3)
        y0 = np.array([0, 0, 0, 1.0, 0.0, 0.785398, 0.0, 9.81, 0.0])
    else:
        rhs = ref.vva(ref.sph_G, lambda lam, u: ref.B57 @ u, ref.sph_Jl, lambda lam, u: ref.B57,
                      lambda P: ref.attractor_ref(P, np.array([2.0, 2, 2])), 2.0, 2.0, 3, 6)
        y0 = np.concatenate([[0, 0, 0, 0.1, 1.5707963, 1.5707963], np.zeros(6)])
    return rhs, y0


def main() -> None:
    import tempfile

    repeats = 5
    print(f"{'case':<28} {'rtol':>7} {'hpfvva ms':>10} {'steps':>6} {'scipy BDF ms':>13} {'ratio':>7} "
          f"{'scipy LSODA ms':>15} {'ratio':>7}")
    for label, (text, kind) in CASES.items():
        for rtol, atol in ((1e-6, 1e-9), (1e-10, 1e-12)):
            body = text.replace("rtol = 1e-10", f"rtol = {rtol}").replace("atol = 1e-12", f"atol = {atol}")
            with tempfile.TemporaryDirectory() as d:
                p = Path(d) / "s.toml"
                p.write_text(body)
                sc = hpfvva.load_scenario(p)
                ours = []
                for _ in range(repeats):
                    r = hpfvva.run(sc).runs[0].result
                    ours.append(r.wall_seconds)
                steps = r.steps
                t_eval = np.asarray(hpfvva.run(sc).runs[0].t)
            rhs, y0 = scipy_rhs(kind)
            times = {}
            for method in ("BDF", "LSODA"):
                best = np.inf
                for _ in range(2):
                    t0 = time.perf_counter()
                    sol = solve_ivp(rhs, (0, t_eval[-1]), y0, method=method, rtol=rtol, atol=atol, t_eval=t_eval)
                    best = min(best, time.perf_counter() - t0)
                    assert sol.success, sol.message
                times[method] = best
            o = min(ours)
            print(f"{label:<28} {rtol:>7.0e} {o * 1e3:>10.2f} {steps:>6} {times['BDF'] * 1e3:>13.1f} "
                  f"{times['BDF'] / o:>7.0f} {times['LSODA'] * 1e3:>15.1f} {times['LSODA'] / o:>7.0f}", flush=True)
    print("\nhpfvva ms: CVODE wall time of the integration (best of 5); ratio: scipy time / hpfvva time.")


if __name__ == "__main__":
    main()
