"""The harmonic planner from Python: eq. (1)-(2) on a scenario's world."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from . import _core
from .errors import ScenarioError
from .outputs import write_csv, write_json, write_npz
from .scenario import FieldSpec, Scenario, World, build_shapes


def available_memory() -> float:
    """Bytes of memory available to a new allocation (MemAvailable), or +inf when unknown."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024.0
    except OSError:
        pass
    return math.inf


def check_grid_memory(scenario: Scenario) -> float:
    """Refuse, before allocating anything, a grid whose planning would not fit in memory."""
    world = scenario.world
    shape = list(world.shape()) + [1] * (3 - world.dims)
    need = _core.estimate_plan_memory(world.dims, shape)
    have = available_memory()
    limit = float(os.environ.get("HPFVVA_MEMORY_LIMIT", "0") or 0) or 0.8 * have
    if need > limit:
        dims = " x ".join(str(n) for n in world.shape())
        raise scenario.error("world", "resolution",
                             f"a grid of {dims} nodes would need about {need / 2**30:.1f} GiB to plan, more than the "
                             f"{limit / 2**30:.1f} GiB available; coarsen the resolution")
    return need


def fitness_map(world: World, spec: FieldSpec) -> tuple[np.ndarray, list]:
    """beta at every node (eq. 4), and the beta = 0 parts as shapes that the path may never enter."""
    from .scenario import World as _World

    axes = [world.lower[k] + world.resolution * np.arange(n) for k, n in enumerate(world.shape())]
    pts = np.stack([a.ravel() for a in np.meshgrid(*axes, indexing="ij")], axis=1)
    beta = np.full(len(pts), spec.extra["default_fitness"])
    forbidden = []
    img = spec.extra["fitness_image"]
    if img is not None:
        rows, cols = img.shape
        c = np.clip(np.floor((pts[:, 0] - world.lower[0]) / (world.upper[0] - world.lower[0]) * cols), 0, cols - 1)
        r = np.clip(np.floor((world.upper[1] - pts[:, 1]) / (world.upper[1] - world.lower[1]) * rows), 0, rows - 1)
        beta = img[r.astype(int), c.astype(int)].astype(float)
        if np.any(img == 0.0):
            forbidden.append(_core.ImageShape(world.dims, (img == 0.0).astype(np.uint8), world.lower[0], world.upper[0],
                                              world.lower[1], world.upper[1],
                                              world.lower[2] if world.dims == 3 else 0.0,
                                              world.upper[2] if world.dims == 3 else 0.0))
    regions = spec.extra["fitness_regions"]
    if regions:
        shapes = build_shapes(_World(dims=world.dims, lower=world.lower, upper=world.upper,
                                     resolution=world.resolution, obstacles=[ob for ob, _ in regions]))
        for shape, (_, value) in zip(shapes, regions, strict=True):
            inside = _core.signed_distances([shape], np.ascontiguousarray(pts)) <= 0.0
            beta[inside] = value
            if value == 0.0:
                forbidden.append(shape)
    return beta, forbidden


def _grid(world: World) -> _core.Grid:
    lo = [0.0, 0.0, 0.0]
    hi = [0.0, 0.0, 0.0]
    lo[: world.dims] = world.lower.tolist()
    hi[: world.dims] = world.upper.tolist()
    return _core.Grid.from_box(world.dims, lo, hi, world.resolution)


def _pad3(v: np.ndarray) -> list[float]:
    out = [0.0, 0.0, 0.0]
    out[: len(v)] = [float(x) for x in v]
    return out


class Field:
    """A solved harmonic reference field, sampled anywhere in the world.

    ``potential`` is V on the nodes in the paper's convention (index order x, y[, z]); it rounds to 1
    deep in a maze, where ``log_attraction`` = ln(1 - V) keeps the information the planner uses.
    """

    def __init__(self, core: _core.HarmonicField, spec: FieldSpec, world: World, start: np.ndarray,
                 goal_radius: float):
        self.core = core
        self.spec = spec
        self.world = world
        self.goal_radius = goal_radius
        self.altitude = spec.altitude if spec.altitude is not None else float(start[2])
        grid = core.grid
        self.dims = grid.dims
        self.lower = np.asarray(grid.lower[: self.dims])
        self.upper = np.asarray(grid.upper[: self.dims])
        self.spacing = grid.spacing
        self.kind = core.kind()
        self.potential = core.potential()
        self.log_attraction = core.log_attraction()

    @property
    def obstacle(self) -> np.ndarray:
        """Nodes marked as obstacle (the outer boundary included when it is an obstacle)."""
        return self.kind == 1

    def node_coordinates(self) -> list[np.ndarray]:
        return [self.lower[k] + self.spacing * np.arange(n) for k, n in enumerate(self.kind.shape)]

    def _points(self, points: np.ndarray) -> np.ndarray:
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        if pts.shape[1] not in (self.dims, 3):
            raise ValueError(f"points must have {self.dims} or 3 columns")
        return np.ascontiguousarray(pts)

    def direction(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Unit vectors of -grad V (N x dims) and whether each is defined."""
        pts = self._points(points)
        return self.core.directions(np.ascontiguousarray(pts[:, : self.dims]))

    def reference_velocity(self, points: np.ndarray) -> np.ndarray:
        """P_r_dot = speed * ramp * (-grad V / |grad V|) (N x 3); for 2-D worlds z is the altitude hold."""
        pts = self._points(points)
        d, ok = self.direction(pts)
        goal = self.spec.goal
        dist = np.linalg.norm(pts[:, : self.dims] - goal[None, :], axis=1)
        slow = self.spec.slow_radius
        ramp = np.minimum(1.0, dist / slow) if slow > 0 else np.ones_like(dist)
        out = np.zeros((pts.shape[0], 3))
        out[:, : self.dims] = self.spec.speed * ramp[:, None] * d * ok[:, None]
        if self.dims == 2 and pts.shape[1] == 3:
            out[:, 2] = self.spec.altitude_gain * (self.altitude - pts[:, 2])
        return out

    def sample(self, points: np.ndarray) -> dict[str, np.ndarray]:
        """Everything at N points: direction, defined, reference_velocity, potential V and ln(1 - V)."""
        pts = self._points(points)
        value, _grad, expo = self.core.gradients(np.ascontiguousarray(pts[:, : self.dims]))
        with np.errstate(divide="ignore", invalid="ignore"):
            log_w = np.where(value > 0, np.log(np.where(value > 0, value, 1.0)) + 256.0 * expo * math.log(2.0),
                             -np.inf)
        d, ok = self.direction(pts)
        return {"direction": d, "defined": ok, "reference_velocity": self.reference_velocity(pts),
                "potential": 1.0 - np.exp(log_w), "log_attraction": log_w}


@dataclass
class Plan:
    scenario: Scenario
    field: Field
    result: Any  # _core.PlanResult
    path: np.ndarray  # N x dims
    arc_length: np.ndarray
    shapes: list
    forbidden: list

    @property
    def status(self) -> str:
        return self.result.status

    def summary(self) -> dict[str, Any]:
        r = self.result
        world = self.scenario.world
        spec = self.field.spec
        final = self.path[-1]
        has_obstacles = bool(world.obstacles) or bool(self.forbidden)
        return {
            "name": self.scenario.name,
            "status": r.status,
            "message": r.message or None,
            "path_status": r.path.status,
            "path_length": r.path.length,
            "final_distance": float(np.linalg.norm(final - spec.goal)),
            "min_clearance": r.path.min_clearance if has_obstacles else None,
            "min_boundary_clearance": r.path.min_boundary_clearance,
            "cells": r.cells,
            "free_cells": r.free_cells,
            "reachable_cells": r.reachable_cells,
            "goal_cells": r.goal_cells,
            "flat_cells": r.flat_cells,
            "solve_seconds": r.solve_seconds,
            "formulation": spec.formulation,
            "grid": {"dims": world.dims, "shape": list(world.shape()), "spacing": world.resolution,
                     "boundary": world.boundary, "margin": r.margin},
            "start": self.path[0].tolist(),
            "goal": spec.goal.tolist(),
            "goal_radius": r.goal_radius,
            "solver": {"unknowns": r.unknowns, "factor_nonzeros": r.factor_nonzeros, "ordering": r.ordering,
                       "levels": r.levels, "deep_unknowns": r.deep_unknowns,
                       "min_log_attraction": _min_finite(self.field.log_attraction[self.field.kind == 0])},
            "directional": None if not r.directional_status else {
                "status": r.directional_status, "iterations": r.directional_iterations,
                "region_nodes": r.directional_nodes, "backward_nodes": r.directional_backward,
                "changed_nodes": r.directional_changed, "cycle_period": r.directional_period or None,
                "final_change": r.directional_change, "sigma_forward": spec.extra.get("sigma_forward"),
                "sigma_backward": spec.extra.get("sigma_backward")},
            "weighted": None if spec.type != "weighted" else {
                "start_radius": spec.extra["start_radius"] or 2 * world.resolution,
                "default_fitness": spec.extra["default_fitness"],
                "excluded_cells": int(np.sum(self.field.kind == 4)),
                "fitness_image": spec.extra["fitness_image"] is not None,
                "fitness_regions": len(spec.extra["fitness_regions"])},
            "timings": {"assemble": r.assemble_seconds, "factor": r.factor_seconds,
                        "triangular": r.triangular_seconds, "path": r.path_seconds},
            "integrator": {"method": "ARKODE ERK Dormand-Prince 5(4)", "steps": r.path.steps,
                           "rhs_evals": r.path.rhs_evals, "points": int(self.path.shape[0])},
        }

    def write(self, out: str | os.PathLike, plots: bool = True) -> Path:
        """Write field.npz, path.csv, plan.png and summary.json into out (each file atomically)."""
        out = Path(out)
        fig = None
        if plots:
            from .plotting import plan_figure

            fig = plan_figure(self)
        f = self.field
        arrays = {
            "potential": f.potential,
            "obstacle": f.obstacle,
            "lower": f.lower,
            "upper": f.upper,
            "spacing": np.float64(f.spacing),
            "kind": f.kind,
            "log_attraction": f.log_attraction,
            "goal": self.field.spec.goal,
            "start": self.path[0],
        }
        header = ["t", "x", "y"] + (["z"] if f.dims == 3 else [])
        rows = np.column_stack([self.arc_length, self.path])
        summary = self.summary()
        out.mkdir(parents=True, exist_ok=True)
        write_npz(out / "field.npz", **arrays)
        write_csv(out / "path.csv", header, rows)
        if fig is not None:
            from .outputs import write_figure

            write_figure(out / "plan.png", fig)
            import matplotlib.pyplot as plt

            plt.close(fig)
        write_json(out / "summary.json", summary)
        return out


def _min_finite(a: np.ndarray) -> float | None:
    a = a[np.isfinite(a)]
    return float(a.min()) if a.size else None


def planner_settings(scenario: Scenario, vehicle: int = 0) -> _core.PlannerSettings:
    """The C++ planner's settings for one vehicle of the scenario (its field must be a planner field)."""
    veh = scenario.vehicles[vehicle]
    spec = veh.field
    world = scenario.world
    grid = _grid(world)
    shapes = build_shapes(world)
    st = _core.PlannerSettings()
    st.grid = grid
    st.open_boundary = world.boundary == "open"
    st.obstacles = shapes
    start = veh.position[: world.dims]
    st.start = _pad3(start)
    st.goal = _pad3(spec.goal)
    st.goal_radius = spec.goal_radius or 0.0
    st.formulation = spec.formulation
    if world.margin is not None:
        st.margin = world.margin
    if spec.type == "directional":
        from .scenario import World as _World

        region_world = _World(dims=world.dims, lower=world.lower, upper=world.upper, resolution=world.resolution,
                              obstacles=[ob for ob, _ in spec.extra["regions"]])
        st.regions = [_core.DirectionalRegion(shape, _pad3(d))
                      for shape, (_, d) in zip(build_shapes(region_world), spec.extra["regions"], strict=True)]
        st.sigma_forward = spec.extra["sigma_forward"]
        st.sigma_backward = spec.extra["sigma_backward"]
    if spec.type == "weighted":
        beta, forbidden = fitness_map(world, spec)
        st.fitness = beta
        st.forbidden = forbidden
        st.start_radius = spec.extra["start_radius"] or 0.0
    return st


def plan(scenario: Scenario, vehicle: int = 0) -> Plan:
    """Solve the scenario's harmonic field (eq. 1) and trace the kinematic path (eq. 2) from the vehicle."""
    veh = scenario.vehicles[vehicle]
    spec = veh.field
    table = "field" if veh.table == "vehicle" else f"{veh.table}.field"
    if spec is None or spec.type not in ("harmonic", "directional", "weighted"):
        raise scenario.error(table, "type", f"`plan` needs a harmonic, directional or weighted field, got "
                                            f"{spec.type if spec else None!r}")
    world = scenario.world
    check_grid_memory(scenario)
    st = planner_settings(scenario, vehicle)
    shapes = list(st.obstacles)
    try:
        result = _core.plan(st)
    except ValueError as exc:
        key = "goal" if "goal" in str(exc) else "position"
        where = table if key == "goal" else veh.table
        raise scenario.error(where, key, str(exc)) from None
    field = Field(result.field, spec, world, veh.position, result.goal_radius)
    return Plan(scenario=scenario, field=field, result=result, path=np.asarray(result.points),
                arc_length=np.asarray(result.path.s), shapes=shapes, forbidden=list(st.forbidden))


__all__ = ["Field", "Plan", "plan", "check_grid_memory", "ScenarioError"]
