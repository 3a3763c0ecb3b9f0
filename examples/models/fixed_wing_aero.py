"""Eq. (6)-(8), the fixed wing with thrust, angle of attack and bank, written as a model file: the built-in
`fixed_wing_aero` again (`[vehicle] model = "examples/models/fixed_wing_aero.py:FixedWingAero"`)."""

import casadi as ca

INF = float("inf")


class FixedWingAero:
    """Fixed wing with thrust, angle of attack and bank, eq. (6)-(8): the built-in fixed_wing_aero as a file."""

    states = ["v", "gamma", "psi"]
    controls = ["T", "epsilon", "sigma"]
    params = {"mass": (1.0, 1e-300, INF), "g": 9.81, "C_D": 0.02, "C_L": 0.1, "rho": 1.0,
              "v_min": (0.3, 0.0, INF), "loiter_radius": (0.0, 0.0, INF)}
    speed = "v"
    can_rest = False

    def G(self, lam, p):
        v, gamma, psi = lam[0], lam[1], lam[2]
        return [v * ca.cos(gamma) * ca.cos(psi), v * ca.cos(gamma) * ca.sin(psi), v * ca.sin(gamma)]

    def F(self, lam, u, p):
        v, gamma = lam[0], lam[1]
        q = 0.5 * p["rho"] * v * v
        ft = u[0] * ca.cos(u[1]) - p["C_D"] * q  # eq. (7), (8)
        fn = u[0] * ca.sin(u[1]) + p["C_L"] * q
        m, g, sigma = p["mass"], p["g"], u[2]
        return [ft / m - g * ca.sin(gamma),
                fn * ca.cos(sigma) / (m * v) - g * ca.cos(gamma) / v,
                fn * ca.sin(sigma) / (m * v * ca.cos(gamma))]
