"""Wind (contract v2, "Wind"): moving air, compensation in eq. (14), the drift planner, outputs, bad input."""

from __future__ import annotations

import csv
import importlib.util
import json
import math
import shutil

import hpfvva
import numpy as np
import pytest
from conftest import SCENARIOS, assert_bad_input
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from test_run import FW_LINE, fw_F, fw_G, fw_Jl, fw_Ju, line_ref, write

WIND = SCENARIOS / "wind"


def load(name: str, **changes):
    sc = hpfvva.load_scenario(WIND / f"{name}.toml")
    for dotted, value in changes.items():
        obj = sc
        *head, last = dotted.split(".")
        for h in head:
            obj = getattr(obj, h)
        setattr(obj, last, value)
    return sc


def offset_closed_form(w: float, speed: float = 1.0, approach: float = math.pi / 3, gain: float = 1.0) -> float:
    """Without compensation the line field's approach component balances the crosswind: speed sin(a(d)) = |w|,
    a(d) = approach (2/pi) atan(gain d)."""
    return math.tan(math.pi / 2 * math.asin(w / speed) / approach) / gain


@pytest.mark.parametrize("w", [0.1, 0.3, 0.5])
def test_crosswind_line_with_and_without_compensation(w):
    """A fixed wing on the line of figs. 14-20 in a steady crosswind: compensated, the cross-track error goes to
    the integrator's tolerance; the paper's eq. (14) settles at the closed-form offset."""
    on = hpfvva.run(load("crosswind-line", **{"wind.mean": [0.0, w, 0.0]}))
    off = hpfvva.run(load("crosswind-line", **{"wind.mean": [0.0, w, 0.0], "controller.wind_compensation": False}))
    d_on, d_off = on.runs[0].result.distance, off.runs[0].result.distance
    assert on.status == "converged" and d_on[-1] < 1e-7, d_on[-1]
    assert off.status == "timeout"
    assert d_off[-1] == pytest.approx(offset_closed_form(w), rel=1e-6)
    # settled: the last 10 s hold the offset
    t = off.runs[0].t
    assert np.ptp(np.asarray(d_off)[t > t[-1] - 10]) < 1e-6
    # the wind columns hold the wind met
    assert np.all(on.runs[0].wind == np.array([0.0, w, 0.0]))


def test_compensated_controller_keeps_the_barrier_bounds(tmp_path):
    """The line of figs. 14-20 in a crosswind of 30%, compensated, with the bank bounded below what the unbounded
    flight uses: the barrier holds the bound (exactly, by CVODE's root finding) and the vehicle still converges."""
    path = write(tmp_path, FW_LINE.replace("[simulation]", "[wind]\nmean = [0.0, 0.3, 0.0]\n\n[simulation]")
                 .replace("t_end = 20.0", "t_end = 40.0"))
    free = hpfvva.run(hpfvva.load_scenario(path))
    assert np.abs(free.runs[0].control[:, 2]).max() > 0.05
    sc = hpfvva.load_scenario(path)
    sc.controller.u_min = {"sigma": -0.03}
    sc.controller.u_max = {"sigma": 0.03}
    res = hpfvva.run(sc)
    s = res.summary()
    assert np.abs(res.runs[0].control[:, 2]).max() <= 0.03
    assert s["barrier"]["events"] > 0 and s["barrier"]["eq45_condition_held"]
    assert res.status == "converged" and s["final_distance"] < 1e-6


def test_gusty_flight_matches_an_independent_integration(tmp_path):
    """P' = G + w(t) with a mean crosswind (compensated) and Dryden gusts (not), against scipy's DOP853 on an
    independent implementation of eq. (6) and (14); the gusts themselves are the core's (their statistics are
    checked against MIL-F-8785C in tests/cpp/test_wind.cpp)."""
    text = FW_LINE.replace("[simulation]", "[wind]\nmean = [0.0, 0.3, 0.05]\nturbulence = \"dryden\"\n"
                                           "intensity = 0.1\nlength_scale = 5.0\nseed = 3\n\n[simulation]")
    text = text.replace("t_end = 20.0", "t_end = 3.0")
    sc = hpfvva.load_scenario(write(tmp_path, text))
    res = hpfvva.run(sc)
    run = res.runs[0]
    wind = run.setup.simulation.wind
    mean = np.array([0.0, 0.3, 0.05])

    def rhs(t, y):
        P, lam, u = y[:3], y[3:6], y[6:]
        ref = line_ref(P, np.array([0, 2, 2.0]), np.array([1, 0, 0.0])) - mean  # compensated: G + w_known = ref
        lam_r = 2.0 * fw_Jl(lam).T @ (ref - fw_G(lam))
        du = 5.0 * fw_Ju(lam, u).T @ (lam_r - fw_F(lam, u))
        return np.concatenate([fw_G(lam) + mean + np.asarray(wind.gust(t)), fw_F(lam, u), du])

    y0 = np.array([0, 0, 0, 1.0, 0.0, 0.785398, 0.0, 9.81, 0.0])
    ref = solve_ivp(rhs, (0, sc.simulation.t_end), y0, method="DOP853", rtol=1e-11, atol=1e-12, t_eval=run.t)
    assert ref.success
    err = np.abs(run.rows[:, :9] - ref.y.T) / np.maximum(1.0, np.abs(ref.y.T))
    assert err.max() < 1e-6, err.max()  # CVODE at rtol 1e-10: measured 1e-8
    gust = np.array([wind.gust(t) for t in run.t])
    assert np.allclose(run.wind, mean + gust, atol=1e-15)
    assert np.abs(gust).max() > 0.05  # the gusts were there


def _two_routes():
    spec = importlib.util.spec_from_file_location("make_two_routes", WIND / "make_two_routes.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_drift_field_takes_the_tailwind_route_and_arrives_sooner(tmp_path):
    """The bundled two-route world: the plain harmonic field takes the wider south route into the headwind; the
    drift field takes the north tailwind route, arrives sooner and spends less control effort."""
    plain = hpfvva.run(load("two-routes-harmonic"))
    drift = hpfvva.run(load("two-routes-drift"))
    sp, sd = plain.summary(), drift.summary()
    assert sp["status"] == sd["status"] == "converged"
    y_plain, y_drift = plain.runs[0].position[:, 1], drift.runs[0].position[:, 1]
    assert y_plain.min() < 4.5 and y_plain.max() < 7.0  # south of the block (y < 4.5)
    assert y_drift.max() > 9.0 and y_drift.min() > 5.5  # north of it (y > 9)
    assert sd["arrival_time"] < 0.9 * sp["arrival_time"]
    assert sd["control_effort"] < 0.9 * sp["control_effort"]
    # the wind columns follow the generator's analytic wind to the interpolation's accuracy
    run = drift.runs[0]
    want = _two_routes().wind(run.position[:, 0], run.position[:, 1])
    assert np.abs(run.wind[:, 0] - want).max() < 2e-3
    assert np.all(run.wind[:, 1:] == 0.0)
    d = sd["field"]["drift"]
    assert d["status"] == "settled" and d["drift_gain"] == 2.0
    # trajectory.csv: the wind columns, written
    out = drift.write(tmp_path / "out", plots=False)
    with open(out / "trajectory.csv") as fh:
        header = next(csv.reader(fh))
    assert header[-6:-3] == ["wind_x", "wind_y", "wind_z"] and header[-3:] == ["vx_cmd", "vy_cmd", "vz_cmd"]
    table = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1)
    assert np.allclose(table[:, -6:-3], run.wind)


def test_drift_gain_zero_is_the_harmonic_field():
    a = hpfvva.plan(load("two-routes-drift", **{"field.drift_gain": 0.0}))
    b = hpfvva.plan(load("two-routes-harmonic"))
    assert np.array_equal(a.field.log_attraction, b.field.log_attraction)
    assert np.array_equal(a.path, b.path)


def test_turbulence_seeds_are_reproducible_and_swept(tmp_path):
    text = FW_LINE.replace("[simulation]", "[wind]\nturbulence = \"dryden\"\nintensity = 0.2\nseed = 4\n\n"
                                           "[simulation]").replace("t_end = 20.0", "t_end = 4.0")
    sc = hpfvva.load_scenario(write(tmp_path, text))
    a, b = hpfvva.run(sc), hpfvva.run(sc)
    assert np.array_equal(a.runs[0].wind, b.runs[0].wind)
    df = hpfvva.sweep(sc, vary={"wind.intensity": [0.2]}, seeds=[0, 1], jobs=1, progress=False)
    finals = df["final_distance"].to_numpy()
    assert finals[0] != finals[1]  # --seeds sets the turbulence seed
    sc.wind.seed = 1
    assert hpfvva.run(sc).summary()["final_distance"] == pytest.approx(float(finals[1]), rel=0, abs=1e-12)
    s = a.summary()["wind"]
    assert s["turbulence"] == "dryden" and s["seed"] == 4 and s["sample_period"] == 0.05
    assert 0.05 < max(s["gust_rms"]) < 0.5  # a 4 s window of gusts of sigma 0.2, correlation time 20 s


def test_sweep_solves_a_drift_field_once_whatever_the_gusts():
    sc = load("two-routes-gusts", **{"simulation.t_end": 1.0})
    df = hpfvva.sweep(sc, vary={"wind.intensity": [0.05, 0.1]}, seeds=[0], jobs=1, progress=False)
    assert df.attrs["fields_solved"] == 1 and len(df) == 2


def test_wind_plots_and_summary(tmp_path, cli):
    out = tmp_path / "cw"
    res = cli("run", str(WIND / "crosswind-line.toml"), "-o", str(out), "--check")
    assert res.returncode == 0, res.stderr
    assert "arrival time" in res.stdout
    assert (out / "wind.png").stat().st_size > 0
    s = json.loads((out / "summary.json").read_text())
    assert s["controller"]["wind_compensation"] is True
    assert s["wind"]["mean"] == [0.0, 0.3, 0.0] and s["warnings"] == []
    assert s["control_effort"] > 0


# ---- bad input ---------------------------------------------------------------------------------------------


def _wind_case(tmp_path, wind: str, field_type: str = "drift", world_upper: str = "[20.0, 12.0]"):
    shutil.copy(WIND / "two-routes-wind.npz", tmp_path / "two-routes-wind.npz")
    text = (WIND / "two-routes-drift.toml").read_text()
    text = text.replace('[wind]\nfile = "two-routes-wind.npz"', "[wind]\n" + wind)
    text = text.replace('type = "drift"', f'type = "{field_type}"').replace("upper = [20.0, 12.0]",
                                                                          f"upper = {world_upper}")
    if field_type != "drift":
        text = text.replace("drift_gain = 2.0\n", "")
    return write(tmp_path, text)


def _npz(tmp_path, name="w.npz", **arrays):
    base = {"lower": np.array([0.0, 0.0]), "upper": np.array([20.0, 12.0]), "spacing": np.array(1.0),
            "wx": np.zeros((21, 13)), "wy": np.zeros((21, 13)), "wz": np.zeros((21, 13))}
    base.update(arrays)
    np.savez(tmp_path / name, **{k: v for k, v in base.items() if v is not None})
    return name


BAD = {
    "box does not cover the world": (lambda p: f'file = "{_npz(p, upper=np.array([19.0, 12.0]), wx=np.zeros((20, 13)), wy=np.zeros((20, 13)), wz=np.zeros((20, 13)))}"',  # noqa: E501
                                     ["[wind]", "file", "does not cover the world", "axis x"]),
    "non-finite values": (lambda p: f'file = "{_npz(p, wx=np.where(np.arange(21 * 13).reshape(21, 13) == 40, np.nan, 0.0))}"',  # noqa: E501
                          ["[wind]", "file", "non-finite", "(3, 1)"]),
    "missing array": (lambda p: f'file = "{_npz(p, wz=None)}"', ["[wind]", "file", "lacks", "wz"]),
    "wrong shape": (lambda p: f'file = "{_npz(p, wx=np.zeros((21, 12)))}"', ["[wind]", "file", "shape"]),
    "spacing of shape (1, 1)": (lambda p: f'file = "{_npz(p, spacing=np.ones((1, 1)))}"',  # was np.broadcast_to's
                                ["[wind]", "file", "spacing", "shape (1, 1)"]),            # traceback (issue 32)
    "not an npz": (lambda p: (p / "x.npz").write_text("hello") and 'file = "x.npz"', ["[wind]", "file",
                                                                                     "cannot read wind file"]),
    "no such file": (lambda p: 'file = "nowhere.npz"', ["[wind]", "file", "not found"]),
    "negative intensity": (lambda p: 'mean = [0.1, 0.0, 0.0]\nturbulence = "dryden"\nintensity = -0.1',
                           ["[wind]", "intensity", "negative"]),
    "intensity without turbulence": (lambda p: "intensity = 0.1", ["[wind]", "intensity", "dryden"]),
    "turbulence without intensity": (lambda p: 'turbulence = "dryden"', ["[wind]", "intensity", "missing"]),
    "unknown turbulence": (lambda p: 'turbulence = "von-karman"\nintensity = 0.1', ["[wind]", "turbulence",
                                                                                   "dryden"]),
    "mean length": (lambda p: "mean = [0.1, 0.0]", ["[wind]", "mean", "3 entries"]),
    "mean non-finite": (lambda p: "mean = [nan, 0.0, 0.0]", ["[wind]", "mean", "finite"]),
    "negative length scale": (lambda p: 'turbulence = "dryden"\nintensity = 0.1\nlength_scale = -2.0',
                              ["[wind]", "length_scale", "positive"]),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_wind_input_is_one_line_naming_file_table_and_key(tmp_path, case):
    make, needles = BAD[case]
    assert_bad_input(_wind_case(tmp_path, make(tmp_path)), needles)


@pytest.mark.parametrize("case", ["box does not cover the world", "negative intensity"])
def test_bad_wind_input_exits_2_with_nothing_written(cli, tmp_path, case):
    make, needles = BAD[case]
    path = _wind_case(tmp_path, make(tmp_path))
    out = tmp_path / "out"
    res = cli("run", str(path), "-o", str(out))
    assert res.returncode == 2, (res.stdout, res.stderr)
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in res.stderr, res.stderr
    assert all(n in lines[0] for n in needles)
    assert not out.exists()


def test_drift_field_without_wind_is_bad_input(cli, tmp_path):
    text = (WIND / "two-routes-drift.toml").read_text().replace('[wind]\nfile = "two-routes-wind.npz"\n', "")
    path = write(tmp_path, text)
    res = cli("plan", str(path), "-o", str(tmp_path / "out"))
    assert res.returncode == 2 and len(res.stderr.strip().splitlines()) == 1
    assert "[field] type" in res.stderr and "[wind]" in res.stderr


def test_wind_faster_than_the_vehicle_is_a_warning_not_bad_input(cli, tmp_path):
    """Contract v2: not bad input; said plainly, on stderr and in summary.json."""
    path = _wind_case(tmp_path, "mean = [-1.2, 0.0, 0.0]", field_type="harmonic")
    out = tmp_path / "out"
    res = cli("run", str(path), "-o", str(out), "--no-plots")
    assert res.returncode == 0, res.stderr
    warn = [line for line in res.stderr.splitlines() if "warning" in line]
    assert len(warn) == 1 and "unreachable upwind" in warn[0] and "[wind]" in warn[0]
    s = json.loads((out / "summary.json").read_text())
    assert len(s["warnings"]) == 1 and "1.2" in s["warnings"][0]
    assert s["arrival_time"] is None  # it cannot make way against the wind


# ---- any [wind] table: loaded and built, or refused in one line ---------------------------------------------

_NUMBERS = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-(2**70), 2**70))


@settings(max_examples=150, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(mean=st.one_of(st.none(), st.lists(_NUMBERS, max_size=4)),
       turbulence=st.sampled_from([None, "dryden", "karman", 3]),
       intensity=st.one_of(st.none(), _NUMBERS), length_scale=st.one_of(st.none(), _NUMBERS),
       seed=st.one_of(st.none(), st.integers(-(2**63), 2**64 - 1), st.floats()),
       t_end=st.sampled_from([1.0, 30.0, 1e7]))
def test_any_wind_table_loads_or_is_refused_in_one_line(tmp_path, mean, turbulence, intensity, length_scale, seed,
                                                        t_end):
    def toml(v):
        if isinstance(v, str):
            return json.dumps(v)
        if isinstance(v, float) and not math.isfinite(v):
            return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf")
        if isinstance(v, list):
            return "[" + ", ".join(toml(x) for x in v) + "]"
        return repr(v)

    keys = {"mean": mean, "turbulence": turbulence, "intensity": intensity, "length_scale": length_scale,
            "seed": seed}
    table = "[wind]\n" + "".join(f"{k} = {toml(v)}\n" for k, v in keys.items() if v is not None)
    text = FW_LINE.replace("[simulation]", table + "\n[simulation]").replace("t_end = 20.0", f"t_end = {t_end!r}")
    path = write(tmp_path, text)
    try:
        sc = hpfvva.load_scenario(path)
        hpfvva.translate.check(sc)
    except hpfvva.ScenarioError as exc:
        assert "\n" not in str(exc) and str(exc).startswith(str(path)), str(exc)
        return
    field = hpfvva.translate.wind_field(sc, sc.flights[0], sc.simulation.t_end)
    if field is not None:
        assert np.all(np.isfinite(field.known([1.0, 2.0, 3.0])))
        assert np.all(np.isfinite(field.gust(0.7)))
