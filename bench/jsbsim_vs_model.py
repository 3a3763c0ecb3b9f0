"""The bundled JSBSim scenarios (scenarios/jsbsim/) flown twice: in JSBSim behind hpfvva's inner loops, and on eq.
(6)'s own point-mass model (the controller's model as the plant, integrated by CVODE) with the aircraft's identified
parameters. Issue 29 asks for them side by side: on the line, the cross-track error (steady: the mean over the last
half of the run; largest: after the first arrival), arrival, the bank and load-factor ranges and the time at a
surface or throttle limit (JSBSim) or a bound of the barrier's box; in the encounter, each vehicle's status, its
least separation and the loiter distance of `a`.

    python bench/jsbsim_vs_model.py
"""

from __future__ import annotations

import math
from pathlib import Path

import hpfvva
import numpy as np
from hpfvva.jsbsim_plant import G, default_params, identified

ROOT = Path(__file__).resolve().parent.parent
LINE = ROOT / "scenarios" / "jsbsim" / "line-c172p.toml"
HEAD_ON = ROOT / "scenarios" / "jsbsim" / "head-on-c172p.toml"
BERLIN = ROOT / "scenarios" / "jsbsim" / "berlin-j3cub.toml"


def on_model(sc: hpfvva.Scenario) -> hpfvva.Scenario:
    """The same scenario on the model plant: the aircraft's identified params and the level trim made explicit."""
    table = identified(sc.plant.aircraft)
    sc.plant.type = "model"
    for f in sc.flights:
        params = default_params(table, float(f.field.speed))
        f.vehicle.params = {**params, **f.vehicle.params}
        f.vehicle.state = {"v": float(f.field.speed), **f.vehicle.state}
        f.vehicle.control = {"F_T": 0.0, "F_N": params["mass"] * G, "sigma": 0.0, **f.vehicle.control}
    return sc


def ranges(run) -> tuple[str, str, str]:
    """The largest bank, the load-factor range and the time at a surface limit, as text: JSBSim's own (summary.json
    `plant`), or the model's commanded sigma and F_N / (m g) (no surfaces: "-")."""
    plant = run.summary()["plant"]
    if plant["type"] == "jsbsim":
        lo, hi = plant["load_factor_range"]
        return f"{plant['max_bank']:.3f}", f"{lo:.2f}..{hi:.2f}", f"{plant['seconds_at_surface_limit']:.1f}"
    u = np.asarray(run.control)
    n = u[:, 1] / (float(run.setup.vehicle.vehicle.params["mass"]) * G)
    return f"{np.max(np.abs(u[:, 2])):.3f}", f"{n.min():.2f}..{n.max():.2f}", "-"


def line_row(run) -> str:
    s = run.summary()
    t, p = np.asarray(run.t), np.asarray(run.position)
    pt = np.asarray(run.scenario.field.point, dtype=float)
    d = np.hypot(p[:, 1] - pt[1], p[:, 2] - pt[2])
    arrival = s["arrival_time"]
    after = d[t >= arrival] if arrival is not None else d
    plant = s["plant"]
    bank, load, limit = ranges(run)
    arr = f"{arrival:.2f}" if arrival is not None else "never"
    return (f"| {plant['type']} | {s['status']} | {arr} | {np.mean(d[t >= t[-1] / 2]):.3f} | {after.max():.2f} | "
            f"{bank} | {load} | {plant['seconds_at_bound']:.1f} | {limit} |")


def main() -> None:
    print("Line (figs. 14-20 at the c172p's scale), 90 s:")
    print("| plant | status | arrival (s) | cross-track steady (m) | cross-track largest after arrival (m) | "
          "max bank (rad) | load factor | s at a bound of u | s at a surface limit |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for make in (lambda: hpfvva.load_scenario(LINE), lambda: on_model(hpfvva.load_scenario(LINE))):
        run = hpfvva.run(make()).runs[0]
        print(line_row(run))
    print("\nHead-on encounter (figs. 21-24 at the c172p's scale), 65 s:")
    print("| plant | a | a loiter distance (m) | b | least separation (m) | a max bank (rad) |")
    print("| --- | --- | --- | --- | --- | --- |")
    for make in (lambda: hpfvva.load_scenario(HEAD_ON), lambda: on_model(hpfvva.load_scenario(HEAD_ON))):
        res = hpfvva.run(make())
        a, b = res.runs
        sa = a.summary()
        sep = res.summary()["min_separation"]
        print(f"| {sa['plant']['type']} | {a.status} | {sa['loiter_distance']:.1f} | {b.status} | {sep:.1f} | "
              f"{ranges(a)[0]} |")
    print("\nStreet map (Berlin_1_256 at 10 m a cell, J3Cub at 25 m/s), 150 s:")
    print("| plant | status | loiter distance (m) | least clearance (m) | max bank (rad) | load factor | "
          "s at a bound of u | s at a surface limit |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for make in (lambda: hpfvva.load_scenario(BERLIN), lambda: on_model(hpfvva.load_scenario(BERLIN))):
        run = hpfvva.run(make()).runs[0]
        s = run.summary()
        bank, load, limit = ranges(run)
        print(f"| {s['plant']['type']} | {s['status']} | {s['loiter_distance']:.1f} | {s['min_clearance']:.1f} | "
              f"{bank} | {load} | {s['plant']['seconds_at_bound']:.1f} | {limit} |")
    print(f"\n(identified c172p: v_min = {default_params(identified('c172p'), 50.0)['v_min']:g} m/s, "
          f"loiter radius at 35 m/s {default_params(identified('c172p'), 35.0)['loiter_radius']:.0f} m; "
          f"{math.degrees(0.6):.0f} degree bank bound)")


if __name__ == "__main__":
    main()
