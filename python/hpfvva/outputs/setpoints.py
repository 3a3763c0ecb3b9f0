"""Contract v3, "Plants": OUT/setpoints.csv for multirotors, in PX4 offboard conventions.

hpfvva's world frame is ENU-like (x, y horizontal, z up) and the multirotor's body frame is FLU (z along the
thrust). PX4 takes NED positions and velocities and an attitude quaternion from the FRD body to NED, with the thrust
normalised to the vehicle's maximum:

    P_ned = T P,  T = [[0, 1, 0], [1, 0, 0], [0, 0, -1]]      (x_ned = y, y_ned = x, z_ned = -z)
    R_ned<-frd = T R_enu<-flu F,  F = diag(1, -1, -1)         (FRD to FLU)
    R_enu<-flu = Rz(yaw) Ry(pitch) Rx(roll)                   (the multirotor model's order)

so a level vehicle at yaw 0 (nose along +x) faces east: NED yaw 90 degrees, q = (cos 45, 0, 0, sin 45). thrust_norm
is the commanded thrust (units of m g) over the vehicle's largest (params.thrust_max, or the plant's own: RotorPy's
rotors at full speed), clipped to [0, 1]."""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

ENU_TO_NED = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
FRD_TO_FLU = np.diag([1.0, -1.0, -1.0])
HEADER = ["t", "x_ned", "y_ned", "z_ned", "vx_ned", "vy_ned", "vz_ned", "qw", "qx", "qy", "qz", "thrust_norm"]


def enu_flu_rotation(roll: np.ndarray, pitch: np.ndarray, yaw: np.ndarray) -> Rotation:
    return Rotation.from_euler("ZYX", np.column_stack([yaw, pitch, roll]))


def ned_frd_quaternions(roll: np.ndarray, pitch: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """N x 4 (w, x, y, z): the FRD body to NED rotation of each attitude, w >= 0."""
    r = enu_flu_rotation(roll, pitch, yaw).as_matrix()
    ned = np.einsum("ij,njk,kl->nil", ENU_TO_NED, r, FRD_TO_FLU)
    q = Rotation.from_matrix(ned).as_quat()  # x, y, z, w
    q = np.column_stack([q[:, 3], q[:, :3]])
    return np.where(q[:, :1] < 0, -q, q)


def setpoints(run: Any) -> np.ndarray:
    """The table of setpoints.csv for a multirotor run: its commands at each output row."""
    m = run.setup.model
    names = list(m.control_names)
    u = np.asarray(run.control)
    lam = np.asarray(run.rows)[:, 3:3 + len(m.state_names)]
    states = list(m.state_names)
    yaw = lam[:, states.index("yaw")] if "yaw" in states else np.full(len(u), yaw_held(run))
    q = ned_frd_quaternions(u[:, names.index("roll")], u[:, names.index("pitch")], yaw)
    p = np.asarray(run.position) @ ENU_TO_NED.T
    v = np.asarray(run.velocity) @ ENU_TO_NED.T
    thrust = np.clip(u[:, names.index("thrust")] / thrust_max(run), 0.0, 1.0)
    return np.column_stack([run.t, p, v, q, thrust])


def yaw_held(run: Any) -> float:
    y = run.setup.vehicle.vehicle.params.get("yaw", 0.0)
    return 0.0 if y == "control" else float(y)


def thrust_max(run: Any) -> float:
    """The vehicle's largest thrust in units of m g: the plant's own (RotorPy) or params.thrust_max."""
    plant = run.scenario.plant
    if plant.type == "rotorpy":
        from ..rotorpy_plant import max_thrust

        return max_thrust(plant.vehicle)
    return float(run.setup.model.default_bounds[1][0])
