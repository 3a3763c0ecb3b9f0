"""Contract v3, "Multirotor": the model against an independent numpy statement of it, its actuation Jacobian
against finite differences, hover as an equilibrium, the tilt cone held by the barrier, wind as airspeed drag,
lambda_rate, and a whole run against scipy's integration of eq. (5) and (14) written here again."""

from __future__ import annotations

import atexit
import math
import shutil
import tempfile
from pathlib import Path

import hpfvva
import numpy as np
import pytest
from conftest import SCENARIOS
from hpfvva._core import control
from scipy.integrate import solve_ivp

# The bundled rooms on a grid of 0.2 (the bundled 0.1 costs 2.4 s a plan; the regression flies those): what these
# tests check does not depend on the grid.
_COARSE = Path(tempfile.mkdtemp(prefix="hpfvva-multirotor-"))
atexit.register(shutil.rmtree, _COARSE, True)


def _coarse(name: str) -> Path:
    path = _COARSE / name
    path.write_text((SCENARIOS / "multirotor" / name).read_text().replace("resolution = 0.1", "resolution = 0.2"))
    return path


ROOM = _coarse("room-model.toml")
G = 9.81
DRAG = np.array([0.25, 0.25, 0.2])


def body_z(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """R e3 for R = Rz(yaw) Ry(pitch) Rx(roll), from the rotation matrices themselves."""
    cr, sr, cp, sp, cy, sy = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch), math.cos(yaw), \
        math.sin(yaw)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx @ np.array([0.0, 0.0, 1.0])


def f_numpy(v: np.ndarray, u: np.ndarray, yaw: float = 0.0, wind: np.ndarray | None = None) -> np.ndarray:
    w = np.zeros(3) if wind is None else wind
    return u[0] * G * body_z(u[1], u[2], yaw) - np.array([0, 0, G]) - DRAG * (v - w)


def test_local_dynamics_is_the_rotation_of_the_thrust():
    m = control.make_model("multirotor")
    assert list(m.state_names) == ["vx", "vy", "vz"] and list(m.control_names) == ["thrust", "roll", "pitch"]
    rng = np.random.default_rng(3)
    for _ in range(20):
        v, u = rng.normal(size=3), np.array([rng.uniform(0.3, 1.8), *rng.uniform(-0.5, 0.5, 2)])
        assert np.allclose(m.local_dynamics(v, u), f_numpy(v, u), atol=1e-12)
        assert np.allclose(m.global_velocity(v), v) and np.allclose(m.state_jacobian(v), np.eye(3))


def test_yaw_held_and_yaw_as_a_control():
    held = control.make_model("multirotor", {"yaw": 0.7})
    v, u = np.array([0.1, -0.2, 0.3]), np.array([1.1, 0.2, -0.3])
    assert np.allclose(held.local_dynamics(v, u), f_numpy(v, u, yaw=0.7), atol=1e-12)
    free = control.make_model("multirotor", {"yaw_control": 1.0})
    assert list(free.state_names)[-1] == "yaw" and list(free.control_names)[-1] == "yaw_rate"
    f = free.local_dynamics(np.array([*v, 0.7]), np.array([*u, 0.25]))
    assert np.allclose(f[:3], f_numpy(v, u, yaw=0.7), atol=1e-12) and f[3] == pytest.approx(0.25)


@pytest.mark.parametrize("yaw_control", [0.0, 1.0])
def test_actuation_jacobian_against_finite_differences(yaw_control):
    m = control.make_model("multirotor", {"yaw_control": yaw_control})
    n, k = len(m.state_names), len(m.control_names)
    rng = np.random.default_rng(5)
    for _ in range(10):
        lam = rng.normal(size=n)
        u = np.array([rng.uniform(0.3, 1.8), *rng.uniform(-0.5, 0.5, k - 1)])
        ju = np.asarray(m.actuation_jacobian(lam, u))
        fd = np.zeros((n, k))
        for j in range(k):
            h = 1e-6
            a, b = u.copy(), u.copy()
            a[j] += h
            b[j] -= h
            fd[:, j] = (np.asarray(m.local_dynamics(lam, a)) - np.asarray(m.local_dynamics(lam, b))) / (2 * h)
        assert np.allclose(ju, fd, atol=1e-7)


def test_hover_is_an_equilibrium_and_j_u_is_near_g_at_hover():
    m = control.make_model("multirotor")
    hover = np.asarray(m.hover_control)
    assert np.allclose(hover, [1.0, 0.0, 0.0])
    assert np.allclose(m.local_dynamics(np.zeros(3), hover), 0.0, atol=1e-14)
    ju = np.asarray(m.actuation_jacobian(np.zeros(3), hover))
    assert np.allclose(ju @ ju.T, G**2 * np.eye(3), atol=1e-9)  # one K_u sets every channel (issue 28)
    lo, hi = m.default_bounds
    assert lo[0] == 0.2 and hi[0] == 2.0 and np.all(np.isinf(lo[1:]))
    assert m.tilt_cone == (1, 2, 0.6) and m.airspeed_drag and np.allclose(m.drag, DRAG)


@pytest.mark.parametrize("params, key", [({"thrust_min": 0.0}, "thrust_min"), ({"tilt_max": 1.6}, "tilt_max"),
                                         ({"thrust_max": 0.1}, "thrust_max"), ({"mass": -1.0}, "mass")])
def test_bad_parameters_name_themselves(params, key):
    with pytest.raises(ValueError) as err:
        control.make_model("multirotor", params)
    assert err.value.setting == f"params.{key}"  # the core names the key (translate turns it into file/table/key)


def _tilt(u: np.ndarray) -> np.ndarray:
    return np.arccos(np.clip(np.cos(u[:, 1]) * np.cos(u[:, 2]), -1, 1))


def test_the_room_converges_and_thrust_and_tilt_stay_in_their_bounds():
    run = hpfvva.run(hpfvva.load_scenario(ROOM)).runs[0]
    s = run.summary()
    assert s["status"] == "converged", s["message"]
    assert s["min_clearance"] > 0.0 and s["final_distance"] < 0.05
    u = np.asarray(run.control)
    assert u[:, 0].min() >= 0.2 - 1e-12 and u[:, 0].max() <= 2.0 + 1e-12
    assert _tilt(u).max() <= 0.6 + 1e-9
    assert s["reverse_seconds"] is None  # no signed speed state


def test_the_tilt_cone_is_held_exactly_when_the_gains_ask_for_more():
    # A start at rest with a reference of 3 m/s and K_lambda = 8: the velocity loop asks for an acceleration of
    # 24 m/s^2, a tilt far past 0.3 rad; the barrier holds the cone (never a box on roll and pitch: issue 28 saw
    # a +-35 degree box allow 48 degrees).
    sc = hpfvva.load_scenario(ROOM)
    sc.field.speed = 3.0
    sc.field.slow_radius = 1.5
    sc.controller.k_lambda = 8.0
    sc.flights[0].vehicle.params = {"tilt_max": 0.3}
    run = hpfvva.run(sc).runs[0]
    s = run.summary()
    tilt = _tilt(np.asarray(run.control))
    assert tilt.max() == pytest.approx(0.3, abs=1e-9)  # reached, never passed
    assert s["barrier"]["switches"] >= 2 and s["barrier"]["held_inward_seconds"] == 0.0
    assert (tilt > 0.3 - 1e-6).sum() > 10  # held on the cone over many rows


def _vva_numpy(k_u: float, k_l: float, field) -> callable:
    """Eq. (5), (10) and (14) for the multirotor, written from the paper: P' = v, v' = F, u' = K_u J_u^T (K_l (Pr -
    v) - F); J_lambda = I, J_u by central differences of f_numpy."""

    def rhs(_t, y):
        p, v, u = y[:3], y[3:6], y[6:9]
        f = f_numpy(v, u)
        ju = np.zeros((3, 3))
        for j in range(3):
            a, b = u.copy(), u.copy()
            a[j] += 1e-7
            b[j] -= 1e-7
            ju[:, j] = (f_numpy(v, a) - f_numpy(v, b)) / 2e-7
        lam_r = k_l * (np.asarray(field.velocity(p)) - v)
        return np.concatenate([v, f, k_u * ju.T @ (lam_r - f)])

    return rhs


FREE = """
[field]
type = "attractor"
target = [1.5, 3.2, 0.9]
speed = 0.5
slow_radius = 0.5

[vehicle]
model = "multirotor"
position = [0.8, 3.0, 0.6]

[controller]
k_u = 1.0
k_lambda = 2.0

[simulation]
t_end = 4.0
output_dt = 0.02
rtol = 1e-10
atol = 1e-12
"""


def test_a_free_flight_agrees_with_an_independent_integration(tmp_path):
    # An attractor field, no bound reached: hpfvva's CVODE run against scipy's DOP853 at tight tolerances.
    path = tmp_path / "free.toml"
    path.write_text(FREE)
    run = hpfvva.run(hpfvva.load_scenario(path)).runs[0]
    field = control.AttractorField(np.array([1.5, 3.2, 0.9]), 0.5, 0.5)
    y0 = np.concatenate([[0.8, 3.0, 0.6], np.zeros(3), [1.0, 0.0, 0.0]])
    ref = solve_ivp(_vva_numpy(1.0, 2.0, field), (0, 4.0), y0, method="DOP853", rtol=1e-11, atol=1e-12,
                    t_eval=np.asarray(run.t))
    assert run.summary()["barrier"]["switches"] == 0
    assert np.max(np.abs(ref.y[:3].T - np.asarray(run.position))) < 1e-6
    assert np.max(np.abs(ref.y[6:].T - np.asarray(run.control))) < 1e-5


def _crosswind(tmp_path, lambda_rate: str, compensation: bool) -> dict:
    text = ROOM.read_text().replace("[simulation]", "[wind]\nmean = [0.0, 1.0, 0.0]\n\n[simulation]")
    text = text.replace("k_lambda = 2.0", f"k_lambda = 2.0\nlambda_rate = \"{lambda_rate}\"\n"
                        f"wind_compensation = {str(compensation).lower()}")
    path = tmp_path / f"wind-{lambda_rate}-{compensation}.toml"
    path.write_text(text)
    return hpfvva.run(hpfvva.load_scenario(path)).runs[0].summary()


def test_wind_is_airspeed_drag_and_measured_lambda_rate_removes_the_steady_error(tmp_path):
    # Issue 28: in a 1 m/s crosswind eq. (14) blind to the wind never arrives (a steady velocity error d / K_l);
    # with the measured lambda' (integral action) it flies as without wind; with the known wind compensated in F
    # too.
    blind = _crosswind(tmp_path, "model", compensation=False)
    assert blind["status"] != "converged" and blind["final_distance"] > 0.05
    measured = _crosswind(tmp_path, "measured", compensation=False)
    assert measured["status"] == "converged", measured["message"]
    known = _crosswind(tmp_path, "model", compensation=True)
    assert known["status"] == "converged", known["message"]


ROTORPY = _coarse("room-rotorpy.toml")


def test_rotorpy_crazyflie_flies_the_room_as_the_model_does(tmp_path):
    # A plant nobody here wrote: RotorPy's Crazyflie (its aerodynamics, motors and attitude loop) stepped at 100 Hz
    # by the discrete-time controller. Issue 28's prototype: arrival 11.3 s, clearance 0.44.
    text = ROTORPY.read_text().replace("t_end = 30.0", "t_end = 13.0")  # it stops on arrival
    path = tmp_path / "r.toml"
    path.write_text(text)
    r1 = hpfvva.run(hpfvva.load_scenario(path)).runs[0]
    short = tmp_path / "short.toml"
    short.write_text(text.replace("t_end = 13.0", "t_end = 1.0"))
    s = r1.summary()
    assert s["status"] == "converged" and s["arrival_time"] is not None and s["arrival_time"] < 13.0
    assert s["t_final"] == pytest.approx(s["arrival_time"], abs=0.011)  # stop_on_arrival: the command period after
    assert s["min_clearance"] > 0.3
    assert s["plant"]["type"] == "rotorpy" and s["plant"]["max_tilt_cmd"] <= 0.6 + 1e-12
    assert s["integrator"]["method"].startswith("RotorPy")
    model = hpfvva.run(hpfvva.load_scenario(ROOM)).runs[0]
    k = np.searchsorted(np.asarray(model.t), np.asarray(r1.t))
    gap = np.linalg.norm(np.asarray(model.position)[k] - np.asarray(r1.position), axis=1)
    assert gap.max() < 0.15  # the model is a good model of the Crazyflie at 0.5 m/s
    r2 = hpfvva.run(hpfvva.load_scenario(short)).runs[0]
    k = len(r2.t) - 1  # (the short run's last row is at its own t_end)
    assert np.array_equal(np.asarray(r1.position)[:k], np.asarray(r2.position)[:k])  # the same to the last digit


def test_rotorpy_needs_a_multirotor(cli, tmp_path):
    text = (SCENARIOS / "paper/fig25-29-spherical-target.toml").read_text() + '\n[plant]\ntype = "rotorpy"\n'
    path = tmp_path / "bad.toml"
    path.write_text(text)
    r = cli("run", str(path), "-o", str(tmp_path / "out"))
    assert r.returncode == 2
    lines = [x for x in r.stderr.splitlines() if x.strip()]
    assert len(lines) == 1 and "[plant] type" in lines[0] and "multirotor" in lines[0], r.stderr
    assert not (tmp_path / "out").exists()


def test_rotorpy_flies_in_the_scenario_s_wind(tmp_path):
    # [wind] reaches RotorPy's state (the air its aerodynamics act against) and the trajectory's wind columns.
    calm_text = ROTORPY.read_text().replace("t_end = 30.0", "t_end = 2.0")
    windy, calm_path = tmp_path / "w.toml", tmp_path / "c.toml"
    windy.write_text(calm_text.replace("[simulation]", "[wind]\nmean = [0.0, 0.5, 0.0]\n\n[simulation]"))
    calm_path.write_text(calm_text)
    run = hpfvva.run(hpfvva.load_scenario(windy)).runs[0]
    assert np.all(np.asarray(run.wind) == np.array([0.0, 0.5, 0.0]))
    assert run.summary()["wind"]["speed_met_max"] == pytest.approx(0.5)
    calm = hpfvva.run(hpfvva.load_scenario(calm_path)).runs[0]
    assert np.max(np.abs(np.asarray(run.position) - np.asarray(calm.position))) > 1e-4  # the wind pushed it


@pytest.mark.parametrize("k_u, warned", [(1.0, True), (0.1, False)])
def test_a_measured_lambda_rate_faster_than_the_attitude_loop_is_a_warning(tmp_path, k_u, warned):
    # Measured on RotorPy's hummingbird in the two-routes wind (docs/plants.md): K_u = 1 (K_u g^2 = 96/s against an
    # attitude bandwidth of 23 rad/s) saturated thrust and tilt and timed out; K_u = 0.1 converged.
    text = ROTORPY.read_text().replace("k_u = 1.0", f"k_u = {k_u}").replace(
        "k_lambda = 2.0", 'k_lambda = 2.0\nlambda_rate = "measured"').replace('"crazyflie"', '"hummingbird"')
    path = tmp_path / "m.toml"
    path.write_text(text)
    warnings = hpfvva.translate.prepare(hpfvva.load_scenario(path), planners=False).warnings
    assert any("attitude bandwidth" in w and "[controller] lambda_rate" in w for w in warnings) == warned


def test_models_lists_the_multirotor_s_parameters_as_a_scenario_names_them(cli):
    out = cli("models").stdout
    line = next(x for x in out.splitlines()[out.splitlines().index(next(
        x for x in out.splitlines() if x.startswith("multirotor:"))):] if x.strip().startswith("params:"))
    assert "drag = [0.25, 0.25, 0.2]" in line and '"control"' in line
    assert "drag_x" not in line and "yaw_control" not in line


def test_setpoints_are_in_px4_conventions():
    # Level at yaw 0 the nose points along +x (east): NED yaw 90 degrees.
    from hpfvva.outputs.setpoints import ENU_TO_NED, enu_flu_rotation, ned_frd_quaternions

    q = ned_frd_quaternions(np.zeros(1), np.zeros(1), np.zeros(1))[0]
    assert np.allclose(q, [math.cos(math.pi / 4), 0, 0, math.sin(math.pi / 4)], atol=1e-12)
    rng = np.random.default_rng(8)
    roll, pitch, yaw = rng.uniform(-0.6, 0.6, 50), rng.uniform(-0.6, 0.6, 50), rng.uniform(-3, 3, 50)
    qs = ned_frd_quaternions(roll, pitch, yaw)
    from scipy.spatial.transform import Rotation

    r_ned = Rotation.from_quat(np.column_stack([qs[:, 1:], qs[:, 0]])).as_matrix()
    r_enu = enu_flu_rotation(roll, pitch, yaw).as_matrix()
    for k in range(50):
        # The thrust: -z of FRD in NED is the FLU body z in ENU, mapped to NED; the nose (x) likewise.
        assert np.allclose(r_ned[k] @ [0, 0, -1], ENU_TO_NED @ r_enu[k] @ [0, 0, 1], atol=1e-12)
        assert np.allclose(r_ned[k] @ [1, 0, 0], ENU_TO_NED @ r_enu[k] @ [1, 0, 0], atol=1e-12)
    assert np.all(qs[:, 0] >= 0)


def test_a_run_writes_setpoints_attitude_and_the_plant_summary(tmp_path):
    sc = hpfvva.load_scenario(ROOM)
    sc.simulation.t_end = 3.0
    out = tmp_path / "o"
    res = hpfvva.run(sc)
    res.write(out)
    rows = np.loadtxt(out / "setpoints.csv", delimiter=",", skiprows=1)
    head = (out / "setpoints.csv").read_text().splitlines()[0].split(",")
    assert head == ["t", "x_ned", "y_ned", "z_ned", "vx_ned", "vy_ned", "vz_ned", "qw", "qx", "qy", "qz",
                    "thrust_norm"]
    run = res.runs[0]
    assert np.allclose(rows[:, 1], run.position[:, 1]) and np.allclose(rows[:, 3], -run.position[:, 2])
    assert np.allclose(rows[0, -1], 1.0 / 2.0)  # hover over thrust_max 2
    assert np.allclose(np.linalg.norm(rows[:, 7:11], axis=1), 1.0)
    assert (out / "attitude.png").exists() and not (out / "orientation.png").exists()
    plant = run.summary()["plant"]
    assert plant["type"] == "model" and plant["rate"] is None and plant["max_tilt"] == plant["max_tilt_cmd"]


def test_the_cone_held_counts_as_time_at_a_bound():
    sc = hpfvva.load_scenario(ROOM)
    sc.field.speed, sc.field.slow_radius = 3.0, 1.5
    sc.controller.k_lambda = 8.0
    sc.flights[0].vehicle.params = {"tilt_max": 0.3}
    run = hpfvva.run(sc).runs[0]
    tilt = _tilt(np.asarray(run.control))
    t = np.asarray(run.t)
    on = tilt >= 0.3 - 1e-9
    assert run.summary()["plant"]["seconds_at_bound"] >= float(np.sum(np.diff(t)[on[:-1]])) > 0.1


def test_a_lag_follows_its_first_order_law():
    # The lagged model plant against the closed form: a constant command c from a = 0 gives a(t) = c (1 - e^-t/tau).
    from hpfvva.plants import LaggedMultirotor

    m = control.make_model("multirotor")
    plant = LaggedMultirotor(m, np.zeros(3), np.zeros(3), np.array([1.0, 0.0, 0.0]), 0.05, 0.02)
    cmd = np.array([1.3, 0.2, -0.1])
    for _ in range(10):
        plant.step(cmd, 0.01)
    a = plant.actual()
    assert a["roll"] == pytest.approx(0.2 * (1 - math.exp(-0.1 / 0.05)), rel=1e-8)
    assert a["pitch"] == pytest.approx(-0.1 * (1 - math.exp(-0.1 / 0.05)), rel=1e-8)
    assert a["thrust"] == pytest.approx(1.0 + 0.3 * (1 - math.exp(-0.1 / 0.02)), rel=1e-8)


def test_the_model_plant_with_lags_flies_the_room_and_writes_both_attitudes(tmp_path):
    text = ROOM.read_text().replace("[controller]", "[plant]\nattitude_time_constant = 0.05\n"
                                    "motor_time_constant = 0.02\nrate = 100.0\n\n[controller]")
    text = text.replace("t_end = 30.0", "t_end = 30.0\nstop_on_arrival = true")
    path = tmp_path / "lag.toml"
    path.write_text(text)
    res = hpfvva.run(hpfvva.load_scenario(path))
    s = res.runs[0].summary()
    assert s["status"] == "converged", s["message"]
    assert s["plant"]["rate"] == 100.0 and s["plant"]["max_tilt"] < s["plant"]["max_tilt_cmd"] + 1e-9
    out = tmp_path / "o"
    res.write(out, plots=False)
    head = (out / "trajectory.csv").read_text().splitlines()[0].split(",")
    assert head[7:14] == ["thrust_cmd", "roll_cmd", "pitch_cmd", "roll", "pitch", "yaw", "thrust"]


def test_a_lag_on_another_model_is_bad_input(cli, tmp_path):
    text = (SCENARIOS / "paper/fig25-29-spherical-target.toml").read_text() + \
        "\n[plant]\nattitude_time_constant = 0.05\n"
    path = tmp_path / "bad.toml"
    path.write_text(text)
    r = cli("run", str(path), "-o", str(tmp_path / "out"))
    assert r.returncode == 2 and "[plant] attitude_time_constant" in r.stderr and "spherical" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and not (tmp_path / "out").exists()


@pytest.mark.parametrize("speed, slow, warned", [(3.0, 0.5, True), (3.0, 1.5, False), (0.5, 0.5, False)])
def test_a_field_slope_faster_than_the_attitude_loop_is_a_warning(tmp_path, speed, slow, warned):
    # bench/multirotor_vs_se3.py on RotorPy's Crazyflie (bandwidth 17.6 rad/s): 3 m/s with slow_radius 0.5 (a slope
    # of 6/s) did not arrive; with slow_radius 1.5 (2/s) it did.
    text = ROTORPY.read_text().replace("speed = 0.5", f"speed = {speed}").replace("slow_radius = 0.5",
                                                                                   f"slow_radius = {slow}")
    path = tmp_path / "s.toml"
    path.write_text(text)
    warnings = hpfvva.translate.prepare(hpfvva.load_scenario(path), planners=False).warnings
    assert any("[field]" in w and "slope" in w for w in warnings) == warned


def _controller_settings(lead: float, measured: bool) -> control.ControllerSettings:
    cs = control.ControllerSettings()
    cs.k_u, cs.k_lambda, cs.lead_time, cs.measured_lambda_rate = 0.08, 2.0, lead, measured
    return cs


@pytest.mark.parametrize("measured", [False, True])
def test_lead_time_is_a_predictor_in_front_of_the_controller(measured):
    # [controller] lead_time: a controller with lead tau given the measured states gives the commands of one without
    # lead given the predicted states, written here from docs/plants.md: r the measured lambda's difference quotient
    # filtered to first order (alpha = 1/5, 0 at the first command), lambda + tau r, P + tau (v + v + tau r) / 2.
    m = control.make_model("multirotor")
    field = control.AttractorField(np.array([3.0, 1.0, 1.5]), 1.0, 0.5)
    tau, dt, alpha = 0.05, 0.01, 1.0 / 5.0
    led = control.SampledController(m, field, _controller_settings(tau, measured), np.array([1.0, 0.0, 0.0]), None)
    plain = control.SampledController(m, field, _controller_settings(0.0, measured), np.array([1.0, 0.0, 0.0]), None)
    rng = np.random.default_rng(11)
    p, v, r, last = np.array([0.5, 0.5, 0.5]), np.zeros(3), np.zeros(3), None
    for k in range(30):
        if last is not None:
            r = r + alpha * ((v - last) / dt - r)
        last = v.copy()
        v_hat = v + tau * r
        p_hat = p + 0.5 * tau * (v + v_hat)
        a = led.step(k * dt, p, v, dt)
        b = plain.step(k * dt, p_hat, v_hat, dt)
        assert np.allclose(a, b, rtol=0, atol=1e-13), k
        v = v + dt * rng.normal(0.0, 2.0, 3)  # any measured motion: the identity holds step by step
        p = p + dt * v
    assert not np.allclose(a, control.SampledController(m, field, _controller_settings(0.0, measured),
                                                        np.array([1.0, 0.0, 0.0]), None).step(0.0, p, v, dt))


def test_a_negative_lead_time_is_bad_input(cli, tmp_path):
    path = tmp_path / "lead.toml"
    path.write_text(ROOM.read_text().replace("[controller]", "[controller]\nlead_time = -0.1"))
    r = cli("run", str(path), "-o", str(tmp_path / "o"))
    lines = [x for x in r.stderr.splitlines() if x.strip()]
    assert r.returncode == 2 and len(lines) == 1, r.stderr
    assert "[controller]" in lines[0] and "lead_time" in lines[0] and not (tmp_path / "o").exists()


def test_lead_time_offsets_a_slow_attitude_loop(tmp_path):
    # The room at 2 m/s on the model plant with a 0.1 s attitude lag (feed-forward on): the late turn through the
    # window cuts its corner; the predictor over the lag flies it wider.
    def fly(lead: float) -> dict:
        text = ROOM.read_text().replace("speed = 0.5", "speed = 2.0").replace(
            "[controller]", "[plant]\nattitude_time_constant = 0.1\nrate = 100.0\n\n[controller]\nfeed_forward = true\n"
            f"lead_time = {lead}").replace("k_u = 1.0", "k_u = 0.08").replace(
            "t_end = 30.0", "t_end = 12.0\nstop_on_arrival = true")
        path = tmp_path / f"lead-{lead}.toml"
        path.write_text(text)
        return hpfvva.run(hpfvva.load_scenario(path)).runs[0].summary()

    without, with_lead = fly(0.0), fly(0.1)
    assert with_lead["status"] == "converged", with_lead["message"]
    assert with_lead["min_clearance"] > without["min_clearance"] + 0.01, (without["min_clearance"],
                                                                          with_lead["min_clearance"])


def _streamline_curvature(ref, p: np.ndarray, h: float) -> float:
    """|dn/ds| of the reference's unit direction n at p: a central difference along n, written here (not the core's
    curvature()), at its own step h."""
    def n(q):
        v = np.asarray(ref.velocity(q))
        return v / np.linalg.norm(v)

    d = n(p)
    return float(np.linalg.norm(n(p + 0.5 * h * d) - n(p - 0.5 * h * d)) / h)


def test_max_acceleration_caps_turns_and_braking_and_zero_is_eq1():
    # [field] max_acceleration = a: v^2 kappa <= a on the streamlines (kappa measured here from the uncapped field
    # over two grid spacings, as docs/controller.md defines it; over one, the curvature of the interpolated
    # field's streamlines, kinked at the cells' faces, reads higher), and along a streamline v^2 falls by about
    # 2 a per metre at most, over a grid spacing or more (braking to the turn ahead at a: within 25%, the kinks
    # again); a = 0 is eq. (1)'s speed exactly, and the cap never raises it.
    sc = hpfvva.load_scenario(ROOM)
    sc.field.speed = 3.0
    plan = hpfvva.plan(sc)
    free = plan.field.reference
    a = 2.0
    sc.field.max_acceleration = a
    capped = hpfvva.plan(sc).field.reference
    assert capped.max_acceleration == a and free.max_acceleration == 0.0
    h = 0.2
    # march the capped field's streamline from the start, in steps of h / 4
    q, speeds, kappas, binding = np.asarray(plan.path[0], dtype=float), [], [], 0
    for _ in range(400):
        v = np.asarray(capped.velocity(q))
        vf = np.asarray(free.velocity(q))
        s = float(np.linalg.norm(v))
        if capped.distance(q) < 0.6:  # the goal's ramp (slow_radius 0.5 and the goal region) takes over
            break
        assert s <= np.linalg.norm(vf) + 1e-12
        assert np.allclose(v / s, vf / np.linalg.norm(vf), atol=1e-12)  # the direction is eq. (1)'s
        speeds.append(s)
        kappas.append(_streamline_curvature(free, q, 2.0 * h))
        binding += s < np.linalg.norm(vf) - 1e-9
        q = q + 0.25 * h * v / s
    speeds, kappas = np.array(speeds), np.array(kappas)
    assert binding > 20  # the cap acts on this flight
    assert np.all(speeds ** 2 * kappas <= a * (1 + 1e-9)), (speeds ** 2 * kappas).max()
    for lag in (4, 8):  # one and two grid spacings
        fall = (speeds[lag:] ** 2 - speeds[:-lag] ** 2) / (0.25 * h * lag)
        assert fall.min() >= -2.0 * a * 1.25, (lag, fall.min())
    p = np.asarray(plan.path[len(plan.path) // 2], dtype=float)
    sc.field.max_acceleration = 0.0
    assert np.array_equal(np.asarray(hpfvva.plan(sc).field.reference.velocity(p)), np.asarray(free.velocity(p)))


@pytest.mark.parametrize("k_u, warned", [(1.0, False), (1.5, True), (2.5, True)])
def test_the_sampled_euler_step_diverges_where_it_is_warned(tmp_path, k_u, warned):
    # Near hover u' = Q is u' = -K_u J_u^T J_u (u - u*) with J_u J_u^T = g^2 I: forward Euler over the period 1/rate
    # multiplies the error by 1 - K_u g^2 / rate, which overshoots above 1 and grows above 2. At 100 Hz: K_u = 1 is
    # 0.96, 1.5 is 1.44, 2.5 is 2.45. The warning names the ratio; the controller, held at one measured state,
    # shows it.
    text = ROTORPY.read_text().replace("k_u = 1.0", f"k_u = {k_u}")
    path = tmp_path / "m.toml"
    path.write_text(text)
    warnings = hpfvva.translate.prepare(hpfvva.load_scenario(path), planners=False).warnings
    assert any("Euler step" in w and "[controller]" in w for w in warnings) == warned, warnings
    m = control.make_model("multirotor")
    cs = control.ControllerSettings()
    cs.k_u, cs.k_lambda = k_u, 2.0
    ctl = control.SampledController(m, control.UniformField(np.zeros(3)), cs, np.array([1.05, 0.02, -0.02]), None)
    errors = [np.linalg.norm(ctl.step(0.01 * k, np.zeros(3), np.zeros(3), 0.01) - [1.0, 0.0, 0.0])
              for k in range(40)]
    assert (errors[-1] > errors[0]) == (k_u * G * G / 100.0 > 2.0), errors[::8]
