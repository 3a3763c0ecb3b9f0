"""The VVA against a guidance law from the literature on the same JSBSim aircraft and the same inner loops (issue 29).

Baseline: L1 lateral guidance (S. Park, J. Deyst, J. P. How, "A New Nonlinear Guidance Logic for Trajectory
Tracking", AIAA GNC 2004): a reference point R on the path at the distance L1 ahead of the aircraft, the lateral
acceleration a = 2 V^2 / L1 sin(eta) (eta the angle from the ground velocity to R - P), the bank atan(a / g); L1 =
zeta T V / pi with PX4's defaults, damping zeta = 0.75 and period T = 17 s. With it, TECS-style altitude and
airspeed control (A. A. Lambregts, "Vertical Flight Path and Speed Control Autopilot Design Using Total Energy
Principles", AIAA 1983): the along-track force sets the total energy rate, F_T = m (V'_c + g gamma_c), and the load
factor its distribution, gamma' = k_gamma (gamma_c - gamma), with gamma_c = k_h (h_c - h) / V (clipped to +-0.15)
and V'_c = k_V (V_c - V), k_h = k_V = 0.3/s, k_gamma = 1/s. Its u = (F_T, F_N, sigma) goes to the same inner loops
(python/hpfvva/jsbsim_plant.py), at the same 50 Hz, with the same bounds on u as the VVA's scenario.

Paths: on scenarios/jsbsim/line-c172p.toml the line itself; on scenarios/jsbsim/berlin-j3cub.toml the eq. (2) path
of the harmonic field (led on to the goal point). Reported for each: arrival (line: within 5 m of it; map: within
goal_tolerance of the goal point, and for the VVA, which loiters there, within its loiter radius plus the
tolerance), cross-track error on the line (steady: the mean over the last half; largest after arrival), least
clearance on the map up to arrival, the largest bank and the load-factor range (JSBSim's), and the time at a surface
or throttle limit.

    python bench/jsbsim_l1_tecs.py
    python bench/jsbsim_l1_tecs.py --north   # the map flown from the north, (1605, 2405) heading south, down the
                                             # streets (240 s)
"""

from __future__ import annotations

import math
from pathlib import Path

import hpfvva
import numpy as np
from hpfvva import translate
from hpfvva.jsbsim_plant import G, JSBSimPlant, LocalFrame, default_params, identified

ROOT = Path(__file__).resolve().parent.parent
LINE = ROOT / "scenarios" / "jsbsim" / "line-c172p.toml"
BERLIN = ROOT / "scenarios" / "jsbsim" / "berlin-j3cub.toml"
RATE = 50.0


def l1_point(p: np.ndarray, path: np.ndarray, l1: float) -> tuple[np.ndarray, float]:
    """R: the point of the polyline at distance l1 from p beyond its nearest point (the path's end if none), and the
    distance from p to the path."""
    a, b = path[:-1], path[1:]
    ab = b - a
    s = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300), 0, 1)
    foot = a + s[:, None] * ab
    k = int(np.argmin(np.linalg.norm(foot - p, axis=1)))
    d = float(np.linalg.norm(foot[k] - p))
    for j in range(k, len(path) - 1):
        q0 = foot[k] if j == k else path[j]
        q1 = path[j + 1]
        if np.linalg.norm(q1 - p) >= l1:  # the circle of radius l1 about p leaves the path on this segment
            u = q1 - q0
            f = q0 - p
            aa, bb, cc = u @ u, 2 * f @ u, f @ f - l1 * l1
            if aa == 0.0:
                continue
            t = (-bb + math.sqrt(max(bb * bb - 4 * aa * cc, 0.0))) / (2 * aa)
            return q0 + np.clip(t, 0, 1) * u, d
    return path[-1], d


def fly_l1(sc: hpfvva.Scenario, path: np.ndarray, altitude: float, t_end: float, arrive, stop: bool) -> dict:
    """L1 + TECS on `path` in JSBSim; `stop`: end at arrival (the eq. (2) path ends at the goal, and L1 has no
    loiter to fly after it)."""
    f = sc.flights[0]
    table = identified(sc.plant.aircraft)
    speed = float(f.field.speed)
    params = {**default_params(table, speed), **{k: float(v) for k, v in f.vehicle.params.items()}}
    m = params["mass"]
    o = sc.world.origin
    lam0 = np.array([speed, 0.0, float(f.vehicle.state.get("psi", 0.0))])
    plant = JSBSimPlant(sc.plant.aircraft, LocalFrame(o.lat, o.lon, o.alt), np.asarray(f.vehicle.position, float),
                        lam0, RATE, "fixed_wing", params, table=table)
    lo = np.array([f.controller.u_min.get(k, -np.inf) for k in ("F_T", "F_N", "sigma")])
    hi = np.array([f.controller.u_max.get(k, np.inf) for k in ("F_T", "F_N", "sigma")])
    l1 = 0.75 * 17.0 * speed / math.pi
    rows, t, arrival = [], 0.0, None
    while t < t_end:
        p, lam = plant.measure()
        v, gamma = float(lam[0]), float(lam[1])
        vg = plant.ground_velocity()
        r, _ = l1_point(p[:2], path[:, :2], l1)
        los = r - p[:2]
        eta = math.atan2(vg[0] * los[1] - vg[1] * los[0], vg[:2] @ los)  # from the velocity to R, counter-clockwise
        a_lat = 2.0 * float(np.hypot(*vg[:2])) ** 2 / l1 * math.sin(eta)
        sigma = math.atan2(a_lat, G)  # eq. (6)'s sense: sigma > 0 turns left
        gamma_c = float(np.clip(0.3 * (altitude - p[2]) / max(v, 1.0), -0.15, 0.15))
        vdot_c = 0.3 * (speed - v)
        u = np.array([m * (vdot_c + G * gamma_c), m * (G * math.cos(gamma) + v * 1.0 * (gamma_c - gamma)) /
                      max(math.cos(sigma), 0.2), sigma])
        plant.step(np.clip(u, lo, hi), 1.0 / RATE)
        t += 1.0 / RATE
        p2, _ = plant.measure()
        rows.append([t, *p2, plant.actual()["bank"], plant.actual()["load_factor"]])
        if arrival is None and arrive(p2):
            arrival = t
            if stop:
                break
    rows = np.array(rows)
    s = plant.summary()
    return {"rows": rows, "arrival": arrival, "max_bank": s["max_bank"], "load": s["load_factor_range"],
            "limit": s["seconds_at_surface_limit"]}


def line_case() -> None:
    sc = hpfvva.load_scenario(LINE)
    pt, q = np.asarray(sc.field.point, float), np.asarray(sc.field.direction, float)
    path = np.array([pt - 1000 * q, pt + 20000 * q])
    dist = lambda p: float(np.hypot(p[1] - pt[1], p[2] - pt[2]))  # noqa: E731
    base = fly_l1(sc, path, float(pt[2]), float(sc.simulation.t_end), lambda p: dist(p) <= 5.0, False)
    vva = hpfvva.run(hpfvva.load_scenario(LINE)).runs[0]
    print("Line (scenarios/jsbsim/line-c172p.toml, c172p at 50 m/s, 90 s):")
    print("| guidance | arrival (s) | cross-track steady (m) | largest after arrival (m) | max bank (rad) | "
          "load factor | s at a surface limit |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for name, t, p, arr, bank, load, limit in (
            ("VVA (eq. 14)", np.asarray(vva.t), np.asarray(vva.position), vva.summary()["arrival_time"],
             vva.summary()["plant"]["max_bank"], vva.summary()["plant"]["load_factor_range"],
             vva.summary()["plant"]["seconds_at_surface_limit"]),
            ("L1 + TECS", base["rows"][:, 0], base["rows"][:, 1:4], base["arrival"], base["max_bank"], base["load"],
             base["limit"])):
        d = np.array([dist(x) for x in p])
        after = d[t >= arr] if arr is not None else d
        arr_s = f"{arr:.2f}" if arr is not None else "never"
        print(f"| {name} | {arr_s} | {d[t >= t[-1] / 2].mean():.3f} | {after.max():.2f} | {bank:.3f} | "
              f"{load[0]:.2f}..{load[1]:.2f} | {limit:.1f} |")


def north(sc: hpfvva.Scenario) -> hpfvva.Scenario:
    f = sc.flights[0]
    f.vehicle.position = np.array([1605.0, 2405.0, 120.0])
    f.vehicle.state = {"psi": -math.pi / 2}
    sc.simulation.t_end = 240.0
    return sc


def berlin_case(from_north: bool = False) -> None:
    load = (lambda: north(hpfvva.load_scenario(BERLIN))) if from_north else (lambda: hpfvva.load_scenario(BERLIN))
    sc = load()
    vva = hpfvva.run(sc).runs[0]
    plan = vva.setup.plan
    goal = np.asarray(sc.field.goal, float)
    path = np.vstack([np.asarray(plan.path)[:, :2], goal])
    obstacles = translate.shapes(sc.world)
    tol = float(sc.simulation.goal_tolerance)
    base = fly_l1(load(), np.column_stack([path, np.zeros(len(path))]),
                  float(sc.field.altitude), float(sc.simulation.t_end),
                  lambda p: float(np.linalg.norm(p[:2] - goal)) <= tol, True)
    loiter = float(vva.setup.model.loiter_radius)
    print(f"\nMap (scenarios/jsbsim/berlin-j3cub.toml{' from the north' if from_north else ''}, J3Cub at 25 m/s; "
          f"eq. (2) path clearance "
          f"{plan.summary()['min_clearance']:.1f} m):")
    print("| guidance | arrival (s) | least clearance to arrival (m) | max bank (rad) | load factor | "
          "s at a surface limit | status |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    t, p = np.asarray(vva.t), np.asarray(vva.position)
    near = np.linalg.norm(p[:, :2] - goal, axis=1) <= loiter + tol
    arr = float(t[np.argmax(near)]) if near.any() else None
    upto = p[t <= arr] if arr is not None else p
    clear = float(np.min(np.asarray(hpfvva._core.geometry.signed_distances(obstacles, upto))))
    s = vva.summary()["plant"]
    arr_v = f"{arr:.2f}" if arr is not None else "never"
    print(f"| VVA (eq. 14) | {arr_v} | {clear:.1f} | {s['max_bank']:.3f} | {s['load_factor_range'][0]:.2f}.."
          f"{s['load_factor_range'][1]:.2f} | {s['seconds_at_surface_limit']:.1f} | {vva.status} |")
    rows = base["rows"]
    arr = base["arrival"]
    upto = rows[rows[:, 0] <= arr, 1:4] if arr is not None else rows[:, 1:4]
    clear = float(np.min(np.asarray(hpfvva._core.geometry.signed_distances(obstacles, upto))))
    arr_s = f"{arr:.2f}" if arr is not None else "never"
    status = "arrived" if arr is not None else "did not arrive"
    if clear < 0:
        status += ", collided"
    print(f"| L1 + TECS | {arr_s} | {clear:.1f} | {base['max_bank']:.3f} | {base['load'][0]:.2f}..{base['load'][1]:.2f}"
          f" | {base['limit']:.1f} | {status} |")


if __name__ == "__main__":
    import sys

    if "--north" in sys.argv[1:]:
        berlin_case(from_north=True)
    else:
        line_case()
        berlin_case()
