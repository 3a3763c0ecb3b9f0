"""Runs of the VVA controller (eq. 14-18) from a scenario: model, field, controller, CVODE, status."""

from __future__ import annotations

import difflib
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import _core
from .errors import ScenarioError
from .outputs import write_csv, write_json
from .planning import Plan, plan
from .scenario import Scenario, Vehicle, build_shapes

STATUSES = ("converged", "stalled", "trapped", "collided", "timeout", "failed")


def _close(name: str, known: list[str]) -> str:
    m = difflib.get_close_matches(name, known, n=1, cutoff=0.5)
    return f" (did you mean '{m[0]}'?)" if m else f" (known: {', '.join(known)})"


def build_model(sc: Scenario, veh: Vehicle) -> _core.VehicleModel:
    """The vehicle's model with its parameters, every name checked against the model."""
    known = [d.name for d in _core.list_models()]
    if veh.model not in known:
        raise sc.error(veh.table, "model", f"unknown model {veh.model!r}; known models: {', '.join(known)}")
    scalars = {k: v for k, v in veh.params.items() if not isinstance(v, np.ndarray)}
    matrices = {k: v for k, v in veh.params.items() if isinstance(v, np.ndarray)}
    actuation = np.zeros((0, 0))
    for k, v in matrices.items():
        if k != "actuation" or veh.model != "spherical":
            raise sc.error(veh.table, f"params.{k}", f"model {veh.model} takes no matrix parameter {k!r}")
        if v.ndim != 2:
            raise sc.error(veh.table, "params.actuation", f"must be a 3 x m matrix (3 rows), got shape {v.shape}")
        actuation = v
    try:
        return _core.make_model(veh.model, scalars, actuation)
    except ValueError as exc:
        msg = str(exc)
        key = msg.split(":", 1)[0] if msg.startswith("params.") else "params"
        raise sc.error(veh.table, key, msg.split(": ", 1)[-1]) from None


def _named_vector(sc: Scenario, table: str, key: str, values: dict[str, float], names: list[str], default: float,
                  what: str) -> np.ndarray:
    out = np.full(len(names), default, dtype=float)
    for name, v in values.items():
        if name not in names:
            raise sc.error(table, f"{key}.{name}", f"unknown {what} of this model{_close(name, names)}")
        if isinstance(v, np.ndarray):
            raise sc.error(table, f"{key}.{name}", "must be a number")
        out[names.index(name)] = v
    return out


@dataclass
class VehicleSetup:
    vehicle: Vehicle
    model: _core.VehicleModel
    reference: _core.ReferenceField
    plan: Plan | None
    lam0: np.ndarray
    u0: np.ndarray
    controller: _core.ControllerSettings
    u_min: np.ndarray
    u_max: np.ndarray
    field_table: str
    controller_table: str


def _reference(sc: Scenario, veh: Vehicle, table: str) -> tuple[_core.ReferenceField, Plan | None]:
    spec = veh.field
    if spec.type in ("harmonic", "directional", "weighted"):
        p = plan(sc, sc.vehicles.index(veh))
        altitude = spec.altitude if spec.altitude is not None else float(veh.position[2])
        goal = np.zeros(3)
        goal[: len(spec.goal)] = spec.goal
        return _core.HarmonicReference(p.result.field, goal, p.result.goal_radius, spec.speed, spec.slow_radius,
                                       altitude,
                                       spec.altitude_gain), p
    if spec.type == "attractor":
        return _core.AttractorField(spec.target, spec.speed, spec.slow_radius), None
    if spec.type == "line":
        return _core.LineField(spec.point, spec.direction, spec.speed, spec.approach_angle, spec.gain), None
    if spec.type == "orbit":
        c = spec.extra["center"]
        return _core.OrbitField(c[0], c[1], spec.extra["radius"], spec.altitude, spec.speed, spec.extra["clockwise"],
                                spec.approach_angle, spec.gain, spec.altitude_gain), None
    if spec.type == "spiral":
        c = spec.extra["center"]
        return _core.SpiralField(c[0], c[1], spec.altitude, spec.extra["spacing"], spec.speed,
                                 spec.altitude_gain), None
    raise sc.error(table, "type", f"field type {spec.type!r} cannot drive a vehicle in this release")


def setup_vehicle(sc: Scenario, veh: Vehicle) -> VehicleSetup:
    """Everything a run of one vehicle needs, every input checked (ScenarioError otherwise)."""
    multi = veh.table != "vehicle"
    ftable = f"{veh.table}.field" if multi else "field"
    ctable = f"{veh.table}.controller" if multi else "controller"
    model = build_model(sc, veh)
    states, controls = list(model.state_names), list(model.control_names)
    lam0 = _named_vector(sc, veh.table, "state", veh.state, states, 0.0, "state")
    u0 = _named_vector(sc, veh.table, "control", veh.control, controls, 0.0, "control")
    reg = model.regularity(lam0)
    for ok, name in zip(reg, model.regularity_names, strict=True):
        if not ok > 0:
            key = "state.v" if "v >" in name else "state.gamma"
            raise sc.error(veh.table, key, f"the start must satisfy {name} (the model is singular there)")
    c = veh.controller
    u_min = _named_vector(sc, ctable, "u_min", c["u_min"], controls, -math.inf, "control")
    u_max = _named_vector(sc, ctable, "u_max", c["u_max"], controls, math.inf, "control")
    for i, name in enumerate(controls):
        if u_min[i] > u_max[i]:
            raise sc.error(ctable, f"u_min.{name}", f"exceeds u_max.{name} ({u_min[i]:g} > {u_max[i]:g})")
        if not u_min[i] <= u0[i] <= u_max[i]:
            raise sc.error(veh.table, f"control.{name}",
                           f"initial value {u0[i]:g} lies outside its bounds [{u_min[i]:g}, {u_max[i]:g}]")
    reference, p = _reference(sc, veh, ftable)
    cs = _core.ControllerSettings()
    cs.k_u = c["k_u"]
    cs.k_lambda = c["k_lambda"]
    cs.u_min = u_min
    cs.u_max = u_max
    cs.barrier_gain = c["barrier_gain"] or 0.0
    return VehicleSetup(veh, model, reference, p, lam0, u0, cs, u_min, u_max, ftable, ctable)


def simulation_settings(sc: Scenario, controls: list[str], table: str = "simulation") -> _core.SimulationSettings:
    sim = sc.simulation
    ss = _core.SimulationSettings()
    ss.t_end = sim.t_end
    ss.output_dt = min(sim.output_dt, sim.t_end)
    ss.rtol = sim.rtol
    ss.atol = sim.atol
    ss.exact_jacobian = sim.jacobian == "exact"
    if sim.noise:
        ss.noise_std = _named_vector(sc, table, "noise.std", sim.noise["std"], controls, 0.0, "control")
        ss.noise_seed = int(sim.noise["seed"]) & (2**64 - 1)
        ss.noise_rate = sim.noise["rate"]
    return ss


@dataclass
class Run:
    """One vehicle's run: the rows of trajectory.csv, the summary and what the plots need."""

    scenario: Scenario
    setup: VehicleSetup
    result: Any  # _core.SimulationResult
    status: str
    message: str | None
    summary_fields: dict[str, Any] = field(default_factory=dict)

    @property
    def t(self) -> np.ndarray:
        return np.asarray(self.result.t)

    @property
    def rows(self) -> np.ndarray:
        return np.asarray(self.result.rows)

    def header(self) -> list[str]:
        m = self.setup.model
        return ["t", "x", "y", "z", *m.state_names, *m.control_names, "vx_ref", "vy_ref", "vz_ref"]

    def table(self) -> np.ndarray:
        return np.column_stack([self.t, self.rows])

    def summary(self) -> dict[str, Any]:
        return self.summary_fields


def classify(result, reference, model, goal_tolerance: float, t_end: float) -> tuple[str, str | None]:
    """The contract's status, decided from the run."""
    if result.end == "failed":
        return "failed", result.message
    if result.end == "collided":
        return "collided", result.message
    rows = np.asarray(result.rows)
    t = np.asarray(result.t)
    n = len(model.state_names)
    d = float(result.distance[-1])
    if d <= goal_tolerance:
        return "converged", None
    lam = rows[-1, 3 : 3 + n]
    speed = float(np.linalg.norm(model.global_velocity(lam)))
    p_end = rows[-1, :3]
    where = f"at t = {t[-1]:g}, P = ({p_end[0]:.4g}, {p_end[1]:.4g}, {p_end[2]:.4g}), {d:.4g} from the reference"
    if speed < 0.01 * reference.speed:
        return "stalled", f"stopped (speed {speed:.3g} < 1% of {reference.speed:g}) {where}"
    window = t >= t[-1] - 0.2 * t_end
    pts = rows[window, :3]
    spread = float(np.max(np.linalg.norm(pts - pts.mean(axis=0), axis=1)))
    travelled = float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1)))
    if travelled > 0 and spread < 0.25 * travelled and spread < 0.25 * reference.speed * 0.2 * t_end:
        return "trapped", (f"moving (speed {speed:.3g}) but confined within {spread:.3g} of one point over the last "
                           f"20% of the run {where}")
    return "timeout", f"not converged by t_end {where}"


def run_vehicle(sc: Scenario, setup: VehicleSetup, obstacles: list) -> Run:
    ss = simulation_settings(sc, list(setup.model.control_names))
    try:
        result = _core.simulate(setup.model, setup.reference, obstacles, setup.vehicle.position, setup.lam0, setup.u0,
                                setup.controller, ss)
    except ValueError as exc:
        raise sc.error(setup.vehicle.table, "state", str(exc)) from None
    status, message = classify(result, setup.reference, setup.model, sc.simulation.goal_tolerance, sc.simulation.t_end)
    run = Run(sc, setup, result, status, message)
    run.summary_fields = _summary(run, obstacles)
    return run


def _summary(run: Run, obstacles: list) -> dict[str, Any]:
    r = run.result
    setup = run.setup
    m = setup.model
    rows = run.rows
    n, k = len(m.state_names), len(m.control_names)
    u = rows[:, 3 + n : 3 + n + k]
    bounded = np.isfinite(setup.u_min) | np.isfinite(setup.u_max)
    spec = setup.vehicle.field
    field_info: dict[str, Any] = {"type": spec.type, "speed": spec.speed}
    if setup.plan is not None:
        ps = setup.plan.summary()
        field_info.update({key: ps[key] for key in ("status", "path_length", "cells", "free_cells", "flat_cells",
                                                    "solve_seconds", "formulation", "grid", "solver",
                                                    "directional")})
        field_info["plan_status"] = field_info.pop("status")
    if setup.plan is not None:
        # Proposition 3: how far the dynamic trajectory strays from the kinematic path of eq. (2)
        # (distance from each trajectory row to the path polyline, over the planner's dims). The path stops
        # at the goal region's rim; inside the region the field points at the goal, so the polyline is
        # continued to the goal itself.
        ref_path = np.vstack([setup.plan.path, spec.goal[None, :]])
        field_info["kinematic_deviation"] = path_deviation(rows[:, : setup.plan.field.dims], ref_path)
    e_lam = np.asarray(r.e_lambda)
    e_p = np.asarray(r.e_p)
    c = setup.controller
    out = {
        "name": run.scenario.name,
        "status": run.status,
        "message": run.message,
        "final_distance": float(r.distance[-1]),
        "min_clearance": float(r.min_clearance) if obstacles else None,
        "max_abs_control": {name: float(np.max(np.abs(u[:, i]))) for i, name in enumerate(m.control_names)},
        "t_final": float(r.t_final),
        "final_position": rows[-1, :3].tolist(),
        "final_speed": float(np.linalg.norm(m.global_velocity(rows[-1, 3 : 3 + n]))),
        "model": m.name,
        "controller": {"k_u": c.k_u, "k_lambda": c.k_lambda},
        "barrier": None,
        "errors": {"E_lambda_initial": float(e_lam[0]), "E_lambda_final": float(e_lam[-1]),
                   "E_P_initial": float(e_p[0]), "E_P_final": float(e_p[-1])},
        "integrator": {"method": "CVODE BDF, Newton, dense direct solver", "steps": int(r.steps),
                       "rhs_evals": int(r.rhs_evals), "jac_evals": int(r.jac_evals),
                       "jac_rhs_evals": int(r.jac_rhs_evals), "error_test_fails": int(r.error_test_fails),
                       "nonlinear_iterations": int(r.nonlinear_iterations), "wall_seconds": float(r.wall_seconds),
                       "rtol": run.scenario.simulation.rtol, "atol": run.scenario.simulation.atol,
                       "jacobian": run.scenario.simulation.jacobian},
        "field": field_info,
    }
    if bounded.any():
        out["barrier"] = {
            "bounds": {name: [None if not np.isfinite(setup.u_min[i]) else float(setup.u_min[i]),
                              None if not np.isfinite(setup.u_max[i]) else float(setup.u_max[i])]
                       for i, name in enumerate(m.control_names) if bounded[i]},
            "barrier_gain": float(r.barrier_gain),
            "barrier_gain_chosen": not c.barrier_gain > 0,
            "max_abs_Q": float(r.max_abs_q_bounded),
            "eq45_condition_held": bool(r.barrier_condition_held),
            "events": int(r.barrier_events),
        }
    return out


def path_deviation(points: np.ndarray, path: np.ndarray) -> dict[str, float] | None:
    """Max and mean distance from each point to the polyline `path` (None for a one-point path)."""
    if len(path) < 2:
        return None
    a, b = path[:-1], path[1:]
    ab = b - a
    L2 = np.maximum(np.sum(ab * ab, axis=1), 1e-300)
    best = np.full(len(points), np.inf)
    for start in range(0, len(points), 256):
        p = points[start : start + 256, None, :]
        t = np.clip(np.sum((p - a[None]) * ab[None], axis=2) / L2[None], 0.0, 1.0)
        d = np.linalg.norm(p - (a[None] + t[..., None] * ab[None]), axis=2)
        best[start : start + 256] = d.min(axis=1)
    return {"max": float(best.max()), "mean": float(best.mean())}


def write_figures(out: Path, figs: list) -> None:
    """Each (file name, figure) to OUT (atomically), then closed."""
    if not figs:
        return
    import matplotlib.pyplot as plt

    from .outputs import write_figure

    for name, fig in figs:
        write_figure(out / name, fig)
        plt.close(fig)


def _atomic_dir_ready(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)


def write_run(run: Run, out: Path, plots: bool = True, name_suffix: str = "") -> list[Path]:
    """trajectory[-name].csv and diagnostics[-name].csv (each atomically); the plots are written by the caller."""
    _atomic_dir_ready(out)
    traj = out / f"trajectory{name_suffix}.csv"
    write_csv(traj, run.header(), run.table())
    diag = out / f"diagnostics{name_suffix}.csv"
    r = run.result
    write_csv(diag, ["t", "E_lambda", "E_P", "distance"],
              np.column_stack([run.t, np.asarray(r.e_lambda), np.asarray(r.e_p), np.asarray(r.distance)]))
    return [traj, diag]


@dataclass
class RunResult:
    scenario: Scenario
    runs: list[Run]

    @property
    def status(self) -> str:
        return self.summary()["status"]

    def summary(self) -> dict[str, Any]:
        return self.runs[0].summary()

    def write(self, out: str | os.PathLike, plots: bool = True) -> Path:
        out = Path(out)
        for r in self.runs:  # refuse before writing anything: no NaN ever reaches a file
            res = r.result
            for label, arr in (("trajectory", r.table()), ("E_lambda", res.e_lambda), ("E_P", res.e_p),
                               ("distance", res.distance)):
                if not np.all(np.isfinite(np.asarray(arr))):
                    raise RuntimeError(f"{self.scenario.path}: the run produced a non-finite {label} value; "
                                       "nothing was written")
        figs = []
        if plots:
            from .plotting import run_figures

            figs = run_figures(self)
        for r in self.runs:
            write_run(r, out)
        write_figures(out, figs)
        write_json(out / "summary.json", self.summary())
        return out


def run(scenario: Scenario) -> RunResult:
    """Fly the scenario: plan where the field is harmonic, then integrate eq. (14)-(18) with CVODE."""
    obstacles = build_shapes(scenario.world) if scenario.world is not None else []
    if len(scenario.vehicles) > 1 or scenario.vehicles[0].table != "vehicle":
        from .multi import run_multi

        return run_multi(scenario, obstacles)
    setup = setup_vehicle(scenario, scenario.vehicles[0])
    return RunResult(scenario, [run_vehicle(scenario, setup, obstacles)])


__all__ = ["Run", "RunResult", "run", "setup_vehicle", "classify", "ScenarioError", "STATUSES"]
