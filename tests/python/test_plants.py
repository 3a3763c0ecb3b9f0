"""The seam between controller and plant (hpfvva.plants): the flight loop flies a plant stepped from outside at a
fixed rate without a change to the loop, and that sampled flight converges to the continuous one (the controller's
own model integrated by CVODE) as the command rate grows, at first order (a zero-order hold of u)."""

from __future__ import annotations

import hpfvva
import numpy as np
import pytest
from conftest import SCENARIOS
from hpfvva import simulation, translate
from hpfvva.plants import SampledController, SampledPlant
from scipy.integrate import solve_ivp


class ScipyPlant:
    """A plant nobody in hpfvva integrates: the two-stage model P' = G(lambda), lambda' = F(lambda, u) stepped by
    scipy's RK45 at tight tolerances over each command period, u held (what a simulator written by others does)."""

    def __init__(self, model, position, lam):
        self.model = model
        self.y = np.concatenate([np.asarray(position, dtype=float), np.asarray(lam, dtype=float)])
        self.n = len(lam)

    def measure(self):
        return self.y[:3].copy(), self.y[3:].copy()

    def step(self, u, dt):
        m = self.model

        def rhs(_t, y):
            return np.concatenate([m.global_velocity(y[3:]), m.local_dynamics(y[3:], u)])

        sol = solve_ivp(rhs, (0.0, dt), self.y, rtol=1e-10, atol=1e-12)
        self.y = sol.y[:, -1]


def _sampled_factory(rate):
    def make(setup, _obstacles):
        c = SampledController(setup.model, setup.reference, setup.controller, setup.u0)
        plant = ScipyPlant(setup.model, setup.vehicle.position, setup.lam0)
        s = setup.simulation
        return SampledPlant(plant, c, rate, s.t_end, s.output_dt, setup.reference, setup.model)

    return make


def _fly(sc, plant_factory=None):
    prepared = translate.prepare(sc)
    setups = [simulation._setup(prepared, pv) for pv in prepared.vehicles]
    return simulation.FlightLoop(prepared, setups, plant_factory).fly()


@pytest.fixture(scope="module")
def bounded():
    sc = hpfvva.load_scenario(SCENARIOS / "paper" / "fig30-33-spherical-bounded.toml")
    sc.simulation.t_end = 6.0
    sc.simulation.output_dt = 0.05
    sc.simulation.rtol = 1e-10
    sc.simulation.atol = 1e-12
    return sc


def test_a_sampled_plant_converges_to_the_continuous_flight_at_first_order(bounded):
    continuous = _fly(bounded).runs[0]
    errors = []
    for rate in (40.0, 80.0, 160.0):
        sampled = _fly(bounded, _sampled_factory(rate)).runs[0]
        assert sampled.t.shape == continuous.t.shape
        np.testing.assert_allclose(sampled.t, continuous.t, atol=1e-9)
        errors.append(float(np.max(np.abs(sampled.position - continuous.position))))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert errors[-1] < 0.02, errors
    assert np.all(orders > 0.8) and np.all(orders < 1.3), (errors, orders)


def test_the_barrier_holds_a_sampled_command_inside_its_bounds(bounded):
    run = _fly(bounded, _sampled_factory(50.0)).runs[0]
    u = run.control
    assert np.all(u <= 0.4 + 1e-12) and np.all(u >= -0.4 - 1e-12)
    assert np.any(np.isclose(np.abs(u), 0.4)), "the scenario rides its bounds: the barrier must have held one"


def test_the_loop_asks_nothing_of_a_plant_but_the_protocol(bounded):
    """Every vehicle's motion is its plant's: the loop reads the state only through it."""
    seen = []

    def make(setup, obstacles):
        plant = _sampled_factory(20.0)(setup, obstacles)
        seen.append(plant)
        return plant

    res = _fly(bounded, make)
    assert len(seen) == 1 and seen[0].ended
    assert res.runs[0].result is not None and res.runs[0].t[-1] == pytest.approx(bounded.simulation.t_end)
