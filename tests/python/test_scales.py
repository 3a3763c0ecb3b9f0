"""[controller] u_scale and lambda_scale: eq. (14) and (10) with positive diagonal weights, K_u S^2 J_u^T (...) and
K_lambda L^2 J_lambda^T P_e. Checked against eq. (10) and (14) written here from the paper, and the exact Jacobian
against finite differences of the right-hand side with the weights on."""

from __future__ import annotations

import numpy as np
import pytest
from hpfvva._core import control

FIELD = control.LineField(np.array([0.0, 200.0, 330.0]), np.array([1.0, 0.0, 0.0]), 50.0, np.pi / 6, 0.01)


def _settings(u_scale=None, lambda_scale=None) -> control.ControllerSettings:
    c = control.ControllerSettings()
    c.k_u, c.k_lambda = 1.0, 0.5
    if u_scale is not None:
        c.u_scale = np.asarray(u_scale, dtype=float)
    if lambda_scale is not None:
        c.lambda_scale = np.asarray(lambda_scale, dtype=float)
    return c


def _by_hand(m, y: np.ndarray, c_u: np.ndarray, c_l: np.ndarray, k_u=1.0, k_l=0.5) -> np.ndarray:
    """Eq. (5), (10), (14) with the weights: P' = G, lambda' = F, u' = k_u S^2 J_u^T (k_l L^2 J_l^T (Pr - G) - F)."""
    p, lam, u = y[:3], y[3:6], y[6:9]
    g = np.asarray(m.global_velocity(lam))
    f = np.asarray(m.local_dynamics(lam, u))
    jl = np.asarray(m.state_jacobian(lam))
    ju = np.asarray(m.actuation_jacobian(lam, u))
    lam_r = k_l * c_l * (jl.T @ (np.asarray(FIELD.velocity(p)) - g))
    return np.concatenate([g, f, k_u * c_u * (ju.T @ (lam_r - f))])


def test_the_weights_are_eq10_and_eq14_with_diagonal_gains():
    m = control.make_model("fixed_wing", {"mass": 852.75, "g": 9.80665, "v_min": 30.0})
    rng = np.random.default_rng(4)
    s_u, s_l = np.array([853.0, 42650.0, 5.1]), np.array([1.0, 0.02, 0.02])
    for _ in range(10):
        y = np.array([*rng.normal(0, 100, 3), rng.uniform(40, 60), *rng.uniform(-0.2, 0.2, 2),
                      rng.normal(0, 200), rng.uniform(5000, 12000), rng.uniform(-0.4, 0.4)])
        plain = np.asarray(control.vva_rate(m, FIELD, _settings(), y))
        weighted = np.asarray(control.vva_rate(m, FIELD, _settings(s_u, s_l), y))
        assert np.allclose(plain, _by_hand(m, y, np.ones(3), np.ones(3)), rtol=1e-10, atol=1e-12)
        assert np.allclose(weighted, _by_hand(m, y, s_u ** 2, s_l ** 2), rtol=1e-10, atol=1e-12)
        u_only = np.asarray(control.vva_rate(m, FIELD, _settings(s_u), y))
        assert np.allclose(u_only[6:], s_u ** 2 * plain[6:], rtol=1e-12)  # u_scale only scales Q


def test_the_exact_jacobian_with_the_weights_against_finite_differences():
    m = control.make_model("fixed_wing", {"mass": 852.75, "g": 9.80665, "v_min": 30.0})
    c = _settings([853.0, 42650.0, 5.1], [1.0, 0.02, 0.02])
    y = np.array([100.0, 80.0, 310.0, 49.0, 0.03, 0.5, 20.0, 9000.0, -0.1])
    jac = np.asarray(control.vva_jacobian(m, FIELD, c, y))
    fd = np.zeros_like(jac)
    for j in range(len(y)):
        h = 1e-6 * max(1.0, abs(y[j]))
        a, b = y.copy(), y.copy()
        a[j] += h
        b[j] -= h
        ra, rb = np.asarray(control.vva_rate(m, FIELD, c, a)), np.asarray(control.vva_rate(m, FIELD, c, b))
        fd[:, j] = (ra - rb) / (2 * h)
    scale = np.maximum(np.abs(fd), 1e-6 * np.abs(fd).max(axis=1, keepdims=True))
    assert np.max(np.abs(jac - fd) / scale) < 1e-4


@pytest.mark.parametrize("key, value, why", [
    ("u_scale", [1.0, 0.0, 1.0], "positive"), ("lambda_scale", [1.0, -1.0, 1.0], "positive"),
    ("u_scale", [1.0, 1.0], "one entry per control"), ("lambda_scale", [np.inf, 1.0, 1.0], "positive")])
def test_a_bad_scale_is_refused(key, value, why):
    m = control.make_model("fixed_wing")
    c = control.ControllerSettings()
    setattr(c, key, np.asarray(value, dtype=float))
    with pytest.raises(ValueError, match=why):
        control.vva_rate(m, FIELD, c, np.array([0, 0, 0, 1.0, 0, 0, 0, 9.81, 0]))


def test_bad_scales_in_a_scenario_are_one_line(cli, tmp_path):
    from conftest import SCENARIOS

    text = (SCENARIOS / "paper" / "fig14-20-fixed-wing-line.toml").read_text()
    for table, line in (("u_scale.F_N", "u_scale = { F_N = -2.0 }"),
                        ("lambda_scale.psi", "lambda_scale = { psi = 0.0 }"),
                        ("u_scale.thrust", "u_scale = { thrust = 2.0 }")):
        path = tmp_path / "bad.toml"
        path.write_text(text.replace("[controller]", f"[controller]\n{line}"))
        r = cli("run", str(path), "-o", str(tmp_path / "o"))
        lines = [x for x in r.stderr.splitlines() if x.strip()]
        assert r.returncode == 2 and len(lines) == 1 and table in lines[0] and "[controller]" in lines[0], r.stderr
