"""Contract v3, "Plants": RotorPy's quadrotor (PyPI `rotorpy`, University of Pennsylvania) as a plant stepped from
outside. Nothing of RotorPy is written again here: its `Multirotor` with its own parameter sets (`crazyflie`,
`hummingbird`), its aerodynamics (`aero`), its motor dynamics and attitude controller, driven through its
`cmd_ctatt` abstraction (collective thrust in newtons and an attitude quaternion). The multirotor model's command
u = (thrust in units of m g, roll, pitch[, yaw_rate]) becomes that command with RotorPy's own mass; the wind of
`[wind]` is written into RotorPy's state before each step (it uses it as the air the body moves in).

The plant is an hpfvva.plants.ExternalPlant: measure() -> (P, lambda), step(u, dt). lambda is the velocity (and the
yaw, read from RotorPy's quaternion, when yaw is a control)."""

from __future__ import annotations

import importlib
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

G = 9.81


def rotorpy_params(vehicle: str) -> dict:
    """RotorPy's own parameter set by name (`crazyflie`, `hummingbird`)."""
    mod = importlib.import_module(f"rotorpy.vehicles.{vehicle}_params")
    return dict(mod.quad_params)


def max_thrust(vehicle: str) -> float:
    """The largest thrust of RotorPy's vehicle in units of m g: every rotor at its top speed."""
    p = rotorpy_params(vehicle)
    return float(p["num_rotors"] * p["k_eta"] * p["rotor_speed_max"] ** 2 / (p["mass"] * G))


def attitude_bandwidth(vehicle: str) -> float:
    """rad/s: the natural frequency sqrt(kp_att) of RotorPy's attitude loop for cmd_ctatt (its own gains, per unit
    inertia)."""
    return float(np.sqrt(rotorpy_params(vehicle).get("kp_att", 3000.0)))


class RotorPyPlant:
    """One RotorPy multirotor. `wind(p, t)` gives the air at P (world frame) or None for still air."""

    def __init__(self, vehicle: str, aero: bool, position: np.ndarray, velocity: np.ndarray, yaw: float,
                 yaw_control: bool, wind: Any = None):
        from rotorpy.vehicles.multirotor import Multirotor

        self.params = rotorpy_params(vehicle)
        self.mass = float(self.params["mass"])
        self.yaw_control = yaw_control
        self.yaw = float(yaw)
        self.wind = wind
        self.t = 0.0
        hover = np.sqrt(self.mass * G / (self.params["num_rotors"] * self.params["k_eta"]))
        q0 = Rotation.from_euler("ZYX", [self.yaw, 0.0, 0.0]).as_quat()  # [x, y, z, w], RotorPy's order
        self.state = {"x": np.array(position, dtype=float), "v": np.array(velocity, dtype=float), "q": q0,
                      "w": np.zeros(3), "wind": np.zeros(3),
                      "rotor_speeds": np.full(self.params["num_rotors"], hover)}
        self.quad = Multirotor(self.params, self.state, control_abstraction="cmd_ctatt", aero=aero)
        self.commands = 0

    def attitude(self) -> tuple[float, float, float]:
        """(roll, pitch, yaw) of RotorPy's attitude, Z-Y-X as the multirotor model's."""
        yaw, pitch, roll = Rotation.from_quat(self.state["q"]).as_euler("ZYX")
        return float(roll), float(pitch), float(yaw)

    def thrust(self) -> float:
        """The actual collective thrust in units of m g (from the rotor speeds)."""
        return float(self.params["k_eta"] * np.sum(self.state["rotor_speeds"] ** 2) / (self.mass * G))

    def actual(self) -> dict[str, float]:
        """The plant's own attitude and thrust (trajectory.csv's actual columns, contract v3)."""
        roll, pitch, yaw = self.attitude()
        return {"roll": roll, "pitch": pitch, "yaw": yaw, "thrust": self.thrust()}

    def measure(self) -> tuple[np.ndarray, np.ndarray]:
        lam = self.state["v"].copy()
        if self.yaw_control:
            lam = np.append(lam, self.attitude()[2])
        return self.state["x"].copy(), lam

    def step(self, u: np.ndarray, dt: float) -> None:
        yaw = self.attitude()[2] + float(u[3]) * dt if self.yaw_control else self.yaw
        q = Rotation.from_euler("ZYX", [yaw, float(u[2]), float(u[1])]).as_quat()
        if self.wind is not None:
            self.state["wind"] = np.asarray(self.wind(self.state["x"], self.t), dtype=float)
        control = {"cmd_thrust": float(u[0]) * self.mass * G, "cmd_q": q}
        self.state = self.quad.step(self.state, control, dt)
        self.t += dt
        self.commands += 1
