"""Issue 10's outcomes: the stall floor and the loiter of vehicles that cannot hover, the feed-forward's
removal of the steady lag on a curved field, and the pass-right tie-break of encounters."""

from __future__ import annotations

import hpfvva
import numpy as np
import pytest
from conftest import SCENARIOS
from hpfvva.simulation import tie_break
from hypothesis import given, settings
from hypothesis import strategies as st


def _loiter(feed_forward: bool) -> hpfvva.Run:
    sc = hpfvva.load_scenario(SCENARIOS / "fixed-wing-loiter.toml")
    sc.controller.feed_forward = feed_forward
    sc.controller.loiter_feed_forward = feed_forward  # off: no feed-forward anywhere, not even in the loiter
    return hpfvva.run(sc).runs[0]


def test_fixed_wing_loiters_at_its_goal_and_never_is_asked_below_stall():
    run = _loiter(True)
    s = run.summary()
    assert run.status == "converged"
    assert s["tracking"]["loiter_radius"] == pytest.approx(0.15)  # half of goal_tolerance 0.3
    assert s["tracking"]["stall_speed"] == pytest.approx(0.3)
    assert s["loiter_distance"] < 0.05  # to the circle
    assert s["final_distance"] == pytest.approx(0.15, abs=0.05)  # to the goal point (contract v3)
    goal = np.array([8.5, 3.0])
    rho = np.linalg.norm(run.position[:, :2] - goal, axis=1)
    t = run.t
    late = t > t[-1] - 10.0
    assert np.all(np.abs(rho[late] - 0.15) < 0.05)  # on the circle for the last 10 s, not only at the end
    assert s["arrival_time"] is not None and s["arrival_time"] < 15.0
    assert rho[np.searchsorted(t, s["arrival_time"])] <= 0.3 + 1e-3  # arrival: within tolerance of the point
    # the reference the controller received: at least v_min along the heading, at every row
    g = np.array([run.setup.model.global_velocity(lam) for lam in run.local_state])
    heading = g / np.linalg.norm(g, axis=1)[:, None]
    assert np.min(np.sum(heading * run.command_velocity, axis=1)) >= 0.3 - 1e-9


def test_without_feed_forward_the_tight_loiter_is_not_held_and_is_not_called_converged():
    # (test_outcomes_v3.py: the default loiter_feed_forward holds it untuned)
    run = _loiter(False)
    assert run.status != "converged"
    assert run.summary()["loiter_distance"] > 0.3


def test_feed_forward_removes_the_steady_lag_on_the_spiral():
    # The field's own integral curves grow `spacing` = 1 per turn; eq. (14) alone lags and grows ~4 per turn.
    growth = {}
    for ff in (False, True):
        sc = hpfvva.load_scenario(SCENARIOS / "paper/fig34-37-spiral-search.toml")
        sc.controller.feed_forward = ff
        sc.simulation.t_end = 40.0
        run = hpfvva.run(sc).runs[0]
        p = run.position[:, :2]
        late = run.t >= 20.0
        angle = np.unwrap(np.arctan2(p[:, 1], p[:, 0]))[late]
        growth[ff] = abs(np.polyfit(angle, np.hypot(p[:, 0], p[:, 1])[late], 1)[0]) * 2 * np.pi
        assert run.status == "converged"
        if ff:
            assert run.summary()["tracking"]["lag_deg_mean_second_half"] < 0.5
    assert growth[True] == pytest.approx(1.0, rel=0.05)
    assert growth[False] > 2.0


def test_exactly_head_on_the_avoider_passes_right_and_arrives():
    res = hpfvva.run(hpfvva.load_scenario(SCENARIOS / "paper/fig21-24-head-on.toml"))
    a = res.runs[0]
    assert a.status == "converged" and a.arrival_time is not None
    assert float(np.min(res.separation)) >= 1.5  # the radii sum
    # right of the line of flight (+x): y < 0 while passing b
    k = int(np.argmin(res.separation[:, 0]))
    assert a.position[k, 1] < -0.5


finite = st.floats(-50, 50, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(finite, finite, finite, finite, st.floats(0.01, 5), st.floats(0.01, 5))
def test_tie_break_sphere_contains_the_other_and_lies_to_the_left(x0, y0, x1, y1, r0, r1):
    own, other = np.array([x0, y0, 1.0]), np.array([x1, y1, 1.0])
    centre, radius = tie_break(own, other, r0, r1)
    assert np.linalg.norm(centre - other) + r1 <= radius + 1e-9  # contains the other's own sphere
    line = other[:2] - own[:2]
    if np.hypot(*line) > 1e-6:
        shift = centre[:2] - other[:2]
        assert line[0] * shift[1] - line[1] * shift[0] > 0  # to the left of own -> other
        assert abs(np.dot(shift, line)) < 1e-9 * (1 + np.hypot(*line)) * (1 + np.hypot(*shift))
