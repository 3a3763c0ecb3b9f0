"""run(): fly a scenario. Each vehicle is a core Stepper (CVODE on eq. (5), (14)-(18)); several vehicles are
advanced together from one loop, an avoiding vehicle's field replanned around the others at its replan_rate by
a Replanner that keeps the factorization's symbolic analysis. Results are plain data; outputs writes them."""

from __future__ import annotations

import itertools
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import _core, translate
from .planning import Plan, solve
from .scenario import PLANNER_FIELDS, Flight, Scenario, error

STATUSES = ("converged", "stalled", "trapped", "collided", "timeout", "failed")
_STATUS_ORDER = ("failed", "collided", "trapped", "stalled", "timeout", "converged")  # worst first


@dataclass(repr=False)
class VehicleSetup:
    """Everything one vehicle's run needs, every input checked."""

    vehicle: Flight
    model: Any  # _core.control.VehicleModel
    reference: Any  # _core.control.ReferenceField
    plan: Plan | None
    lam0: np.ndarray
    u0: np.ndarray
    controller: Any  # _core.control.ControllerSettings
    simulation: Any  # _core.control.SimulationSettings

    @property
    def u_min(self) -> np.ndarray:
        return np.asarray(self.controller.u_min)

    @property
    def u_max(self) -> np.ndarray:
        return np.asarray(self.controller.u_max)

    def __repr__(self) -> str:
        return f"VehicleSetup({self.vehicle.name}, {self.model.name}, {self.reference.kind})"


def setup_vehicle(sc: Scenario, flight: Flight, plan: Any = None) -> VehicleSetup:
    """The vehicle's model, initial state, controller and reference; on a planner field the plan is solved here
    unless `plan` is given (a Plan, or a planning.ShippedPlan solved once for a whole sweep)."""
    m = translate.model(sc, flight)
    lam0, u0 = translate.initial_state(sc, flight, m)
    cs = translate.controller_settings(sc, flight, m)
    p = None
    if flight.field.type in PLANNER_FIELDS:
        p = solve(sc, flight.index) if plan is None else plan.for_flight(flight, sc)
        reference = p.field.reference
    else:
        reference = translate.analytic_reference(flight)
    reference = translate.loiter(sc, flight, m, reference)
    return VehicleSetup(flight, m, reference, p, lam0, u0, cs, translate.simulation_settings(sc, m, flight))


@dataclass(repr=False)
class Run:
    """One vehicle's run: the rows of trajectory.csv (t, P, lambda, u, P_r_dot), its status and summary."""

    scenario: Scenario
    setup: VehicleSetup
    result: Any  # _core.control.SimulationResult
    status: str
    message: str | None
    summary_fields: dict[str, Any] = field(default_factory=dict)
    arrival_time: float | None = None  # first time within goal_tolerance (None: never)
    at_rest_short: float | None = None  # the distance, when the vehicle ended at rest short of its target
    sensing: Any = None  # with [sensing]: a Sensed (what the vehicle saw and how it replanned)

    def __repr__(self) -> str:
        return (f"Run({self.setup.vehicle.name}, {self.status}, final distance {float(self.result.distance[-1]):.4g},"
                f" t {self.result.t_final:g})")

    @property
    def t(self) -> np.ndarray:
        return np.asarray(self.result.t)

    @property
    def rows(self) -> np.ndarray:
        return np.asarray(self.result.rows)

    # The column layout of SimulationResult.rows (control/stepper.hpp), in one place.
    @property
    def position(self) -> np.ndarray:
        return self.rows[:, :3]

    @property
    def local_state(self) -> np.ndarray:
        n = len(self.setup.model.state_names)
        return self.rows[:, 3 : 3 + n]

    @property
    def control(self) -> np.ndarray:
        n, m = len(self.setup.model.state_names), len(self.setup.model.control_names)
        return self.rows[:, 3 + n : 3 + n + m]

    @property
    def reference_velocity(self) -> np.ndarray:
        return self.rows[:, -3:]

    @property
    def noise(self) -> np.ndarray | None:
        """With control noise: n at each row (the actuators receive u + n); None without."""
        n = np.asarray(self.result.noise)
        return n if n.size else None

    @property
    def applied_control(self) -> np.ndarray:
        """The control the actuators receive: u + n (u without noise)."""
        n = self.noise
        return self.control if n is None else self.control + n

    @property
    def wind(self) -> np.ndarray | None:
        """With [wind]: w(P, t) at each row, gusts included (P' = G + w); None without."""
        w = np.asarray(self.result.wind)
        return w if w.size else None

    @property
    def control_effort(self) -> float:
        """The integral of |u|^2 over the run, u the control the actuators receive (u + n with noise), by the
        trapezoidal rule over the output rows."""
        u2 = np.sum(self.applied_control ** 2, axis=1)
        t = self.t
        return float(np.sum(0.5 * (u2[1:] + u2[:-1]) * np.diff(t))) if len(t) > 1 else 0.0

    def header(self) -> list[str]:
        m = self.setup.model
        applied = [f"{c}_applied" for c in m.control_names] if self.noise is not None else []
        wind = ["wind_x", "wind_y", "wind_z"] if self.wind is not None else []
        return ["t", "x", "y", "z", *m.state_names, *m.control_names, "vx_ref", "vy_ref", "vz_ref", *applied, *wind]

    def table(self) -> np.ndarray:
        cols = [self.t, self.rows]
        if self.noise is not None:
            cols.append(self.applied_control)
        if self.wind is not None:
            cols.append(self.wind)
        return np.column_stack(cols)

    def summary(self) -> dict[str, Any]:
        return self.summary_fields


def classify(run_t: np.ndarray, result: Any, reference: Any, model: Any, local_state_end: np.ndarray,
             position: np.ndarray, goal_tolerance: float, t_end: float) -> tuple[str, str | None]:
    """The contract's status, decided from the run."""
    end = result.end.name
    if end in ("failed", "collided"):
        return end, result.message
    t = run_t
    d = float(result.distance[-1])
    if d <= goal_tolerance or result.arrived:  # arrived: stopped at goal_tolerance (stop_on_arrival)
        return "converged", None
    speed = float(np.linalg.norm(model.global_velocity(local_state_end)))
    p_end = position[-1]
    where = f"at t = {t[-1]:g}, P = ({p_end[0]:.4g}, {p_end[1]:.4g}, {p_end[2]:.4g}), {d:.4g} from the reference"
    if speed < 0.01 * reference.speed:
        return "stalled", f"stopped (speed {speed:.3g} < 1% of {reference.speed:g}) {where}"
    window = t >= t[-1] - 0.2 * t_end
    pts = position[window]
    spread = float(np.max(np.linalg.norm(pts - pts.mean(axis=0), axis=1)))
    travelled = float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1)))
    if travelled > 0 and spread < 0.25 * travelled and spread < 0.25 * reference.speed * 0.2 * t_end:
        return "trapped", (f"moving (speed {speed:.3g}) but confined within {spread:.3g} of one point over the last "
                           f"20% of the run {where}")
    return "timeout", f"not converged by t_end {where}"


def arrival_time(t: np.ndarray, distance: np.ndarray, tolerance: float) -> float | None:
    """The first time within `tolerance` of the target (goal fields) or the path (line, orbit, spiral), from the
    output rows, the crossing interpolated linearly between the two rows around it; None if never."""
    inside = np.nonzero(distance <= tolerance)[0]
    if inside.size == 0:
        return None
    k = int(inside[0])
    if k == 0:
        return float(t[0])
    d0, d1 = float(distance[k - 1]), float(distance[k])
    return float(t[k - 1] + (d0 - tolerance) / (d0 - d1) * (t[k] - t[k - 1]))


def at_rest_short(run: Run) -> float | None:
    """Contract v2: the distance to the target when the vehicle's speed stays below 1% of the reference speed at
    its position over the last 10% of the run while that reference is non-zero; None otherwise."""
    t = run.t
    window = t >= t[-1] - 0.1 * (t[-1] - t[0])
    ref = np.linalg.norm(run.reference_velocity[window], axis=1)
    if not window.any() or not np.all(ref > 0):
        return None
    speed = np.linalg.norm(np.array([run.setup.model.global_velocity(lam) for lam in run.local_state[window]]),
                           axis=1)
    return float(run.result.distance[-1]) if np.all(speed < 0.01 * ref) else None


def _finish(sc: Scenario, setup: VehicleSetup, result: Any, obstacles: list) -> Run:
    run = Run(sc, setup, result, "", None)
    run.status, run.message = classify(run.t, result, setup.reference, setup.model, run.local_state[-1],
                                       run.position, sc.simulation.goal_tolerance, setup.simulation.t_end)
    run.arrival_time = arrival_time(run.t, np.asarray(result.arrival_distance), sc.simulation.goal_tolerance)
    run.at_rest_short = at_rest_short(run)
    if run.at_rest_short is not None:
        note = (f"at rest {run.at_rest_short:.4g} short of the target (speed below 1% of the reference over the "
                "last 10% of the run)")
        run.message = f"{run.message}; {note}" if run.message else note
    _summarise(run, obstacles)
    return run


def _summarise(run: Run, obstacles: list) -> None:
    from .outputs import run_summary

    run.summary_fields = run_summary(run, obstacles)


def _stepper(sc: Scenario, s: VehicleSetup, obstacles: list) -> Any:
    with translate.keyed(sc, s.vehicle):
        return _core.control.Stepper(s.model, s.reference, obstacles, s.vehicle.position, s.lam0, s.u0,
                                     s.controller, s.simulation)


@dataclass(repr=False)
class RunResult:
    """A scenario's runs (one per vehicle) and, with several vehicles, their separations and replanning."""

    scenario: Scenario
    runs: list[Run]
    separation: np.ndarray | None = None  # rows x pairs, on the common output times
    pairs: list[tuple[str, str]] = field(default_factory=list)
    replanning: dict[str, Any] = field(default_factory=dict)

    def __repr__(self) -> str:
        s = self.summary()
        return (f"RunResult({self.scenario.title!r}, {s['status']}, {len(self.runs)} vehicle"
                f"{'s' if len(self.runs) != 1 else ''}, final distance {s['final_distance']:.4g})")

    @property
    def multi(self) -> bool:
        return self.scenario.multi

    @property
    def status(self) -> str:
        return self.summary()["status"]

    @property
    def t(self) -> np.ndarray:
        return max((r.t for r in self.runs), key=len)

    def summary(self) -> dict[str, Any]:
        from .outputs import fleet_summary

        return fleet_summary(self) if self.multi else self.runs[0].summary()

    def write(self, out: str | os.PathLike, plots: bool = True, animate: bool = False) -> Path:
        """Every output file into out (outputs.write_run); animate adds animation.gif."""
        from .outputs import write_run

        return write_run(self, Path(out), plots=plots, animate=animate)


def run(scenario: Scenario, plans: dict[int, Any] | None = None) -> RunResult:
    """Fly the scenario: plan where the field is a planner field, then integrate eq. (14)-(18) with CVODE.
    The scenario is checked against the core first (it may have changed since it was loaded). `plans` maps a
    vehicle's index to a plan already solved for it (hpfvva.sweep solves a shared field once)."""
    translate.check(scenario)
    obstacles = translate.obstacles(scenario)
    plans = plans or {}
    setups = [setup_vehicle(scenario, f, plans.get(f.index)) for f in scenario.flights]
    if not scenario.multi and scenario.sensing is None:
        stepper = _stepper(scenario, setups[0], obstacles)
        stepper.advance(setups[0].simulation.t_end)
        return RunResult(scenario, [_finish(scenario, setups[0], stepper.result(), obstacles)])
    return _fly_together(scenario, setups, obstacles)


TIE_BREAK = 0.3  # the sphere's shift to the avoider's left, as a fraction of the radii sum


def tie_break(own: np.ndarray, other: np.ndarray, own_radius: float, other_radius: float) -> tuple[np.ndarray, float]:
    """The sphere an avoiding vehicle at `own` plans around for a vehicle at `other`: the other's sphere shifted
    by delta = TIE_BREAK x (radii sum) to the avoider's left (horizontally, across the line between them) and grown
    by delta. It contains the other's own sphere, so avoidance still keeps the radii sum, and it moves the saddle
    point of the field off the line between them: head-on, the avoider turns right, as the rules of the air say."""
    own, other = np.asarray(own, dtype=float), np.asarray(other, dtype=float)
    delta = TIE_BREAK * (own_radius + other_radius)
    line = other[:2] - own[:2]
    norm = float(np.hypot(line[0], line[1]))
    centre = other.copy()
    if norm > 0:
        centre[:2] += delta * np.array([-line[1], line[0]]) / norm  # left of the line from own to other
    return centre, other_radius + delta


@dataclass(repr=False)
class Sensed:
    """One sensing vehicle's flight on what it saw (contract v2, "Unknown environments"): its known map (shared
    with the others when [sensing] share), its replans and a few of the kinematic paths it replanned."""

    known_map: Any  # _core.planner.KnownMap
    shared: bool
    replans: int = 0
    replan_seconds: float = 0.0  # over every replan
    method: str = "direct"  # the replans' solver
    iterations: int = 0  # multigrid: CG iterations over every replan
    ranks: int = 1  # MPI ranks the replans were split over
    unreachable_at: float | None = None  # when the map showed the goal cut off (unknown = "free" only)
    unreachable_fraction: float | None = None  # the known fraction then
    paths: list[tuple[float, np.ndarray]] = field(default_factory=list)  # (t, kinematic path from P(t))
    last_field: Any = None  # the field of the last replan

    def summary(self, run: Run) -> dict[str, Any]:
        p = run.position
        flown = float(np.sum(np.linalg.norm(np.diff(p[:, : self.known_map.grid.dims], axis=0), axis=1)))
        full = run.setup.plan.result.path.length if run.setup.plan is not None else None
        return {"replans": self.replans, "known_fraction": float(self.known_map.known_fraction),
                "path_length": flown, "replan_seconds": self.replan_seconds / max(self.replans, 1),
                "replan_method": self.method,
                "replan_iterations": self.iterations / max(self.replans, 1) if self.method == "multigrid" else None,
                "replan_ranks": self.ranks,
                "full_knowledge_path_length": full,
                "flown_over_full_knowledge": flown / full if full else None,
                "shared": self.shared, "unreachable_at": self.unreachable_at}


def _sensing_setup(sc: Scenario, setups: list[VehicleSetup]) -> tuple[list[Any], list[Any], Any]:
    """The known maps (one, shared, or one per vehicle), a Replanner per vehicle on the world without its
    obstacles (every obstacle the vehicle knows comes from its map), and the sensor's settings."""
    world = sc.world
    g = translate.grid(sc)
    margin = world.margin if world.margin is not None else _core.planner.default_margin(g)
    truth = np.asarray(_core.geometry.mark_nodes(g, translate.obstacles(sc), margin))
    n_maps = 1 if sc.sensing.share else len(setups)
    maps = [_core.planner.KnownMap(g, truth) for _ in range(n_maps)]
    replanners = []
    for s in setups:
        st = translate.planner_settings(sc, s.vehicle)
        st.obstacles = []  # unknown space is free (or blocked) per [sensing] unknown; what is seen comes per node
        if sc.solver.method == "auto":  # warm-started multigrid replans: 5x to 10x faster than refactorizations
            st.method = _core.planner.SolverMethod.multigrid  # (bench/sensing.py, docs/sensing.md)
        with translate.keyed(sc, s.vehicle):
            replanners.append(_core.planner.Replanner(st))
    sensor = _core.planner.SensorSettings()
    sensor.range, sensor.fov = sc.sensing.range, sc.sensing.fov
    return maps, replanners, sensor


def _reachable(field: Any, position: np.ndarray, dims: int) -> bool:
    """Whether a node within two cells of the position is connected to the goal (W > 0) on this field."""
    g = field.grid
    idx = np.round((position[:dims] - np.asarray(g.lower)[:dims]) / g.spacing).astype(int)
    w = np.asarray(field.log_attraction())
    sl = tuple(slice(max(0, i - 2), min(n, i + 3)) for i, n in zip(idx, w.shape, strict=True))
    return bool(np.isfinite(w[sl]).any())


def _fly_together(sc: Scenario, setups: list[VehicleSetup], obstacles: list) -> RunResult:
    dims = sc.world.dims if sc.world is not None else 3
    replanners: dict[int, Any] = {}
    sensing = sc.sensing
    sensed: dict[int, Sensed] = {}
    for i, s in enumerate(setups):
        if s.vehicle.avoid:
            if s.plan is None or s.vehicle.field.type != "harmonic":
                raise error(sc.path, s.vehicle.table, "avoid", "a vehicle that avoids the others needs a harmonic "
                                                               "field (replanned around them)")
            if sensing is None:
                with translate.keyed(sc, s.vehicle):
                    replanners[i] = _core.planner.Replanner(translate.planner_settings(sc, s.vehicle))
    if sensing is not None:
        maps, sensing_replanners, sensor = _sensing_setup(sc, setups)
        for i in range(len(setups)):
            replanners[i] = sensing_replanners[i]
            sensed[i] = Sensed(maps[0 if sensing.share else i], sensing.share)
    t_end, dt = setups[0].simulation.t_end, setups[0].simulation.output_dt
    rates = [setups[i].vehicle.replan_rate for i in replanners if setups[i].vehicle.avoid]
    if sensing is not None:
        rates.append(sensing.rate)
    seg = (max(1, min(round(1.0 / (rate * dt)) for rate in rates)) if rates else max(1, round(t_end / dt))) * dt

    def replanned(i: int, positions: list[np.ndarray], t: float = 0.0) -> Any:
        """Vehicle i's field with every other vehicle, where it is now, as a sphere of its radius (grown by i's
        own in the core), with the tie-break of passing right (docs/controller.md) when it avoids them, and with
        what it has seen as obstacles when it senses."""
        centres, radii = [], []
        if setups[i].vehicle.avoid:
            for j in (j for j in range(len(setups)) if j != i):
                c, r = tie_break(positions[i], positions[j], setups[i].vehicle.radius, setups[j].vehicle.radius)
                centres.append(translate._pad3(c[:dims]))
                radii.append(r)
        blocked = None
        if i in sensed:
            blocked = sensed[i].known_map.blocked(sensing.unknown == "obstacle")
        field = replanners[i].replan(centres, radii, blocked)
        if i in sensed:
            _after_sensing_replan(i, field, positions[i], t)
        ref = translate.harmonic_reference(setups[i].vehicle, field, replanners[i].goal_radius, sc)
        return translate.loiter(sc, setups[i].vehicle, setups[i].model, ref)

    def _after_sensing_replan(i: int, field: Any, position: np.ndarray, t: float) -> None:
        rec = sensed[i]
        rec.replans += 1
        rec.last_field = field
        if rec.replans & (rec.replans - 1) == 0:  # replans 1, 2, 4, 8, ...: a kinematic path from P(t)
            path = _core.planner.integrate_path(field, [], translate._pad3(position[:dims]),
                                                translate._pad3(setups[i].vehicle.field.goal),
                                                replanners[i].goal_radius, _core.planner.PathSettings())
            rec.paths.append((t, np.asarray(path.points)[:, :dims]))
        if sensing.unknown == "free" and rec.unreachable_at is None and not _reachable(field, position, dims):
            rec.unreachable_at, rec.unreachable_fraction = t, float(rec.known_map.known_fraction)

    def sense(i: int, position: np.ndarray, lam: np.ndarray, t: float) -> bool:
        """Vehicle i looks along its direction of flight; whether what it saw changes what its planner blocks."""
        heading = np.asarray(setups[i].model.global_velocity(lam))
        _, occupied, free = sensed[i].known_map.sense(translate._pad3(position), translate._pad3(heading), sensor,
                                                      t)
        return occupied > 0 or (sensing.unknown == "obstacle" and free > 0)

    start = [s.vehicle.position for s in setups]
    if sensing is not None:
        for i in sensed:
            sense(i, start[i], setups[i].lam0, 0.0)
    for i in replanners:  # the field each replanning vehicle starts on already knows the others, and its map
        setups[i].reference = replanned(i, start)
    if sc.simulation.noise is not None:  # an independent noise stream per vehicle
        for i, s in enumerate(setups):
            s.simulation.noise_seed = (s.simulation.noise_seed + 7919 * i) & (2**64 - 1)
    steppers = [_stepper(sc, s, obstacles) for s in setups]
    next_replan = {i: 1.0 / setups[i].vehicle.replan_rate for i in replanners if setups[i].vehicle.avoid}
    next_look = 1.0 / sensing.rate if sensing is not None else math.inf
    held = set()  # sensing vehicles whose goal proved unreachable: their runs end there
    t = 0.0
    while t < t_end - 1e-9 * t_end:
        target = min(t + seg, t_end)
        states = [np.asarray(st.state) for st in steppers]
        positions = [y[:3] for y in states]
        due = {i for i in next_replan if not steppers[i].ended and t >= next_replan[i] - 1e-9}
        for i in due:
            next_replan[i] += 1.0 / setups[i].vehicle.replan_rate
        if sensing is not None and t >= next_look - 1e-9:
            next_look += 1.0 / sensing.rate
            changed = {i for i in sensed if i not in held and not steppers[i].ended
                       and sense(i, positions[i], states[i][3:3 + len(setups[i].lam0)], t)}
            if sensing.share and changed:
                changed = {i for i in sensed if i not in held and not steppers[i].ended}
            due |= changed
        for i in sorted(due):
            steppers[i].set_field(replanned(i, positions, t))
            if i in sensed and sensed[i].unreachable_at is not None:
                held.add(i)
        for i, st in enumerate(steppers):
            if i not in held:
                st.advance(target)
        t = target
        if all(i in held or st.ended for i, st in enumerate(steppers)):
            break  # every run has ended (t_end, stop_on_arrival, a failure) or is held: nothing left to fly
        if sc.simulation.stop_on_arrival and all(
                st.min_distance <= sc.simulation.goal_tolerance for st in steppers):
            break  # every vehicle has arrived (to within this segment)
    runs = [_finish(sc, s, st.result(), obstacles) for s, st in zip(setups, steppers, strict=True)]
    for i, rec in sensed.items():
        run = runs[i]
        run.sensing = rec
        if rec.unreachable_at is not None:
            p = run.position[-1]
            run.status = "trapped"
            run.message = (f"the goal is unreachable: on the map seen by t = {rec.unreachable_at:g} "
                           f"({100 * rec.unreachable_fraction:.1f}% of the grid known) no free route leads from P = "
                           f"({p[0]:.4g}, {p[1]:.4g}, {p[2]:.4g}) to it")
        elif (sensing.unknown == "obstacle" and run.status != "converged"
              and not _reachable(rec.last_field, run.position[-1], dims)):
            note = (f"on the map seen ({100 * rec.known_map.known_fraction:.1f}% of the grid known), with unknown "
                    "space an obstacle, no seen free route leads to the goal")
            run.message = f"{run.message}; {note}" if run.message else note
        rec.replan_seconds = replanners[i].seconds
        rec.method, rec.iterations = replanners[i].method.name, int(replanners[i].iterations)
        rec.ranks = int(replanners[i].ranks)
        _summarise(run, obstacles)
    if not sc.multi:
        return RunResult(sc, runs)
    # Separation on the common output times (a vehicle whose run ended stays where it ended).
    n_rows = max(len(r.t) for r in runs)
    pos = []
    for r in runs:
        p = r.position
        if len(p) < n_rows:
            p = np.vstack([p, np.repeat(p[-1:], n_rows - len(p), axis=0)])
        pos.append(p[:, :dims] if dims == 2 else p)
    pairs = list(itertools.combinations(range(len(runs)), 2))
    separation = (np.column_stack([np.linalg.norm(pos[a] - pos[b], axis=1) for a, b in pairs]) if pairs
                  else np.zeros((n_rows, 0)))
    names = [s.vehicle.name for s in setups]
    _collisions(runs, pairs, separation, names, obstacles)
    replanning = {names[i]: {"rate": sensing.rate if i in sensed else setups[i].vehicle.replan_rate,
                             "replans": rp.replans,
                             "method": rp.method.name, "symbolic_analyses": rp.analyses,
                             "iterations": rp.iterations if rp.method.name == "multigrid" else None,
                             "ranks": rp.ranks,
                             "seconds": rp.seconds, "replan_seconds": rp.seconds / max(rp.replans, 1),
                             "cold_solve_seconds": rp.initial_plan.timings.solve,
                             "last_flat_cells": rp.last_flat_cells} for i, rp in replanners.items()}
    return RunResult(sc, runs, separation, [(names[a], names[b]) for a, b in pairs], replanning)


def _collisions(runs: list[Run], pairs: list[tuple[int, int]], separation: np.ndarray, names: list[str],
                obstacles: list) -> None:
    """Contract v2: two vehicles closer than the sum of their radii have collided; their status says so."""
    t = max((r.t for r in runs), key=len)
    for k, (a, b) in enumerate(pairs):
        limit = runs[a].setup.vehicle.radius + runs[b].setup.vehicle.radius
        hit = np.nonzero(separation[:, k] < limit)[0]
        if hit.size == 0:
            continue
        i = int(hit[0])
        for me, other in ((a, b), (b, a)):
            r = runs[me]
            if r.status == "failed":
                continue
            r.status = "collided"
            r.message = (f"collided with {names[other]}: separation {separation[i, k]:.4g} below the radii sum "
                         f"{limit:g} at t = {t[i]:g}")
            _summarise(r, obstacles)


__all__ = ["STATUSES", "Run", "RunResult", "VehicleSetup", "classify", "run", "setup_vehicle"]
