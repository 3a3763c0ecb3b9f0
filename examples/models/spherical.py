"""Eq. (56) corrected (docs/paper.md, pitfalls 2-3), the spherical vehicle, written as a model file with the
redundant six-input actuation of eq. (57): the built-in `spherical` with its default B again
(`[vehicle] model = "examples/models/spherical.py:Spherical"`)."""

import casadi as ca

B = [[1, 0, 0, 1, 0, 0],  # eq. (57): rows v, theta, phi
     [0, 1, 1, 0, 1, 0],
     [0, 1, 0, 1, 0, 1]]


class Spherical:
    """Spherical vehicle, eq. (56) corrected, with eq. (57)'s actuation: the built-in spherical as a file."""

    states = ["v", "theta", "phi"]
    controls = ["u1", "u2", "u3", "u4", "u5", "u6"]
    params = {}
    speed = "v"  # it can rest (v = 0): the default turn_speed lifts eq. (10) there, as for the built-in

    def G(self, lam, p):
        v, theta, phi = lam[0], lam[1], lam[2]
        return [v * ca.cos(phi) * ca.sin(theta), v * ca.sin(phi) * ca.sin(theta), v * ca.cos(theta)]

    def F(self, lam, u, p):
        return [sum(B[r][c] * u[c] for c in range(6)) for r in range(3)]
