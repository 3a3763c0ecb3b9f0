"""The VVA against RotorPy's own SE3Control (geometric control on SE(3), Lee et al. 2010) on the same plant and world.

Both fly RotorPy's Crazyflie (aerodynamics on, commands at 100 Hz as cmd_ctatt) through the quickstart room of
scenarios/multirotor/room-rotorpy.toml. The VVA flies the harmonic field (eq. 14, lambda_rate "measured", K_u =
0.08, blind to the wind). SE3Control follows the eq. (2) path of the same plan, time-parameterised at the VVA run's
mean speed (arc length over its arrival time), with its own gains. Both are given the same crosswind along +y: 0,
30% of the cruise speed, and 1 m/s.

For each cruise speed and wind the script prints: arrival (time, or "no"); least clearance (and the eq. (2) path's
own); mean and largest distance to the eq. (2) path; tilt range; thrust range (units of m g); control effort
(integral of |a_cmd|^2, the commanded acceleration T g R e3 - g e3). Then, per wind, the highest cruise speed at
which each still arrives. The target of issue 28: the VVA arrives at every speed and wind at which SE3Control does,
and its clearance is never below the eq. (2) path's.

    python bench/multirotor_vs_se3.py              # speeds 0.5 1 2 3, slow_radius 0.5 (the room's)
    python bench/multirotor_vs_se3.py 0.5 1.5      # some
    python bench/multirotor_vs_se3.py --slope 2    # slow_radius = max(0.5, speed / 2): the field's slope near the
                                                   # goal kept at 2/s (docs/plants.md: the slope against the
                                                   # attitude loop)
    python bench/multirotor_vs_se3.py --feed-forward --lead 0.05 --max-acceleration 2
                                                   # [controller] feed_forward, lead_time, [field] max_acceleration
    python bench/multirotor_vs_se3.py --tuned      # the same as the line above (docs/plants.md, "Flying fast")
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import hpfvva
import numpy as np
from hpfvva import translate
from hpfvva.rotorpy_plant import G, rotorpy_params
from rotorpy.controllers.quadrotor_control import SE3Control
from rotorpy.vehicles.multirotor import Multirotor
from scipy.interpolate import CubicSpline
from scipy.spatial.transform import Rotation

ROOT = Path(__file__).resolve().parent.parent
ROOM = ROOT / "scenarios" / "multirotor" / "room-rotorpy.toml"
RATE = 100.0
TOLERANCE = 0.1


def vva_scenario(tmp: Path, speed: float, wind: float, slope: float | None = None, extra: str = "",
                 accel: float = 0.0) -> Path:
    text = ROOM.read_text()
    text = text.replace("speed = 0.5", f"speed = {speed}")  # slow_radius 0.5: the field's slope grows with speed
    if slope is not None:
        text = text.replace("slow_radius = 0.5", f"slow_radius = {max(0.5, speed / slope)}")
    text = text.replace("k_u = 1.0", "k_u = 0.08").replace(
        "k_lambda = 2.0", 'k_lambda = 2.0\nlambda_rate = "measured"\nwind_compensation = false' + extra)
    if accel:
        text = text.replace("slow_radius =", f"max_acceleration = {accel}\nslow_radius =")
    text = text.replace("t_end = 30.0", f"t_end = {30.0 / min(speed, 1.0) + 10.0}")
    if wind:
        text = text.replace("[simulation]", f"[wind]\nmean = [0.0, {wind}, 0.0]\n\n[simulation]")
    path = tmp / f"vva-{speed}-{wind}.toml"
    path.write_text(text)
    return path


def distance_to_path(points: np.ndarray, path: np.ndarray) -> np.ndarray:
    a, b = path[:-1], path[1:]
    ab = b - a
    out = np.empty(len(points))
    for k, p in enumerate(points):
        s = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300), 0, 1)
        out[k] = np.min(np.linalg.norm(a + s[:, None] * ab - p, axis=1))
    return out


def tilt(q_xyzw: np.ndarray) -> np.ndarray:
    z = Rotation.from_quat(q_xyzw).apply([0.0, 0.0, 1.0])
    return np.arccos(np.clip(z[..., 2], -1.0, 1.0))


def fly_se3(path: np.ndarray, speed: float, wind: float, goal: np.ndarray, obstacles: list, t_end: float) -> dict:
    """RotorPy's SE3Control on the eq. (2) path at constant speed (a smooth start over the first second)."""
    params = rotorpy_params("crazyflie")
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
    keep = np.concatenate([[True], np.diff(s) > 1e-9])
    spline = CubicSpline(s[keep], path[keep], bc_type="natural")
    length = float(s[-1])
    hover = np.sqrt(params["mass"] * G / (params["num_rotors"] * params["k_eta"]))
    state = {"x": path[0].copy(), "v": np.zeros(3), "q": np.array([0.0, 0.0, 0.0, 1.0]), "w": np.zeros(3),
             "wind": np.array([0.0, wind, 0.0]), "rotor_speeds": np.full(params["num_rotors"], hover)}
    quad = Multirotor(params, state, control_abstraction="cmd_ctatt", aero=True)
    ctrl = SE3Control(params)
    ramp = 1.0  # s: the speed ramps up smoothly (s(t) = v (t - ramp/2) after it)
    dt, t = 1.0 / RATE, 0.0
    xs, qs, thrust, acc, ts = [], [], [], [], []
    arrival = None
    while t < t_end:
        arc = speed * (t * t / (2 * ramp) if t < ramp else t - ramp / 2)
        sdot = speed * min(t / ramp, 1.0)
        sddot = speed / ramp if t < ramp else 0.0
        a = min(arc, length)
        if arc >= length:
            sdot = sddot = 0.0
        flat = {"x": spline(a), "x_dot": spline(a, 1) * sdot, "x_ddot": spline(a, 2) * sdot ** 2 + spline(a, 1) * sddot,
                "x_dddot": np.zeros(3), "x_ddddot": np.zeros(3), "yaw": 0.0, "yaw_dot": 0.0}
        u = ctrl.update(t, state, flat)
        state["wind"] = np.array([0.0, wind, 0.0])
        state = quad.step(state, {"cmd_thrust": u["cmd_thrust"], "cmd_q": u["cmd_q"]}, dt)
        t += dt
        ts.append(t)
        xs.append(state["x"].copy())
        qs.append(state["q"].copy())
        thrust.append(u["cmd_thrust"] / (params["mass"] * G))
        a_cmd = Rotation.from_quat(u["cmd_q"]).apply([0.0, 0.0, u["cmd_thrust"] / params["mass"]]) - [0.0, 0.0, G]
        acc.append(float(np.sum(a_cmd ** 2)))  # the commanded acceleration T/m R e3 - g e3, as the VVA's
        if arrival is None and np.linalg.norm(state["x"] - goal) <= TOLERANCE:
            arrival = t
            break
    xs = np.array(xs)
    clearance = float(np.min(np.asarray(hpfvva._core.geometry.signed_distances(obstacles, xs))))
    dev = distance_to_path(xs[:: max(1, len(xs) // 400)], path)
    return {"arrival": arrival, "clearance": clearance, "dev_mean": float(dev.mean()), "dev_max": float(dev.max()),
            "tilt": (float(tilt(np.array(qs)).min()), float(tilt(np.array(qs)).max())),
            "thrust": (float(min(thrust)), float(max(thrust))), "effort": float(np.sum(acc) * dt)}


def fly_vva(path: Path) -> tuple[dict, object]:
    res = hpfvva.run(hpfvva.load_scenario(path))
    run = res.runs[0]
    s = run.summary()
    u = np.asarray(run.control)
    tilt_cmd = np.arccos(np.clip(np.cos(u[:, 1]) * np.cos(u[:, 2]), -1, 1))
    # the commanded acceleration T g R e3 - g e3 of the model, whose square the effort integrates
    f = np.array([run.setup.model.local_dynamics(np.zeros(3), x) for x in u])
    t = np.asarray(run.t)
    acc = np.sum(f ** 2, axis=1)
    plan = run.setup.plan
    dev = distance_to_path(np.asarray(run.position)[:: max(1, len(t) // 400)], np.asarray(plan.path))
    return ({"arrival": s["arrival_time"] if s["status"] == "converged" else None, "clearance": s["min_clearance"],
             "dev_mean": float(dev.mean()), "dev_max": float(dev.max()),
             "tilt": (float(tilt_cmd.min()), float(tilt_cmd.max())),
             "thrust": (float(u[:, 0].min()), float(u[:, 0].max())),
             "effort": float(np.sum(0.5 * (acc[1:] + acc[:-1]) * np.diff(t)))}, run)


def row(name: str, r: dict) -> str:
    arr = f"{r['arrival']:7.2f}" if r["arrival"] is not None else "     no"
    return (f"  {name:>4} arrival {arr}  clearance {r['clearance']:6.3f}  path dev mean {r['dev_mean']:.3f} max "
            f"{r['dev_max']:.3f}  tilt {r['tilt'][0]:.3f}..{r['tilt'][1]:.3f}  thrust {r['thrust'][0]:.2f}.."
            f"{r['thrust'][1]:.2f}  effort {r['effort']:.3g}")


def main() -> None:
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("speeds", nargs="*", type=float, default=[0.5, 1.0, 2.0, 3.0])
    ap.add_argument("--slope", type=float, default=None, help="slow_radius = max(0.5, speed / SLOPE)")
    ap.add_argument("--feed-forward", action="store_true", help="[controller] feed_forward = true")
    ap.add_argument("--lead", type=float, default=0.0, help="[controller] lead_time (s)")
    ap.add_argument("--max-acceleration", type=float, default=0.0, help="[field] max_acceleration (m/s^2)")
    ap.add_argument("--tuned", action="store_true", help="--feed-forward --lead 0.05 --max-acceleration 2")
    opt = ap.parse_args()
    if opt.tuned:
        opt.feed_forward, opt.lead, opt.max_acceleration = True, opt.lead or 0.05, opt.max_acceleration or 2.0
    slope, accel, speeds = opt.slope, opt.max_acceleration, opt.speeds
    extra = "\nfeed_forward = true" if opt.feed_forward else ""
    if opt.lead:
        extra += f"\nlead_time = {opt.lead}"
    best = {}
    failures = []
    with tempfile.TemporaryDirectory() as tmp:
        for speed in speeds:
            for label, wind in (("0", 0.0), ("30%", 0.3 * speed), ("1 m/s", 1.0)):
                t0 = time.perf_counter()
                vva, run = fly_vva(vva_scenario(Path(tmp), speed, wind, slope, extra, accel))
                plan = run.setup.plan
                # eq. (2)'s path ends on the goal region's rim: SE3Control is led on to the goal point itself
                path = np.vstack([np.asarray(plan.path), np.asarray(run.scenario.field.goal, dtype=float)])
                length = float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))
                mean_speed = length / vva["arrival"] if vva["arrival"] else speed
                sc = run.scenario
                obstacles = translate.shapes(sc.world)
                goal = np.asarray(sc.field.goal, dtype=float)
                se3 = fly_se3(path, mean_speed, wind, goal, obstacles, 2 * length / mean_speed + 10.0)
                path_clear = float(plan.summary()["min_clearance"])
                print(f"cruise {speed:g} m/s, wind {label} ({wind:.3g} m/s along +y), SE3 at {mean_speed:.3f} m/s, "
                      f"eq. (2) path clearance {path_clear:.3f}  [{time.perf_counter() - t0:.1f} s]")
                print(row("VVA", vva))
                print(row("SE3", se3))
                for name, r in (("VVA", vva), ("SE3", se3)):
                    if r["arrival"] is not None:
                        best[(name, label)] = max(best.get((name, label), 0.0), speed)
                if se3["arrival"] is not None and vva["arrival"] is None:
                    failures.append(f"cruise {speed:g}, wind {label}: SE3Control arrives, the VVA does not")
                if vva["arrival"] is not None and vva["clearance"] < path_clear - 1e-9:
                    failures.append(f"cruise {speed:g}, wind {label}: VVA clearance {vva['clearance']:.3f} below the "
                                    f"path's {path_clear:.3f}")
    for label in ("0", "30%", "1 m/s"):
        print(f"highest arriving cruise speed, wind {label}: VVA {best.get(('VVA', label), 0):g}, "
              f"SE3 {best.get(('SE3', label), 0):g}")
    print("target met" if not failures else "target NOT met:\n  " + "\n  ".join(failures))


if __name__ == "__main__":
    main()
