"""`hpfvva run` and the controller against an independent integration of the same equations."""

from __future__ import annotations

import csv
import json
import math

import hpfvva
import numpy as np
import pytest
from conftest import SCENARIOS as ROOT_SCENARIOS
from scipy.integrate import solve_ivp

G0 = 9.81


# ---- an independent implementation of eq. (6), (56) and (14), Jacobians by hand (eq. 55 corrected) ----

def fw_G(lam):
    v, g, p = lam
    return np.array([v * math.cos(g) * math.cos(p), v * math.cos(g) * math.sin(p), v * math.sin(g)])


def fw_F(lam, u, m=1.0):
    v, g, p = lam
    ft, fn, s = u
    return np.array([ft / m - G0 * math.sin(g), fn * math.cos(s) / (m * v) - G0 * math.cos(g) / v,
                     fn * math.sin(s) / (m * v * math.cos(g))])


def fw_Jl(lam):
    v, g, p = lam
    cg, sg, cp, sp = math.cos(g), math.sin(g), math.cos(p), math.sin(p)
    return np.array([[cg * cp, -v * sg * cp, -v * cg * sp], [cg * sp, -v * sg * sp, v * cg * cp], [sg, v * cg, 0.0]])


def fw_Ju(lam, u, m=1.0):
    v, g, p = lam
    ft, fn, s = u
    return np.array([[1 / m, 0, 0], [0, math.cos(s) / (m * v), -fn * math.sin(s) / (m * v)],
                     [0, math.sin(s) / (m * v * math.cos(g)), fn * math.cos(s) / (m * v * math.cos(g))]])


B57 = np.array([[1, 0, 0, 1, 0, 0], [0, 1, 1, 0, 1, 0], [0, 1, 0, 1, 0, 1]], float)


def sph_G(lam):
    v, th, ph = lam
    return np.array([v * math.cos(ph) * math.sin(th), v * math.sin(ph) * math.sin(th), v * math.cos(th)])


def sph_Jl(lam):
    v, th, ph = lam
    return np.array([[math.cos(ph) * math.sin(th), v * math.cos(ph) * math.cos(th), -v * math.sin(ph) * math.sin(th)],
                     [math.sin(ph) * math.sin(th), v * math.sin(ph) * math.cos(th), v * math.cos(ph) * math.sin(th)],
                     [math.cos(th), -v * math.sin(th), 0.0]])


def line_ref(P, point, q, speed=1.0, a0=math.pi / 3, k=1.0):
    q = q / np.linalg.norm(q)
    foot = point + np.dot(P - point, q) * q
    w = foot - P
    d = np.linalg.norm(w)
    e = w / d if d > 0 else np.zeros(3)
    a = a0 * (2 / math.pi) * math.atan(k * d)
    return speed * (math.cos(a) * q + math.sin(a) * e)


def attractor_ref(P, target, speed=1.0, slow=1.0):
    e = target - P
    d = np.linalg.norm(e)
    return np.zeros(3) if d == 0 else speed * e / d * min(1.0, d / slow)


def vva(G, F, Jl, Ju, ref, ku, kl, n, m, turn_speed=0.0, speed=1.0):
    # turn_speed > 0: eq. (10)'s angle columns at the lifted speed sqrt(v^2 + (turn_speed / rho)^2 f), rho =
    # |P_r_dot| / speed within [1e-6, 1], f = (1 - (v / |P_r_dot|)^2)^2 below |P_r_dot| (docs/controller.md,
    # "Turning from rest"); the speed's own column does not depend on v.
    def rhs(t, y):
        P, lam, u = y[:3], y[3:3 + n], y[3 + n:]
        at = lam
        if turn_speed > 0:
            p = float(np.linalg.norm(ref(P)))
            rho = min(1.0, max(1e-6, p / speed))
            f = (1 - (lam[0] / p) ** 2) ** 2 if p > 0 and abs(lam[0]) < p else 0.0
            at = np.array([math.sqrt(lam[0] ** 2 + (turn_speed / rho) ** 2 * f), *lam[1:]])
        lam_r = kl * Jl(at).T @ (ref(P) - G(lam))
        du = ku * Ju(lam, u).T @ (lam_r - F(lam, u))
        return np.concatenate([G(lam), F(lam, u), du])
    return rhs


def run_turn_speed(sc) -> float:
    from hpfvva import translate

    prepared = translate.prepare(sc, planners=False)
    return prepared.vehicles[0].controller.turn_speed


def write(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


FW_LINE = """
name = "fw-line"
[field]
type = "line"
point = [0.0, 2.0, 2.0]
direction = [1.0, 0.0, 0.0]
[vehicle]
model = "fixed_wing"
position = [0.0, 0.0, 0.0]
state = { v = 1.0, gamma = 0.0, psi = 0.785398 }
control = { F_T = 0.0, F_N = 9.81, sigma = 0.0 }
[controller]
k_u = 5.0
k_lambda = 2.0
[simulation]
t_end = 20.0
output_dt = 0.05
rtol = 1e-10
atol = 1e-12
"""

SPH_ATTRACTOR = """
name = "sph-attractor"
[field]
type = "attractor"
target = [2.0, 2.0, 2.0]
[vehicle]
model = "spherical"
position = [0.0, 0.0, 0.0]
state = { v = 0.1, theta = 1.5707963, phi = 1.5707963 }
[controller]
k_u = 2.0
k_lambda = 2.0
[simulation]
t_end = 15.0
output_dt = 0.05
rtol = 1e-10
atol = 1e-12
"""


@pytest.mark.parametrize("jacobian", ["difference", "exact"])
@pytest.mark.parametrize("case", ["fixed_wing_line", "spherical_attractor", "spherical_attractor_printed"])
def test_matches_independent_scipy_integration(tmp_path, case, jacobian):
    # spherical_attractor: the default turn_speed of a vehicle that can rest (1.5 / K_lambda); _printed: eq. (10)
    def scenario(text):
        text = text.replace("[simulation]", f'[simulation]\njacobian = "{jacobian}"')
        return hpfvva.load_scenario(write(tmp_path, text))

    if case == "fixed_wing_line":
        sc = scenario(FW_LINE)
        n, m = 3, 3
        rhs = vva(fw_G, fw_F, fw_Jl, fw_Ju, lambda P: line_ref(P, np.array([0, 2, 2.0]), np.array([1, 0, 0.0])),
                  5.0, 2.0, n, m)
        y0 = np.array([0, 0, 0, 1.0, 0.0, 0.785398, 0.0, 9.81, 0.0])
    else:
        printed = case.endswith("printed")
        sc = scenario(SPH_ATTRACTOR.replace("k_lambda = 2.0", "k_lambda = 2.0\nturn_speed = 0.0") if printed
                      else SPH_ATTRACTOR)
        n, m = 3, 6
        rhs = vva(sph_G, lambda lam, u: B57 @ u, sph_Jl, lambda lam, u: B57,
                  lambda P: attractor_ref(P, np.array([2.0, 2, 2])), 2.0, 2.0, n, m,
                  turn_speed=0.0 if printed else 0.75)
        assert run_turn_speed(sc) == (0.0 if printed else 0.75)  # the default: 1.5 / K_lambda
        y0 = np.concatenate([[0, 0, 0, 0.1, 1.5707963, 1.5707963], np.zeros(6)])
    assert sc.simulation.jacobian == jacobian
    res = hpfvva.run(sc)
    run = res.runs[0]
    assert (run.result.integrator.jac_rhs_evals == 0) == (jacobian == "exact")  # CVODE's difference quotients, or not
    ref = solve_ivp(rhs, (0, sc.simulation.t_end), y0, method="DOP853", rtol=1e-12, atol=1e-13, t_eval=run.t,
                    dense_output=False)
    assert ref.success
    ours = run.rows[:, : 3 + n + m]
    err = np.abs(ours - ref.y.T)
    scale = np.maximum(1.0, np.abs(ref.y.T))
    assert np.max(err / scale) < 1e-3
    # tight agreement in fact, far below the required 1e-3
    assert np.max(err / scale) < 1e-6
    assert res.status == "converged"


def test_run_default_scenario_outputs(cli, tmp_path):
    out = tmp_path / "qs"
    res = cli("run", "-o", str(out), "--check")
    assert res.returncode == 0, res.stderr + res.stdout
    names = {p.name for p in out.iterdir()}
    assert {"summary.json", "trajectory.csv", "diagnostics.csv", "trajectory_3d.png", "position.png", "speed.png",
            "orientation.png", "controls.png", "errors.png", "scenario.json", "field.npz"} <= names
    resolved = json.loads((out / "scenario.json").read_text())
    assert resolved["world"]["upper"] == [6.0, 4.0, 3.0] and resolved["vehicle"]["model"] == "spherical"
    s = json.loads((out / "summary.json").read_text())
    for key in ("name", "status", "final_distance", "min_clearance", "max_abs_control", "t_final", "integrator",
                "field"):
        assert key in s
    assert {"steps", "rhs_evals", "wall_seconds"} <= set(s["integrator"])
    assert s["field"]["flat_cells"] == 0
    assert s["status"] == "converged"
    with open(out / "trajectory.csv") as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["t", "x", "y", "z", "v", "theta", "phi", "u1", "u2", "u3", "u4", "u5", "u6",
                       "vx_ref", "vy_ref", "vz_ref", "vx_cmd", "vy_cmd", "vz_cmd"]
    data = np.array(rows[1:], float)
    assert np.all(np.isfinite(data))
    u = data[:, 7:13]
    assert np.abs(u).max() <= 0.3  # bounds never exceeded in any row
    assert np.isclose(np.abs(u).max(), 0.3)  # and reached: the barrier acted
    assert s["barrier"]["eq45_condition_held"] is True
    assert np.allclose(np.diff(data[:, 0]), 0.02)


def test_quickstart_copy_is_identical(scenarios_dir):
    assert (scenarios_dir / "quickstart.toml").read_text() == hpfvva.quickstart_scenario().read_text()


def test_stall_on_the_singular_set_is_reported(tmp_path):
    # docs/paper.md, pitfall 4: v(0) = 0 with the heading perpendicular to the reference parks the vehicle on v = 0.
    sc = hpfvva.load_scenario(write(tmp_path, """
[field]
type = "attractor"
target = [2.0, 2.0, 2.0]
slow_radius = 1.0
[vehicle]
model = "spherical"
position = [0.0, 0.0, 0.0]
state = { v = 0.0, theta = 1.5707963267948966, phi = 1.5707963267948966 }
[controller]
k_u = 1.0
k_lambda = 1.0
[simulation]
t_end = 60.0
output_dt = 0.1
"""))
    sc.controller.turn_speed = 0.0  # eq. (10) as printed: one key away from the default
    res = hpfvva.run(sc)
    s = res.summary()
    assert s["status"] == "stalled"
    assert s["final_distance"] == pytest.approx(0.40, abs=0.03)
    assert "at rest on the singular set" in s["message"]  # contract v3
    # [controller] turn_speed: the heading turns at rest (eq. (10)'s angle columns at a lifted speed), and the same
    # start arrives untuned (the default for a vehicle that can rest: 1.5 / K_lambda); the key is reported back.
    sc.controller.turn_speed = None
    s = hpfvva.run(sc).summary()
    assert s["status"] == "converged" and s["arrival_time"] < 15.0
    assert s["controller"]["turn_speed"] == 1.5


def test_same_seed_same_file(cli, tmp_path):
    text = SPH_ATTRACTOR.replace("rtol = 1e-10", "rtol = 1e-6").replace("atol = 1e-12", "atol = 1e-9") + \
        'noise = { std = { u1 = 0.05, u3 = 0.02 }, seed = 7, rate = 20.0 }\n'
    p = write(tmp_path, text)
    outs = []
    for i in range(2):
        res = cli("run", str(p), "-o", str(tmp_path / f"o{i}"), "--no-plots")
        assert res.returncode == 0, res.stderr
        outs.append((tmp_path / f"o{i}" / "trajectory.csv").read_bytes())
    assert outs[0] == outs[1]
    p2 = write(tmp_path, text.replace("seed = 7", "seed = 8"), "s2.toml")
    assert cli("run", str(p2), "-o", str(tmp_path / "o2"), "--no-plots").returncode == 0
    assert (tmp_path / "o2" / "trajectory.csv").read_bytes() != outs[0]
    quiet = write(tmp_path, SPH_ATTRACTOR.replace("rtol = 1e-10", "rtol = 1e-6").replace("atol = 1e-12", "atol = 1e-9"),
                  "s3.toml")
    assert cli("run", str(quiet), "-o", str(tmp_path / "o3"), "--no-plots").returncode == 0
    assert (tmp_path / "o3" / "trajectory.csv").read_bytes() != outs[0]


def test_models_command(cli):
    res = cli("models")
    assert res.returncode == 0
    for word in ("fixed_wing", "fixed_wing_aero", "spherical", "F_T", "epsilon", "theta", "mass = 1", "g = 9.81",
                 "actuation"):
        assert word in res.stdout


RUN_BAD = {
    "unknown model": ('model = "spherical"', 'model = "glider"', ["[vehicle] model", "fixed_wing"]),
    "unknown state": ("state = { v = 0.1,", "state = { speed = 0.1,", ["[vehicle] state.speed", "unknown state"]),
    "unknown control bound": ("k_u = 2.0", 'k_u = 2.0\nu_max = { u9 = 1.0 }', ["[controller] u_max.u9"]),
    "unknown param": ('model = "spherical"', 'model = "spherical"\nparams = { mass = 2.0 }', ["[vehicle] params.mass"]),
    "actuation shape": ('model = "spherical"', 'model = "spherical"\nparams = { actuation = [[1.0, 0.0], [0.0, 1.0]] }',
                        ["[vehicle] params.actuation", "3 x m"]),
    "u_min above u_max": ("k_u = 2.0", "k_u = 2.0\nu_min = { u1 = 1.0 }\nu_max = { u1 = 0.5 }",
                          ["[controller] u_min.u1"]),
    "t_end zero": ("t_end = 15.0", "t_end = 0.0", ["[simulation] t_end", "positive"]),
    "output_dt negative": ("output_dt = 0.05", "output_dt = -0.05", ["[simulation] output_dt"]),
    "rtol zero": ("rtol = 1e-10", "rtol = 0.0", ["[simulation] rtol"]),
    "atol negative": ("atol = 1e-12", "atol = -1.0", ["[simulation] atol"]),
    "unknown jacobian": ("atol = 1e-12", 'atol = 1e-12\njacobian = "exakt"', ["[simulation] jacobian", "'exact'"]),
    "initial control outside bounds": ("k_u = 2.0", "k_u = 2.0\nu_max = { u1 = -0.5 }", ["[vehicle] control.u1"]),
}


@pytest.mark.parametrize("case", sorted(RUN_BAD))
def test_run_bad_input(cli, tmp_path, case):
    old, new, needles = RUN_BAD[case]
    assert old in SPH_ATTRACTOR
    p = write(tmp_path, SPH_ATTRACTOR.replace(old, new))
    res = cli("run", str(p), "-o", str(tmp_path / "out"))
    assert res.returncode == 2, res.stdout + res.stderr
    line = res.stderr.strip()
    assert "\n" not in line and "Traceback" not in line
    for needle in needles:
        assert needle in line, line
    assert not (tmp_path / "out").exists()


def test_fixed_wing_needs_positive_speed(cli, tmp_path):
    p = write(tmp_path, FW_LINE.replace("v = 1.0", "v = 0.0"))
    res = cli("run", str(p), "-o", str(tmp_path / "out"))
    assert res.returncode == 2
    assert "[vehicle] state.v" in res.stderr and "v > 0" in res.stderr


def test_arrival_time_and_stop_on_arrival(tmp_path):
    import tomllib

    import tomli_w

    src = ROOT_SCENARIOS / "paper" / "fig25-29-spherical-target.toml"
    doc = tomllib.loads(src.read_text())
    full = hpfvva.run(hpfvva.load_scenario(src)).summary()
    arrival = full["arrival_time"]
    assert arrival is not None and 0 < arrival < full["t_final"]
    doc["simulation"]["stop_on_arrival"] = True
    (tmp_path / "stop.toml").write_text(tomli_w.dumps(doc))
    stopped = hpfvva.run(hpfvva.load_scenario(tmp_path / "stop.toml")).summary()
    # the run ends at the crossing CVODE locates; the summary's arrival_time interpolates the output rows
    assert stopped["status"] == "converged"
    assert stopped["final_distance"] == pytest.approx(doc["simulation"]["goal_tolerance"], abs=1e-9)
    assert abs(stopped["t_final"] - arrival) < doc["simulation"]["output_dt"]
    assert stopped["arrival_time"] == pytest.approx(stopped["t_final"], abs=1e-9)


def test_at_rest_short_of_the_target_is_reported(tmp_path):
    s = hpfvva.run(hpfvva.load_scenario(ROOT_SCENARIOS / "paper" / "fig25-29-printed-stalls.toml")).summary()
    assert s["status"] == "stalled" and s["at_rest_short"] == pytest.approx(s["final_distance"])
    assert "at rest" in s["message"] and f"{s['final_distance']:.4g}" in s["message"]
    line = hpfvva.run(hpfvva.load_scenario(ROOT_SCENARIOS / "paper" / "fig14-20-fixed-wing-line.toml")).summary()
    assert line["at_rest_short"] is None  # flying along its line at the commanded speed
