"""Benchmark: the VVA integration (CVODE, C++) against scipy's solve_ivp on the same equations and tolerances.

    python bench/controller_vs_scipy.py

Cases: a 60 s fixed-wing line-following flight (eq. 6, K_u = 5, K_lambda = 2) and a 30 s flight of the
redundant spherical vehicle (eq. 56-57) to an attractor. Each is timed as the best of several repeats in
this one process (hpfvva: the whole `_core.simulate` call from Python); the scipy version is the numpy
implementation of tests/python/test_run.py. The baseline column is hpfvva itself with Debian's
(unoptimized) SUNDIALS kernels, in the same run.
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


def time_ours(sc, compiled: bool, repeats: int, exact_jacobian: bool = False):
    """Best-of-`repeats` time of the whole `_core.simulate` call from Python (argument and result conversion
    included; CVODE's own part is the result's wall_seconds), and its last result."""
    from hpfvva import _core
    from hpfvva.simulation import setup_vehicle

    setup = setup_vehicle(sc, sc.flights[0])
    ss = setup.simulation
    ss.compiled_kernels = compiled
    ss.exact_jacobian = exact_jacobian
    best, r = np.inf, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        r = _core.control.simulate(setup.model, setup.reference, [], setup.vehicle.position, setup.lam0, setup.u0,
                           setup.controller, ss)
        _ = r.rows, r.t
        best = min(best, time.perf_counter() - t0)
    return best, r


def main() -> None:
    import tempfile

    repeats = 5
    accuracy = []
    print(f"{'case':<26} {'rtol':>6} {'hpfvva ms':>9} {'steps':>5} {'Debian-kernels ms':>17} {'steps':>5} "
          f"{'BDF ms':>7} {'steps':>5} {'ratio':>5} {'LSODA ms':>8} {'ratio':>5} {'exact-J ms':>10} {'steps':>5}")
    for label, (text, kind) in CASES.items():
        for rtol, atol in ((1e-6, 1e-9), (1e-10, 1e-12)):
            body = text.replace("rtol = 1e-10", f"rtol = {rtol}").replace("atol = 1e-12", f"atol = {atol}")
            with tempfile.TemporaryDirectory() as d:
                p = Path(d) / "s.toml"
                p.write_text(body)
                sc = hpfvva.load_scenario(p)
                o, r = time_ours(sc, True, repeats)
                base, rb = time_ours(sc, False, repeats)
                exact_j, rx = time_ours(sc, True, repeats, exact_jacobian=True)
            t_eval = np.asarray(r.t)
            rhs, y0 = scipy_rhs(kind)
            times, steps, errors = {}, {}, {}
            exact = solve_ivp(rhs, (0, t_eval[-1]), y0, method="DOP853", rtol=1e-13, atol=1e-14, t_eval=t_eval).y.T
            errors["hpfvva"] = np.abs(np.asarray(r.rows)[:, : y0.size] - exact).max()
            for method in ("BDF", "LSODA"):
                best = np.inf
                for _ in range(2):
                    t0 = time.perf_counter()
                    sol = solve_ivp(rhs, (0, t_eval[-1]), y0, method=method, rtol=rtol, atol=atol, t_eval=t_eval)
                    best = min(best, time.perf_counter() - t0)
                    assert sol.success, sol.message
                times[method] = best
                errors[method] = np.abs(sol.y.T - exact).max()
                # solve_ivp does not report its step count; count the steps of the same solve without t_eval.
                steps[method] = len(solve_ivp(rhs, (0, t_eval[-1]), y0, method=method, rtol=rtol, atol=atol).t) - 1
            print(f"{label:<26} {rtol:>6.0e} {o * 1e3:>9.2f} {r.integrator.steps:>5} {base * 1e3:>17.2f} "
                  f"{rb.integrator.steps:>5} "
                  f"{times['BDF'] * 1e3:>7.1f} {steps['BDF']:>5} {times['BDF'] / o:>5.0f} "
                  f"{times['LSODA'] * 1e3:>8.1f} {times['LSODA'] / o:>5.0f} {exact_j * 1e3:>10.2f} "
                  f"{rx.integrator.steps:>5}",
                  flush=True)
            accuracy.append((label, rtol, errors))
    print("\nhpfvva ms: the simulate call from Python with the compiled kernels (best of 5); Debian-kernels: "
          "the same with\nDebian's SUNDIALS vector/matrix/LU kernels (compiled_kernels = False); ratio: scipy time / "
          "hpfvva time;\nexact-J: hpfvva with the exact Jacobian of the whole right-hand side instead of CVODE's "
          "difference quotients.")
    print(f"\n{'max |error| over the output rows':<34} {'rtol':>6} {'hpfvva':>9} {'scipy BDF':>9} {'LSODA':>9}")
    for label, rtol, e in accuracy:
        print(f"{label:<34} {rtol:>6.0e} {e['hpfvva']:>9.1e} {e['BDF']:>9.1e} {e['LSODA']:>9.1e}")
    print("error: against DOP853 at rtol 1e-13, atol 1e-14 on the same output times, all state components.")


if __name__ == "__main__":
    main()
