"""Eq. (6), the point-mass fixed wing, written as a model file (contract v3, "Models a user writes"): the built-in
`fixed_wing` again, for `[vehicle] model = "examples/models/fixed_wing.py:FixedWing"`. tests/python/test_user_models.py
flies the bundled fixed-wing scenarios with it and with the built-in, to the same trajectory."""

import casadi as ca


class FixedWing:
    """Point-mass fixed-wing aircraft, eq. (6): the built-in fixed_wing as a model file."""

    states = ["v", "gamma", "psi"]
    controls = ["F_T", "F_N", "sigma"]
    # the built-in's parameters and defaults (hpfvva models)
    params = {"mass": (1.0, 1e-300, float("inf")), "g": 9.81, "v_min": (0.3, 0.0, float("inf")),
              "loiter_radius": (0.0, 0.0, float("inf"))}
    speed = "v"
    can_rest = False  # |gamma| < pi/2 and v > 0: a fixed wing never rests

    def G(self, lam, p):
        v, gamma, psi = lam[0], lam[1], lam[2]
        return [v * ca.cos(gamma) * ca.cos(psi), v * ca.cos(gamma) * ca.sin(psi), v * ca.sin(gamma)]

    def F(self, lam, u, p):
        v, gamma = lam[0], lam[1]
        ft, fn, sigma = u[0], u[1], u[2]
        m, g = p["mass"], p["g"]
        return [ft / m - g * ca.sin(gamma),
                fn * ca.cos(sigma) / (m * v) - g * ca.cos(gamma) / v,
                fn * ca.sin(sigma) / (m * v * ca.cos(gamma))]
