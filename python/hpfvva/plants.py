"""The seam between controller and plant: where a vehicle's motion comes from.

The flight loop (simulation.FlightLoop) sees a vehicle only through a Plant: its state (P, lambda, u), whether
its run has ended, how close it came to its target, a new reference field from now on, an advance to a time,
and its result. Two kinds fit:

- ModelPlant: the controller's own model (eq. 5), integrated together with the controller's state (eq. 13-18)
  by CVODE in the core's Stepper. This is every run's plant today, continuous in time.
- SampledPlant: a plant stepped from outside at a fixed rate (a flight simulator written by others). Every
  1/rate seconds the controller (SampledController) reads the plant's measured state and sends a command; the
  controller's u is integrated between commands as eq. (13) says and held at its bounds by the barrier
  (eq. 15-18: a held bound is released when eq. (14)'s Q points back into the box); the plant steps itself.
  Anything with `measure() -> (P, lambda)` and `step(u, dt)` is such a plant (ExternalPlant).
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np

from . import _core
from .results import Barrier, IntegratorStats, SimulationResult, _array


class Plant(Protocol):
    """What the flight loop needs of a vehicle's motion."""

    @property
    def state(self) -> np.ndarray:  # (P, lambda, u), 3 + n + m entries
        ...

    @property
    def ended(self) -> bool: ...

    @property
    def min_distance(self) -> float: ...

    def set_reference(self, reference: Any) -> None: ...

    def advance(self, t: float) -> None: ...

    def result(self) -> Any: ...

    # What the loop needs to end a run at a collision found on the output rows (contract v3: held there).
    @property
    def end(self) -> str: ...  # "completed" while the run is going

    @property
    def n_rows(self) -> int: ...

    def positions_from(self, start: int) -> np.ndarray: ...  # N x 3

    def times_from(self, start: int) -> np.ndarray: ...

    def end_at(self, t: float, end: str, message: str) -> bool: ...


class ModelPlant:
    """The controller's own model as the plant: the core's CVODE Stepper on eq. (5) with (14)-(18)."""

    def __init__(self, setup: Any, obstacles: list):
        s = setup
        self.stepper = _core.control.Stepper(s.model, s.reference, obstacles, s.vehicle.position, s.lam0, s.u0,
                                             s.controller, s.simulation)

    @property
    def state(self) -> np.ndarray:
        return np.asarray(self.stepper.state)

    @property
    def ended(self) -> bool:
        return self.stepper.ended

    @property
    def min_distance(self) -> float:
        return self.stepper.min_distance

    def set_reference(self, reference: Any) -> None:
        self.stepper.set_field(reference)

    def advance(self, t: float) -> None:
        self.stepper.advance(t)

    def result(self) -> Any:
        return self.stepper.result()

    @property
    def end(self) -> str:
        return self.stepper.end.name

    @property
    def n_rows(self) -> int:
        return self.stepper.n_rows

    def positions_from(self, start: int) -> np.ndarray:
        return np.asarray(self.stepper.positions_from(start))

    def times_from(self, start: int) -> np.ndarray:
        return np.asarray(self.stepper.times_from(start))

    def end_at(self, t: float, end: str, message: str) -> bool:
        return self.stepper.end_at(t, getattr(_core.control.SimulationEnd, end), message)


class ExternalPlant(Protocol):
    """A plant stepped from outside: a simulator that holds its own state."""

    def measure(self) -> tuple[np.ndarray, np.ndarray]:  # (P, lambda) as the plant reports them
        ...

    def step(self, command: np.ndarray, dt: float) -> None: ...


class SampledController:
    """Eq. (14) as a discrete-time controller: step(t, P, lambda, dt) -> the command u for the next dt. u is held
    inside; between commands it follows eq. (13), u' = K_u Q (the core's vva_rate at the measured state), by
    forward Euler over the command period, and the barrier holds a control at a bound it reaches until Q points
    back into the box (anti-windup)."""

    def __init__(self, model: Any, reference: Any, settings: Any, u0: np.ndarray, wind: Any = None):
        self.model, self.reference, self.settings, self.wind = model, reference, settings, wind
        self.u = np.array(u0, dtype=float)
        self.cone = model.tilt_cone  # (roll, pitch, tilt_max) or None: held by scaling (roll, pitch) onto it
        self.cone_held = False
        # lambda_rate = "measured": the plant's lambda' from the measured lambda, a first-order filter of the
        # difference quotient (time constant FILTER_PERIODS command periods: a simulator's state is noisy).
        self.measured = bool(getattr(settings, "measured_lambda_rate", False))
        self._last_lam: np.ndarray | None = None
        self._lam_rate: np.ndarray | None = None
        self.u_min, self.u_max = np.asarray(settings.u_min, dtype=float), np.asarray(settings.u_max, dtype=float)
        self.held = np.zeros(len(self.u), dtype=int)  # 0 free, +1 held at u_max, -1 at u_min
        self.switches = 0
        self.bounded = np.isfinite(self.u_min) | np.isfinite(self.u_max)
        self.max_abs_q_bounded = 0.0  # the largest |Q| of a bounded control met (Q = u' / K_u)
        self.held_inward_seconds = 0.0  # command periods with a control held while its Q points inward

    def step(self, t: float, position: np.ndarray, lam: np.ndarray, dt: float) -> np.ndarray:
        y = np.concatenate([position, lam, self.u])
        free = np.zeros(len(self.u), dtype=int).tolist()
        rate = np.asarray(_core.control.vva_rate(self.model, self.reference, self.settings, y, free, self.wind,
                                                 t))[-len(self.u):]
        if self.measured:
            rate = rate + self._measured_correction(np.asarray(lam, dtype=float), dt)
        if self.bounded.any():
            self.max_abs_q_bounded = max(self.max_abs_q_bounded,
                                         float(np.max(np.abs(rate[self.bounded]))) / self.settings.k_u)
        # Release a held bound whose Q points into the box; hold a free one that reaches its bound.
        for k in range(len(self.u)):
            if (self.held[k] > 0 and rate[k] < 0) or (self.held[k] < 0 and rate[k] > 0):
                self.held[k] = 0
                self.switches += 1
        step = np.where(self.held == 0, rate * dt, 0.0)
        u = self.u + step
        for k in range(len(u)):
            if u[k] >= self.u_max[k] and self.held[k] == 0:
                u[k], self.held[k] = self.u_max[k], 1
                self.switches += 1
            elif u[k] <= self.u_min[k] and self.held[k] == 0:
                u[k], self.held[k] = self.u_min[k], -1
                self.switches += 1
        if np.any(self.held * rate < 0):  # never, when the release above is right: measured, not assumed
            self.held_inward_seconds += dt
        if self.cone is not None:
            u = self._onto_cone(u)
        self.u = u
        return self.u.copy()

    FILTER_PERIODS = 4.0

    def _measured_correction(self, lam: np.ndarray, dt: float) -> np.ndarray:
        """K_u J_u^T (F - lambda'_measured): what turns eq. (14) with the model's lambda' into eq. (14) with the
        plant's (zero until two measurements exist)."""
        if self._last_lam is None:
            self._last_lam = lam
            return np.zeros(len(self.u))
        raw = (lam - self._last_lam) / dt
        self._last_lam = lam
        a = dt / (self.FILTER_PERIODS * dt + dt)
        self._lam_rate = raw if self._lam_rate is None else self._lam_rate + a * (raw - self._lam_rate)
        f = np.asarray(self.model.local_dynamics(lam, self.u))
        ju = np.asarray(self.model.actuation_jacobian(lam, self.u))
        return self.settings.k_u * ju.T @ (f - self._lam_rate)

    def _onto_cone(self, u: np.ndarray) -> np.ndarray:
        r, p, tilt = self.cone
        c = np.cos(tilt)
        inside = np.cos(u[r]) * np.cos(u[p]) >= c
        if inside:
            if self.cone_held:
                self.cone_held = False
                self.switches += 1
            return u
        lo, hi = 0.0, 1.0  # scale (roll, pitch) by s until the tilt is tilt_max
        for _ in range(60):
            s = 0.5 * (lo + hi)
            if np.cos(s * u[r]) * np.cos(s * u[p]) >= c:
                lo = s
            else:
                hi = s
        u = u.copy()
        u[r], u[p] = lo * u[r], lo * u[p]
        if not self.cone_held:
            self.cone_held = True
            self.switches += 1
        return u


class SampledPlant:
    """An external plant stepped at `rate` Hz by a SampledController; rows are recorded at output_dt (the
    command times that fall on it)."""

    def __init__(self, plant: ExternalPlant, controller: SampledController, rate: float, t_end: float,
                 output_dt: float, reference: Any, model: Any, limits: Any = None, obstacles: Any = None):
        """limits: SimulationSettings whose world_lower, world_upper and max_speed end the run left_world or
        diverged, tested on the plant's measured position and speed (contract v3). obstacles: the core's shapes; a
        measured position inside one ends the run collided, naming it."""
        self.plant, self.controller, self.rate = plant, controller, float(rate)
        self.limits = limits
        self.obstacles = list(obstacles or [])
        self._clearance = float("inf")
        self._collided = -1
        self._end, self._message = "completed", ""
        self.t_end, self.output_dt = t_end, output_dt
        self.reference, self.model = reference, model
        self.t = 0.0
        self._ended = False
        self._rows: list[np.ndarray] = []
        self._t: list[float] = []
        self._min = np.inf
        self._steps = 0  # commands sent
        self._record()

    def _record(self) -> None:
        p, lam = self.plant.measure()
        self._t.append(self.t)
        ref = np.asarray(self.reference.velocity(np.asarray(p, dtype=float)))
        self._rows.append(np.concatenate([p, lam, self.controller.u, ref]))
        self._min = min(self._min, float(self.reference.distance(np.asarray(p, dtype=float))))

    @property
    def state(self) -> np.ndarray:
        if self._end != "completed":
            return self._rows[-1][: -3].copy()  # held where the run ended
        p, lam = self.plant.measure()
        return np.concatenate([p, lam, self.controller.u])

    @property
    def end(self) -> str:
        return self._end

    @property
    def n_rows(self) -> int:
        return len(self._t)

    def positions_from(self, start: int) -> np.ndarray:
        return np.array([r[:3] for r in self._rows[start:]]).reshape(-1, 3)

    def times_from(self, start: int) -> np.ndarray:
        return np.asarray(self._t[start:], dtype=float)

    def end_at(self, t: float, end: str, message: str) -> bool:
        going = not self._ended
        while len(self._t) > 1 and self._t[-1] > t + 1e-12 * max(1.0, t):
            self._t.pop()
            self._rows.pop()
        self._end, self._message, self._ended = end, message, True
        return going

    def _beyond(self) -> str | None:
        """The limit the plant's measured state is past (contract v3), as the run's message; None inside."""
        p, lam = self.plant.measure()
        p = np.asarray(p, dtype=float)
        if self.obstacles:
            d = np.asarray(_core.geometry.signed_distances(self.obstacles, p[None, :]))
            self._clearance = min(self._clearance, float(d.min()))
            if d.min() <= 0.0:
                self._end, self._collided = "collided", int(np.argmin(d))
                return (f"collided: entered obstacle {self._collided} at t = {self.t:g}, "
                        f"P = ({p[0]:.6g}, {p[1]:.6g}, {p[2]:.6g})")
        if self.limits is None:
            return None
        lo, hi = np.asarray(self.limits.world_lower), np.asarray(self.limits.world_upper)
        where = f"at t = {self.t:g}, P = ({p[0]:.6g}, {p[1]:.6g}, {p[2]:.6g})"
        for k in range(3):
            if p[k] < lo[k] or p[k] > hi[k]:
                self._end = "left_world"
                bound = f"{'xyz'[k]} {'<' if p[k] < lo[k] else '>'} {lo[k] if p[k] < lo[k] else hi[k]:g}"
                return f"left the world's box ({bound}) {where}"
        speed = float(np.linalg.norm(self.model.global_velocity(np.asarray(lam, dtype=float))))
        if speed > self.limits.max_speed:
            self._end = "diverged"
            return f"speed above {self.limits.max_speed:g} (max_speed_factor x the largest reference speed) {where}"
        return None

    @property
    def ended(self) -> bool:
        return self._ended

    @property
    def min_distance(self) -> float:
        return self._min

    def set_reference(self, reference: Any) -> None:
        self.reference = reference
        self.controller.reference = reference

    def advance(self, t: float) -> None:
        t = min(t, self.t_end)
        dt = 1.0 / self.rate
        per_row = max(1, round(self.output_dt * self.rate))
        while self.t < t - 1e-12 * max(1.0, t):
            h = min(dt, t - self.t)
            p, lam = self.plant.measure()
            u = self.controller.step(self.t, np.asarray(p), np.asarray(lam), h)
            self.plant.step(u, h)
            self.t += h
            self._steps += 1
            if self._steps % per_row == 0 or self.t >= self.t_end - 1e-12:
                self._record()
            why = self._beyond()
            if why is not None:
                if self._t[-1] < self.t:
                    self._record()
                self._message, self._ended = why, True
                return
        if self.t >= self.t_end - 1e-12:
            self._ended = True

    def result(self) -> SimulationResult:
        rows = np.array(self._rows)
        t = np.array(self._t)
        dist = np.array([float(self.reference.distance(r[:3])) for r in rows])
        arrival = np.array([float(self.reference.arrival_distance(r[:3])) for r in rows])
        n = len(self.model.state_names)
        lam = rows[:, 3:3 + n]
        g = np.array([self.model.global_velocity(x) for x in lam])
        e_lam = 0.5 * np.sum((g - rows[:, -3:]) ** 2, axis=1)
        ref = rows[:, -3:]  # a sampled plant's command is the field's reference (no stall floor)
        return SimulationResult(t=_array(t), rows=_array(rows), distance=_array(dist), arrival_distance=_array(arrival),
                                e_lambda=_array(e_lam), e_p=_array(np.zeros(len(t))), noise=_array(np.zeros((0, 0))),
                                wind=_array(np.zeros((0, 0))), reference=_array(ref), end=self._end,
                                message=self._message, t_final=float(t[-1]), arrived=False,
                                min_clearance=self._clearance, collided_obstacle=self._collided,
                                integrator=IntegratorStats(steps=self._steps, rhs_evals=0, jac_evals=0,
                                                           jac_rhs_evals=0, nonlinear_iterations=0,
                                                           error_test_fails=0, reinits=0, wall_seconds=0.0),
                                # Eq. (45)'s gain condition is for the continuous barrier of eq. (17); a sampled
                                # hold has no gain K, so none is claimed (gain 0, condition_held False).
                                barrier=Barrier(gain=0.0, max_abs_q=0.0,
                                                max_abs_q_bounded=float(self.controller.max_abs_q_bounded),
                                                events=int(self.controller.switches), condition_held=False,
                                                switches=int(self.controller.switches),
                                                held_inward_seconds=float(self.controller.held_inward_seconds),
                                                gain_given=False))


__all__ = ["ExternalPlant", "ModelPlant", "Plant", "SampledController", "SampledPlant"]
