"""Contract v3, "Plants", type "jsbsim": JSBSim's aircraft behind hpfvva's inner loops (python/hpfvva/
jsbsim_plant.py). The shipped trim sweep against a fresh one and against the balance of forces in level flight;
trimmed straight and level flight held by the loops; the bank loop's step response as docs/plants.md states it;
the local frame; a short flight of the bundled line scenario; and the bad pairings."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import hpfvva
import numpy as np
import pytest
from conftest import ROOT, SCENARIOS
from hpfvva import jsbsim_plant as J
from hpfvva._core import control

pytest.importorskip("jsbsim")

LINE = SCENARIOS / "jsbsim" / "line-c172p.toml"
FRAME = J.LocalFrame(47.0, 8.0, 200.0)


def test_the_shipped_trim_sweep_is_what_the_sweep_writes():
    # the c172p's (the scenarios' aircraft; the other shipped tables are checked by the balance below, each sweep
    # takes 1.2 s alone and 15 s on a loaded machine)
    r = subprocess.run([sys.executable, str(ROOT / "tools" / "jsbsim_trim_sweep.py"), "c172p", "--check"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


@pytest.mark.parametrize("aircraft", ["c172p", "pa28", "J3Cub"])
def test_the_trim_sweep_balances_the_forces_of_level_flight(aircraft):
    # In trimmed straight and level flight, along the wind axes: T cos(alpha) = D and L + T sin(alpha) = W (the
    # thrust line taken along the body x axis; W with the standard g, 0.3% above JSBSim's own gravity at 300 m on
    # the equator). The stall speed is where JSBSim's trim first converges.
    t = J.identified(aircraft)
    w = t["mass"] * J.G
    for row in t["rows"]:
        assert row["thrust"] * math.cos(row["alpha"]) == pytest.approx(row["drag"], rel=0.005)
        assert row["lift"] + row["thrust"] * math.sin(row["alpha"]) == pytest.approx(w, rel=0.01)
    v = np.array([r["v"] for r in t["rows"]])
    assert t["stall_speed"] == v[0] and np.all(np.diff(v) == 1.0)
    assert J.trimmed(aircraft, t["stall_speed"] - 2.0, 0.0, 0.0, 300.0, 90.0) is None  # below it: no trim


def test_the_local_frame_round_trip_is_exact_and_a_degree_is_its_radius():
    p = np.array([1234.5, -678.9, 42.0])
    assert np.allclose(FRAME.to_local(*FRAME.to_geodetic(p)), p, rtol=0, atol=1e-9)
    m, n = J.radii(47.0)
    assert FRAME.m_per_deg_lat == pytest.approx(math.radians(1) * m) and 6.33e6 < m < n < 6.41e6


def _plant(v: float = 50.0, rate: float = 50.0) -> J.JSBSimPlant:
    t = J.identified("c172p")
    return J.JSBSimPlant("c172p", FRAME, np.array([0.0, 0.0, 300.0]), np.array([v, 0.0, 0.0]), rate,
                         params={"mass": t["mass"], "g": J.G}, table=t)


def _fly(plant: J.JSBSimPlant, command, seconds: float, rate: float = 50.0) -> np.ndarray:
    rows = []
    for k in range(int(round(seconds * rate))):
        _, lam = plant.measure()
        plant.step(command(k / rate, lam), 1.0 / rate)
        p, lam = plant.measure()
        rows.append([(k + 1) / rate, *p, *lam, plant.actual()["bank"], plant.actual()["load_factor"]])
    return np.array(rows)


def test_trimmed_level_flight_is_held():
    plant = _plant()
    w = plant.mass * J.G
    rows = _fly(plant, lambda t, lam: np.array([w * math.sin(lam[1]), w * math.cos(lam[1]), 0.0]), 30.0)
    assert np.max(np.abs(rows[:, 3] - 300.0)) < 3.0  # altitude within 3 m over 30 s
    assert np.max(np.abs(rows[:, 4] - 50.0)) < 0.5  # airspeed within 0.5 m/s
    assert np.max(np.abs(rows[:, 7])) < math.radians(2.0)  # wings level within 2 degrees
    assert plant.saturated_seconds == 0.0


def test_the_bank_loop_settles_as_documented():
    # docs/plants.md: a step of the bank command to 20 degrees reaches 90% within 2 s, overshoots by less than
    # 10%, and is within 0.03 rad of the command from 4 s on, the load factor held at 1 / cos(bank).
    plant = _plant()
    w = plant.mass * J.G
    step = 0.35
    rows = _fly(plant, lambda t, lam: np.array([0.0, w / math.cos(step), step]), 12.0)
    t, bank = rows[:, 0], rows[:, 7]
    assert t[np.argmax(bank >= 0.9 * step)] < 2.0
    assert bank.max() < 1.10 * step
    assert np.all(np.abs(bank[t >= 4.0] - step) < 0.03)
    assert np.all(np.abs(rows[t >= 4.0, 8] - 1.0 / math.cos(step)) < 0.05)
    # the turn's sense is eq. (6)'s: sigma > 0 turns psi (from east, counter-clockwise) up
    assert rows[-1, 6] > rows[int(4 * 50), 6] + 0.3


def test_a_short_flight_of_the_line_scenario(tmp_path):
    sc = hpfvva.load_scenario(LINE)
    sc.simulation.t_end = 30.0
    res = hpfvva.run(sc)
    run = res.runs[0]
    s = run.summary()
    assert s["plant"]["type"] == "jsbsim" and s["plant"]["aircraft"] == "c172p" and s["plant"]["rate"] == 50.0
    lo, hi = s["plant"]["load_factor_range"]
    assert 0.0 <= lo < 1.0 < hi < 2.5 and 0.1 < s["plant"]["max_bank"] < 1.0
    d = np.asarray(run.result.distance)
    assert d[0] > 150.0 and d[-1] < 20.0  # onto the line from 200 m off
    out = tmp_path / "o"
    res.write(out, plots=False)
    head = (out / "trajectory.csv").read_text().splitlines()[0].split(",")
    assert head[7:10] == ["F_T_cmd", "F_N_cmd", "sigma_cmd"] and "bank" in head and "throttle" in head
    assert json.loads((out / "summary.json").read_text())["plant"]["aircraft"] == "c172p"


@pytest.mark.parametrize("edit, where", [
    (('model = "fixed_wing"', 'model = "spherical"'), "[plant] type"),
    (("origin = { lat = 47.0, lon = 8.0, alt = 200.0 }", ""), "[world] origin"),
    (('aircraft = "c172p"', 'aircraft = "c172"'), "[plant] aircraft"),
    (("speed = 50.0", "speed = 95.0"), "[field] speed"),
])
def test_bad_jsbsim_input_is_one_line(cli, tmp_path, edit, where):
    path = tmp_path / "bad.toml"
    path.write_text(LINE.read_text().replace(*edit))
    r = cli("run", str(path), "-o", str(tmp_path / "o"))
    lines = [x for x in r.stderr.splitlines() if x.strip()]
    assert r.returncode == 2 and len(lines) == 1 and where in lines[0], r.stderr
    assert not (tmp_path / "o").exists()


def test_level_controls_hold_the_model_still():
    m = control.make_model("fixed_wing", {"mass": 853.0, "g": J.G, "v_min": 30.0})
    u = J.level_controls(m, np.array([50.0, 0.0, 0.3]))
    assert np.allclose(m.local_dynamics(np.array([50.0, 0.0, 0.3]), u), 0.0, atol=1e-12)
    assert u[1] == pytest.approx(853.0 * J.G) and u[0] == pytest.approx(0.0, abs=1e-9)


def test_fixed_wing_aero_takes_the_identified_drag_and_lift_and_trims_level():
    # eq. (7)-(8) at the field's speed: C_D q and C_L q are the sweep's drag and lift there (q with the ISA density
    # at the sweep's altitude); its level trim is F = 0 with T >= 0.
    t = J.identified("c172p")
    p = J.default_params(t, 50.0, model="fixed_wing_aero")
    q = 0.5 * J.isa_density(t["altitude"]) * 50.0 ** 2
    assert p["C_D"] * q == pytest.approx(J.trim_drag(t, 50.0)) and p["C_L"] * q == pytest.approx(J.trim_lift(t, 50.0))
    assert J.isa_density(0.0) == 1.225 and J.isa_density(1000.0) == pytest.approx(1.1117, abs=1e-4)
    m = control.make_model("fixed_wing_aero", {k: v for k, v in p.items() if k != "loiter_radius"})
    lam = np.array([50.0, 0.0, 0.0])
    u = J.level_controls(m, lam)
    assert np.allclose(m.local_dynamics(lam, u), 0.0, atol=1e-10) and u[0] >= 0 and abs(u[1]) < math.pi / 2


def test_the_same_scenario_gives_the_same_trajectory_to_the_last_digit(tmp_path):
    # contract v3, "Clarifications": an external plant's run is reproducible on the same machine
    outs = []
    for k in range(2):
        sc = hpfvva.load_scenario(LINE)
        sc.simulation.t_end = 10.0
        out = tmp_path / f"o{k}"
        hpfvva.run(sc).write(out, plots=False)
        outs.append((out / "trajectory.csv").read_bytes())
    assert outs[0] == outs[1] and len(outs[0]) > 1000


def test_jsbsim_flies_in_the_scenario_s_wind(tmp_path):
    # [wind] mean is written into JSBSim's atmosphere (NED, ft/s) at every step, and lambda is air-relative. The
    # start is JSBSim's trim in still air, the wind on from the first step (a step of the mean wind at t = 0: at 45
    # degrees to a 5 m/s wind the airspeed reads 46.6 at once). P' = G(lambda) + w: the ground velocity is the
    # air-relative one the plant reports plus the wind.
    text = LINE.read_text().replace("[simulation]", "[wind]\nmean = [0.0, 5.0, 0.0]\n\n[simulation]")
    text = text.replace("t_end = 90.0", "t_end = 10.0")
    path = tmp_path / "w.toml"
    path.write_text(text)
    windy = hpfvva.run(hpfvva.load_scenario(path)).runs[0]
    sc = hpfvva.load_scenario(LINE)
    sc.simulation.t_end = 10.0
    calm = hpfvva.run(sc).runs[0]
    assert np.max(np.abs(np.asarray(windy.position) - np.asarray(calm.position))) > 5.0
    v = np.asarray(windy.local_state)[:, 0]  # the airspeed, not the ground speed
    assert v[1] == pytest.approx(46.6, abs=0.3)
    t, p = np.asarray(windy.t), np.asarray(windy.position)
    ground = np.gradient(p, t, axis=0)[5:-5]
    g = np.array([windy.setup.model.global_velocity(x) for x in np.asarray(windy.local_state)])[5:-5]
    assert np.max(np.abs(ground - g - [0.0, 5.0, 0.0])) < 0.5
    t = J.identified("c172p")
    plant = J.JSBSimPlant("c172p", FRAME, np.array([0.0, 0.0, 300.0]), np.array([50.0, 0.0, 0.0]), 50.0,
                          params={"mass": t["mass"]}, wind=lambda p, s: np.array([0.0, 5.0, 0.0]), table=t)
    assert plant.fdm["atmosphere/wind-north-fps"] == pytest.approx(5.0 / J.FT)
    assert plant.fdm["atmosphere/wind-east-fps"] == pytest.approx(0.0, abs=1e-12)


def test_an_aircraft_folder_relative_to_the_scenario_flies(cli, tmp_path):
    # [plant] aircraft may be a folder holding <folder name>.xml (JSBSim's layout), relative to the scenario file:
    # it is swept when loaded (no shipped table) and flown. A folder without its xml is one line, exit 2.
    import shutil

    import jsbsim

    shutil.copytree(Path(jsbsim.get_default_root_dir()) / "aircraft" / "c172p", tmp_path / "planes" / "myplane")
    (tmp_path / "planes" / "myplane" / "c172p.xml").rename(tmp_path / "planes" / "myplane" / "myplane.xml")
    text = LINE.read_text().replace('aircraft = "c172p"', 'aircraft = "planes/myplane"').replace(
        "t_end = 90.0", "t_end = 2.0")
    path = tmp_path / "s.toml"
    path.write_text(text)
    r = cli("run", str(path), "-o", str(tmp_path / "o"), "--no-plots")
    assert r.returncode == 0, r.stderr
    plant = json.loads((tmp_path / "o" / "summary.json").read_text())["plant"]
    assert plant["type"] == "jsbsim" and plant["aircraft"] == "planes/myplane"
    (tmp_path / "planes" / "myplane" / "myplane.xml").unlink()
    r = cli("run", str(path), "-o", str(tmp_path / "o2"))
    lines = [x for x in r.stderr.splitlines() if x.strip()]
    assert r.returncode == 2 and len(lines) == 1 and "[plant] aircraft" in lines[0] and "myplane.xml" in lines[0]
