"""A car-like ground robot: the kinematic bicycle model referenced at the rear axle (R. Rajamani, "Vehicle Dynamics
and Control", Springer 2006, section 2.2; J. Kong, M. Pfeiffer, G. Schildbach, F. Borrelli, "Kinematic and dynamic
vehicle models for autonomous driving control design", IEEE Intelligent Vehicles Symposium 2015, eq. (1) with the
reference point at the rear axle, l_r = 0):

    x' = v cos(psi), y' = v sin(psi), z' = 0;   v' = a,   psi' = v tan(delta) / L

lambda = (v, psi), u = (a, delta): the acceleration and the front wheels' steering angle; L the wheelbase. It
cannot turn at rest (dpsi'/ddelta = v / (L cos^2 delta) vanishes at v = 0), and reverses with v < 0.
`[vehicle] model = "examples/models/car.py:Car"`."""

import casadi as ca


class Car:
    """Car-like ground robot: the kinematic bicycle at the rear axle (Rajamani 2006; Kong et al. 2015)."""

    states = ["v", "psi"]
    controls = ["a", "delta"]
    params = {"wheelbase": (0.3, 1e-6, float("inf")), "v_min": (0.0, 0.0, float("inf")),
              "loiter_radius": (0.0, 0.0, float("inf"))}
    speed = "v"  # it can rest: the default turn_speed turns the heading of eq. (10) towards the field at v = 0

    def G(self, lam, p):
        v, psi = lam[0], lam[1]
        return [v * ca.cos(psi), v * ca.sin(psi), 0]

    def F(self, lam, u, p):
        v = lam[0]
        return [u[0], v * ca.tan(u[1]) / p["wheelbase"]]
