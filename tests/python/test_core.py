"""The compiled core through its bindings, directly: submodules, enums, nested results, typed errors, the
Stepper against simulate(), vectorised calls against per-point calls."""

from __future__ import annotations

import numpy as np
import pytest
from hpfvva import _core
from hypothesis import given, settings
from hypothesis import strategies as st

geometry, planner, control = _core.geometry, _core.planner, _core.control


def _box_plan(**kw):
    st = planner.PlannerSettings()
    st.grid = geometry.Grid.from_box(2, [0, 0, 0], [4, 3, 0], 0.1)
    st.obstacles = [geometry.SphereShape(2, [2.0, 1.5, 0.0], 0.5)]
    st.start = [0.5, 1.5, 0.0]
    st.goal = [3.5, 1.5, 0.0]
    for k, v in kw.items():
        setattr(st, k, v)
    return st


def test_submodules_and_enums():
    assert {"geometry", "planner", "control"} <= set(dir(_core))
    r = planner.plan(_box_plan())
    assert r.status == planner.PlanStatus.reached and r.status.name == "reached"
    assert r.problem == planner.ProblemType.harmonic
    assert r.path.status == planner.PathStatus.reached
    assert r.directional.status == planner.DirectionalStatus.none
    # nested reports, consistent with the field they describe
    kind = r.field.kind()
    assert r.nodes.cells == kind.size
    assert r.nodes.goal_cells == int(np.sum(kind == int(planner.NodeKind.goal)))
    assert r.solver.levels >= 1 and r.timings.solve >= r.timings.factor
    assert "harmonic reached" in repr(r) and "HarmonicField 41 x 31" in repr(r.field)


def test_setting_errors_name_the_setting():
    with pytest.raises(_core.SettingError) as e:
        planner.plan(_box_plan(goal=[2.0, 1.5, 0.0]))
    assert isinstance(e.value, ValueError) and e.value.setting == "goal" and "inside an obstacle" in str(e.value)
    with pytest.raises(_core.SettingError) as e:
        geometry.Grid.from_box(2, [0, 0, 0], [1, 1, 0], 0.3)
    assert e.value.setting == "spacing"
    region = planner.DirectionalRegion(geometry.BoxShape(2, [1.0, 0, 0], [1.5, 3, 0]), [1.0, 0, 0])
    with pytest.raises(_core.SettingError) as e:  # 1e-300 would underflow the conductances (issue 9)
        planner.plan(_box_plan(regions=[region], sigma_backward=1e-300))
    assert e.value.setting == "sigma_backward"
    with pytest.raises(_core.SettingError) as e:
        control.make_model("spherical", {"mass": 1.0}, np.zeros((0, 0)))
    assert e.value.setting == "params.mass"


def test_directional_problem_type_and_report():
    region = planner.DirectionalRegion(geometry.BoxShape(2, [1.0, 0, 0], [1.5, 3, 0]), [1.0, 0, 0])
    r = planner.plan(_box_plan(regions=[region]))
    assert r.problem == planner.ProblemType.directional
    assert r.directional.nodes > 0 and r.directional.status != planner.DirectionalStatus.none


def _spherical_run_args():
    model = control.make_model("spherical", {}, np.zeros((0, 0)))
    field = control.AttractorField([2.0, 2.0, 2.0], 1.0, 1.0)
    cs = control.ControllerSettings()
    cs.k_u, cs.k_lambda = 2.0, 2.0
    cs.u_min, cs.u_max = np.full(6, -0.4), np.full(6, 0.4)
    ss = control.SimulationSettings()
    ss.t_end, ss.output_dt = 12.0, 0.05
    lam = np.array([0.1, np.pi / 2, np.pi / 2])
    return model, field, cs, ss, lam


def test_stepper_advanced_in_pieces_equals_simulate():
    model, field, cs, ss, lam = _spherical_run_args()
    whole = control.simulate(model, field, [], [0, 0, 0], lam, np.zeros(6), cs, ss)
    st = control.Stepper(model, field, [], [0, 0, 0], lam, np.zeros(6), cs, ss)
    for t in (0.7, 3.0, 3.0, 9.25):
        assert st.advance(t)
        assert st.time == pytest.approx(t)
    assert not st.advance(100.0) and st.ended
    piece = st.result()
    assert piece.t == whole.t
    # stops at output-grid-free times cost the interpolation nothing but change CVODE's steps slightly
    np.testing.assert_allclose(piece.rows, whole.rows, rtol=0, atol=1e-5)
    assert piece.end == control.SimulationEnd.completed
    assert piece.barrier.gain == pytest.approx(control.BARRIER_GAIN_MARGIN * piece.barrier.max_abs_q_bounded)
    assert np.all(np.abs(piece.rows[:, 6:12]) <= 0.4)


def test_stepper_set_field_is_a_fresh_start_from_the_current_state():
    model, field, cs, ss, lam = _spherical_run_args()
    st = control.Stepper(model, field, [], [0, 0, 0], lam, np.zeros(6), cs, ss)
    st.advance(4.0)
    y = np.asarray(st.state)
    other = control.AttractorField([-1.0, 2.0, 2.0], 1.0, 1.0)
    st.set_field(other)
    st.advance(12.0)
    r = st.result()
    assert r.integrator.reinits >= 1
    ss2 = control.SimulationSettings()
    ss2.t_end, ss2.output_dt = 8.0, 0.05
    fresh = control.simulate(model, other, [], y[:3], y[3:6], y[6:], cs, ss2)
    # the row at t = 4 was recorded before the switch (its P_r_dot is the old field's); the rest follow the new one
    after = np.asarray(r.t) > 4.0 + 1e-9
    np.testing.assert_allclose(np.asarray(r.t)[after] - 4.0, fresh.t[1:], atol=1e-9)
    np.testing.assert_allclose(r.rows[after], fresh.rows[1:], rtol=0, atol=1e-6)


def test_vectorised_field_calls_match_point_calls():
    rng = np.random.default_rng(3)
    pts = rng.uniform(-1, 3, size=(50, 3))
    for f in (control.AttractorField([2.0, 2.0, 2.0], 1.0, 1.0),
              control.LineField([0, 2, 2.0], [1, 0, 0.0], 1.0, np.pi / 3, 1.0),
              control.SpiralField(0.0, 0.0, 2.0, 1.0, 1.0, 1.0)):
        np.testing.assert_array_equal(f.velocities(pts), np.array([f.velocity(p) for p in pts]))
        np.testing.assert_array_equal(f.distances(pts), np.array([f.distance(p) for p in pts]))


def test_defaults_live_in_the_structs():
    c, s, p = control.ControllerSettings(), control.SimulationSettings(), planner.PlannerSettings()
    assert (c.k_u, c.k_lambda, s.t_end, s.output_dt, s.rtol, s.atol) == (1.0, 1.0, 30.0, 0.01, 1e-6, 1e-9)
    assert (p.sigma_forward, p.sigma_backward, p.formulation) == (1.0, 0.01, planner.Formulation.scaled)
    assert geometry.XFLOAT_SHIFT == 256


def _numpy_polyline_distances(points, path):
    """The reference: projection on every segment, clamped, in numpy (the Python layer's former code)."""
    a, b = path[:-1], path[1:]
    ab = b - a
    L2 = np.maximum(np.sum(ab * ab, axis=1), 1e-300)
    t = np.clip(np.sum((points[:, None, :] - a[None]) * ab[None], axis=2) / L2[None], 0.0, 1.0)
    return np.linalg.norm(points[:, None, :] - (a[None] + t[..., None] * ab[None]), axis=2).min(axis=1)


@pytest.mark.parametrize("dims", [2, 3])
def test_polyline_distances_match_numpy(dims):
    rng = np.random.default_rng(dims)
    path = np.cumsum(rng.normal(size=(40, dims)), axis=0)
    path[7] = path[6]  # a zero-length segment
    pts = rng.uniform(path.min(0) - 1, path.max(0) + 1, size=(300, dims))
    ours = planner.polyline_distances(pts, path)
    np.testing.assert_allclose(ours, _numpy_polyline_distances(pts, path), rtol=1e-12, atol=1e-12)
    assert np.all(planner.polyline_distances(path, path) < 1e-12)  # the path's own points lie on it


@settings(max_examples=200, deadline=None)
@given(v=st.floats(-3.0, 3.0), theta=st.floats(0.1, 3.04), phi=st.floats(-3.1, 3.1), turn=st.floats(0.0, 2.0),
       k_u=st.floats(0.1, 5.0), k_lambda=st.floats(0.1, 5.0),
       ref=st.lists(st.floats(-2.0, 2.0), min_size=3, max_size=3),
       u=st.lists(st.floats(-1.0, 1.0), min_size=6, max_size=6))
def test_turn_speed_lifts_the_angle_columns_of_eq10(v, theta, phi, turn, k_u, k_lambda, ref, u):
    _lifted_eq10(v, theta, phi, turn, k_u, k_lambda, ref, u)


@settings(max_examples=200, deadline=None)
@given(v=st.floats(-2.0, 2.0), theta=st.floats(0.1, 3.04), phi=st.floats(-3.1, 3.1), turn=st.floats(0.01, 2.0),
       d=st.floats(1e-4, 3.0), speed=st.floats(0.2, 2.0), slow=st.floats(0.1, 2.0),
       u=st.lists(st.floats(-1.0, 1.0), min_size=6, max_size=6))
def test_near_a_goal_the_lift_grows_with_the_inverse_ramp(v, theta, phi, turn, d, speed, slow, u):
    # On the attractor's ramp, P_r_dot = speed min(1, d / slow) (target - P) / d: rho = min(1, d / slow), and the
    # angle columns are taken at sqrt(v^2 + (turn_speed / rho)^2), so that at rest the heading turns at
    # K_lambda turn_speed speed sin(angle) however close the target is.
    model = control.make_model("spherical", {}, np.zeros((0, 0)))
    c = control.ControllerSettings()
    c.k_u, c.k_lambda, c.turn_speed = 1.3, 0.7, turn
    target = np.array([d, 0.0, 0.0])
    field = control.AttractorField(target, speed, slow)
    lam, u = np.array([v, theta, phi]), np.array(u)
    rho = min(1.0, d / slow)
    ref = speed * rho * target / d
    h = np.array([np.cos(phi) * np.sin(theta), np.sin(phi) * np.sin(theta), np.cos(theta)])
    dh_theta = np.array([np.cos(phi) * np.cos(theta), np.sin(phi) * np.cos(theta), -np.sin(theta)])
    dh_phi = np.array([-np.sin(phi) * np.sin(theta), np.cos(phi) * np.sin(theta), 0.0])
    s = lifted(v, turn, rho, float(np.linalg.norm(ref)))
    lam_r = c.k_lambda * np.column_stack([h, s * dh_theta, s * dh_phi]).T @ (ref - v * h)
    b = model.actuation_jacobian(lam, u)
    expected = c.k_u * b.T @ (lam_r - b @ u)
    q = control.attractor_rate(model, field, c, np.zeros(3), lam, u)
    assert np.allclose(q, expected, rtol=1e-10, atol=1e-10)
    # at rest, the lifted columns times |P_r_dot|: turn_speed x speed, however close the target is
    assert lifted(0.0, turn, rho, float(np.linalg.norm(ref))) * np.linalg.norm(ref) == pytest.approx(turn * speed)
    # at the reference's speed or faster, the paper's columns
    assert lifted(1.5 * np.linalg.norm(ref), turn, rho, float(np.linalg.norm(ref))) == 1.5 * np.linalg.norm(ref)


def lifted(v: float, turn: float, rho: float, p: float) -> float:
    """docs/controller.md, "Turning from rest": sqrt(v^2 + (turn / rho)^2 f), f = (1 - (v / p)^2)^2 below p, else 0."""
    f = (1 - (v / p) ** 2) ** 2 if p > 0 and abs(v) < p else (1.0 if p == 0 and v == 0 else 0.0)
    return float(np.sqrt(v * v + (turn / rho) ** 2 * f))


def _lifted_eq10(v, theta, phi, turn, k_u, k_lambda, ref, u):
    # [controller] turn_speed against eq. (10) written out by hand for the spherical model (G = v h(theta, phi)):
    # lambda_r_dot = K_lambda [h, s dh/dtheta, s dh/dphi]^T (P_r_dot - G), s = sqrt(v^2 + turn_speed^2), and
    # Q = K_u B^T (lambda_r_dot - B u) (eq. 14). turn_speed = 0 is eq. (10) as printed (s = v).
    model = control.make_model("spherical", {}, np.zeros((0, 0)))
    c = control.ControllerSettings()
    c.k_u, c.k_lambda, c.turn_speed = k_u, k_lambda, turn
    lam, u = np.array([v, theta, phi]), np.array(u)
    h = np.array([np.cos(phi) * np.sin(theta), np.sin(phi) * np.sin(theta), np.cos(theta)])
    dh_theta = np.array([np.cos(phi) * np.cos(theta), np.sin(phi) * np.cos(theta), -np.sin(theta)])
    dh_phi = np.array([-np.sin(phi) * np.sin(theta), np.cos(phi) * np.sin(theta), 0.0])
    s = lifted(v, turn, 1.0, float(np.linalg.norm(ref))) if turn > 0 else v
    lam_r = k_lambda * np.column_stack([h, s * dh_theta, s * dh_phi]).T @ (np.array(ref) - v * h)
    b = model.actuation_jacobian(lam, u)
    expected = k_u * b.T @ (lam_r - b @ u)
    q = control.attractor_rate(model, control.UniformField(np.array(ref)), c, np.zeros(3), lam, u)
    assert np.allclose(q, expected, rtol=1e-12, atol=1e-12)
