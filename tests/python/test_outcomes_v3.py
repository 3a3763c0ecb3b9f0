"""Contract v3, "Outcomes, round three": a held bound released at every restart of the integrator, the world's box
and a speed ceiling that end a run where they are crossed, collisions that end runs (with obstacles, named; between
vehicles, held there and out of the others' avoidance), distances to the target, the field's reference apart from
the stall-floor command, and the time flown backwards."""

from __future__ import annotations

import json

import hpfvva
import numpy as np
import pytest
from conftest import SCENARIOS
from hpfvva.scenario.load import parse_scenario

SPIRAL_NOISE = SCENARIOS / "paper/fig38-42-spiral-noise.toml"


@pytest.mark.parametrize("seed", [71, 42, 5])
def test_held_bounds_are_released_when_q_turns_inward_at_a_noise_step(seed):
    # Seed 71 on main 03f57e9: u1 and u4 latched at +0.4 from t = 0.18 to 60 while Q pointed inward on 2,963 of
    # 2,992 rows; the vehicle ran to speed 48 and ended below the ground, a timeout.
    sc = hpfvva.load_scenario(SPIRAL_NOISE)
    sc.simulation.noise.seed = seed
    run = hpfvva.run(sc).runs[0]
    b = run.summary()["barrier"]
    assert b["held_inward_seconds"] == 0.0
    assert b["switches"] >= 2 and b["switches"] % 1 == 0
    assert run.status == "converged", run.message
    assert run.speed.max() < 1.5  # the reference is 1
    assert b["max_abs_Q"] < 10.0
    assert "chosen after the run" in b["gain_rule"] and b["eq45_condition_held"]


def test_a_given_barrier_gain_is_said_to_be_given():
    sc = hpfvva.load_scenario(SPIRAL_NOISE)
    sc.controller.barrier_gain = 2.0
    b = hpfvva.run(sc).summary()["barrier"]
    assert b["gain_rule"].startswith("given") and b["barrier_gain"] == 2.0
    assert b["eq45_condition_held"] == (2.0 >= b["max_abs_Q"])


BOX = """
[world]
dims = 2
lower = [0.0, 0.0]
upper = [10.0, 6.0]
resolution = 0.5
{obstacles}

[field]
type = "line"
point = [0.0, 3.0, 1.0]
direction = [1.0, 0.0, 0.0]
speed = 1.0

[vehicle]
model = "spherical"
position = [1.0, 3.0, 1.0]
state = {{ v = 1.0, theta = 1.5707963267948966, phi = 0.0 }}

[controller]
k_u = 4.0
k_lambda = 4.0

[simulation]
t_end = 20.0
output_dt = 0.01
{simulation}
"""


def _flown(tmp_path, obstacles="", simulation="", v=None):
    path = tmp_path / "s.toml"
    path.write_text(BOX.format(obstacles=obstacles, simulation=simulation))
    sc = hpfvva.load_scenario(path)
    if v is not None:
        sc.vehicle.state = {**sc.vehicle.state, "v": v}
    return hpfvva.run(sc)


def test_a_vehicle_that_leaves_the_world_ends_there(tmp_path):
    res = _flown(tmp_path)
    run = res.runs[0]
    s = res.summary()
    assert s["status"] == "left_world" and s["arrival_time"] is None
    assert "left the world's box (x > 10)" in s["message"]
    assert run.position[-1, 0] == pytest.approx(10.0, abs=1e-6)  # ended where it crossed, located by CVODE
    assert np.all(run.position[:, 0] <= 10.0 + 1e-6)
    assert s["t_final"] == pytest.approx(9.0, abs=0.05) and s["t_final"] < 20.0


def test_a_vehicle_faster_than_the_speed_ceiling_diverges(tmp_path):
    res = _flown(tmp_path, simulation="max_speed_factor = 0.5", v=0.1)  # accelerates towards the reference's 1
    s = res.summary()
    assert s["status"] == "diverged"
    assert "speed above 0.5" in s["message"] and s["arrival_time"] is None
    assert s["final_speed"] == pytest.approx(0.5, rel=1e-4)
    assert 0.0 < s["t_final"] < 5.0


def test_a_start_above_the_speed_ceiling_diverges_at_once(tmp_path):
    s = _flown(tmp_path, simulation="max_speed_factor = 0.5").summary()
    assert s["status"] == "diverged" and s["t_final"] == 0.0 and "speed above 0.5" in s["message"]


def test_bad_max_speed_factor_is_one_line(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(BOX.format(obstacles="", simulation="max_speed_factor = -1.0"))
    with pytest.raises(hpfvva.ScenarioError, match=r"\[simulation\] max_speed_factor: must be positive"):
        hpfvva.load_scenario(path)


def test_entering_an_obstacle_names_it(tmp_path):
    obstacles = """
[[world.obstacles]]
shape = "box"
min = [2.0, 0.0]
max = [3.0, 1.0]
[[world.obstacles]]
shape = "sphere"
center = [6.0, 3.0]
radius = 0.5
"""
    res = _flown(tmp_path, obstacles=obstacles)
    s = res.summary()
    assert s["status"] == "collided" and s["arrival_time"] is None
    assert "entered [[world.obstacles]] 1 (sphere)" in s["message"]
    assert res.runs[0].position[-1, 0] == pytest.approx(5.5, abs=1e-6)


HEAD_ON = """
[world]
dims = 2
lower = [-5.0, -12.0]
upper = [5.0, 12.0]
resolution = 0.5

[[vehicles]]
name = "a"
model = "fixed_wing"
position = [0.0, -8.0, 2.0]
state = { v = 1.0, gamma = 0.0, psi = 1.5707963267948966 }
control = { F_T = 0.0, F_N = 9.81, sigma = 0.0 }
[vehicles.field]
type = "line"
point = [0.0, 0.0, 2.0]
direction = [0.0, 1.0, 0.0]
[vehicles.controller]
k_u = 5.0
k_lambda = 2.0

[[vehicles]]
name = "b"
model = "fixed_wing"
position = [0.0, 8.0, 2.0]
state = { v = 1.0, gamma = 0.0, psi = -1.5707963267948966 }
control = { F_T = 0.0, F_N = 9.81, sigma = 0.0 }
[vehicles.field]
type = "line"
point = [0.0, 0.0, 2.0]
direction = [0.0, -1.0, 0.0]
[vehicles.controller]
k_u = 5.0
k_lambda = 2.0

[simulation]
t_end = 10.0
output_dt = 0.01
"""


def test_vehicles_that_collide_stop_there(tmp_path):
    # On main 03f57e9 both were `collided` at t = 4.26, then flew through each other (separation 2.7e-13 at
    # t = 5), and `a` was given an arrival_time.
    path = tmp_path / "h.toml"
    path.write_text(HEAD_ON)
    res = hpfvva.run(hpfvva.load_scenario(path))
    s = res.summary()
    for name in ("a", "b"):
        v = s["vehicles"][name]
        assert v["status"] == "collided" and v["arrival_time"] is None
        assert "collided with" in v["message"]
    assert s["status"] == "collided" and s["arrival_time"] is None
    sep = res.separation[:, 0]
    k = int(np.argmax(sep < 1.0))
    assert sep[k] < 1.0 <= sep[k - 1]  # the first row below the radii sum
    assert np.all(sep[k:] == sep[k])  # held where they collided: they do not fly through each other
    a, b = res.runs
    assert a.t[-1] == pytest.approx(b.t[-1]) and a.t[-1] == pytest.approx(res.t[k], abs=1e-9)


def test_fixed_wing_distances_are_to_the_goal_and_to_the_circle(tmp_path):
    sc = hpfvva.load_scenario(SCENARIOS / "fixed-wing-loiter.toml")
    sc.simulation.stop_on_arrival = True
    run = hpfvva.run(sc).runs[0]
    s = run.summary()
    goal = np.array([8.5, 3.0])
    assert s["final_distance"] == pytest.approx(float(np.linalg.norm(run.position[-1, :2] - goal)), abs=1e-9)
    assert s["loiter_distance"] is not None
    out = tmp_path / "o"
    hpfvva.run(sc).write(out, plots=False)
    head = (out / "trajectory.csv").read_text().splitlines()[0].split(",")
    assert head[-3:] == ["vx_cmd", "vy_cmd", "vz_cmd"] and "vx_ref" in head
    assert json.loads((out / "summary.json").read_text())["final_distance"] == pytest.approx(s["final_distance"])


@pytest.mark.parametrize("loiter_ff, status", [(None, "converged"), (False, "timeout")])
def test_an_untuned_fixed_wing_holds_its_loiter(loiter_ff, status):
    # Contract v3, loiter: the default loiter is held with the gains the vehicle flies. On main bd5ba59, without
    # `feed_forward`, the vehicle wandered about the goal (0.342 from its circle at t = 40, timeout); the loiter
    # now turns the feed-forward on within itself. `loiter_feed_forward = false` gives the old behaviour back, so
    # this test can fail.
    sc = hpfvva.load_scenario(SCENARIOS / "fixed-wing-loiter.toml")
    sc.controller.feed_forward = None
    sc.controller.loiter_feed_forward = loiter_ff
    s = hpfvva.run(sc).runs[0].summary()
    assert s["status"] == status, s["message"]
    if status == "converged":
        assert s["loiter_distance"] < 0.01
    else:
        assert s["loiter_distance"] > 0.1


HEAD_ON_Y = """
[world]
dims = 2
lower = [-5.0, -5.0]
upper = [5.0, 15.0]
resolution = 0.1

[[vehicles]]
name = "a"
model = "fixed_wing"
position = [0.0, 0.0, 2.0]
state = { v = 1.0, gamma = 0.0, psi = 1.5707963267948966 }
control = { F_T = 0.0, F_N = 9.81, sigma = 0.0 }
radius = 0.5
avoid = true
replan_rate = 5.0
[vehicles.field]
type = "harmonic"
goal = [0.0, 12.0]
goal_radius = 0.3
speed = 1.0
slow_radius = 1.0
[vehicles.controller]
k_u = 5.0
k_lambda = 2.0

[[vehicles]]
name = "b"
model = "fixed_wing"
position = [0.0, 10.0, 2.0]
state = { v = 1.0, gamma = 0.0, psi = -1.5707963267948966 }
control = { F_T = 0.0, F_N = 9.81, sigma = 0.0 }
radius = 1.0
avoid = false
[vehicles.field]
type = "line"
point = [0.0, 0.0, 2.0]
direction = [0.0, -1.0, 0.0]
speed = 1.0

[simulation]
t_end = 22.0
output_dt = 0.05
goal_tolerance = 0.3
"""


def test_head_on_fixed_wing_that_arrives_stays(tmp_path):
    # Issue 27: `a` arrived at t = 13.9 and then ended 0.80 from its goal at t = 40, timeout (untuned, without
    # feed_forward). b flies on out of the world (its own status), a stays on its circle.
    path = tmp_path / "y.toml"
    path.write_text(HEAD_ON_Y)
    s = hpfvva.run(hpfvva.load_scenario(path)).summary()
    a = s["vehicles"]["a"]
    assert a["status"] == "converged", a["message"]
    assert a["loiter_distance"] < 0.01 and a["arrival_time"] < 15.0
    assert s["min_separation"] > 1.5
    assert s["vehicles"]["b"]["status"] == "left_world"


def test_reference_columns_are_the_field_and_the_command_is_floored():
    sc = hpfvva.load_scenario(SCENARIOS / "fixed-wing-loiter.toml")
    run = hpfvva.run(sc).runs[0]
    ref = run.reference_velocity
    expected = np.asarray(run.setup.reference.velocities(np.ascontiguousarray(run.position)))
    np.testing.assert_allclose(ref, expected, atol=1e-12)
    g = run.velocity
    heading = g / np.linalg.norm(g, axis=1)[:, None]
    assert np.min(np.sum(heading * run.command_velocity, axis=1)) >= 0.3 - 1e-9  # the stall floor
    assert np.any(np.sum(heading * ref, axis=1) < 0.3 - 1e-3)  # which the field alone does not hold


def test_reverse_seconds_is_the_time_at_negative_speed():
    sc = hpfvva.load_scenario(SCENARIOS / "paper/fig25-29-spherical-target.toml")
    run = hpfvva.run(sc).runs[0]
    v = run.local_state[:, run.setup.model.speed_index]
    rev = run.summary()["reverse_seconds"]
    assert rev == pytest.approx(float(np.sum(np.diff(run.t)[v[:-1] < 0])))
    assert rev > 0.0  # this start (opposite the target) is flown backwards for a while


def test_status_order_puts_the_new_ends_first():
    from hpfvva.outputs.summary import _STATUS_ORDER

    assert _STATUS_ORDER[:4] == ("failed", "diverged", "left_world", "collided")


def test_sampled_plant_leaves_the_world_on_its_measured_position(tmp_path):
    from test_plants import ScipyPlant

    path = tmp_path / "s.toml"
    path.write_text(BOX.format(obstacles="", simulation=""))
    sc = hpfvva.load_scenario(path)
    from hpfvva import plants, simulation, translate

    prepared = translate.prepare(sc)
    setups = [simulation._setup(prepared, pv) for pv in prepared.vehicles]

    def make(setup, obstacles):
        c = plants.SampledController(setup.model, setup.reference, setup.controller, setup.u0)
        s = setup.simulation
        plant = ScipyPlant(setup.model, setup.vehicle.position, setup.lam0)
        return plants.SampledPlant(plant, c, 100.0, s.t_end, s.output_dt, setup.reference, setup.model, limits=s)

    res = simulation.FlightLoop(prepared, setups, make).fly()
    s = res.summary()
    assert s["status"] == "left_world" and "x > 10" in s["message"]
    assert 10.0 <= res.runs[0].position[-1, 0] < 10.05


def test_parse_keeps_the_default_max_speed_factor():
    raw = {"field": {"type": "attractor", "target": [1.0, 0.0, 0.0]},
           "vehicle": {"model": "spherical", "position": [0.0, 0.0, 0.0]}}
    sc = parse_scenario(raw, __import__("pathlib").Path("s.toml"))
    assert sc.simulation.max_speed_factor == 5.0
