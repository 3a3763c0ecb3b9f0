"""plan(): the planners of section II (eq. 1, 3, 4) and the kinematic path of eq. (2), from a scenario."""

from __future__ import annotations

import enum
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import _core, translate
from .results import PlanResult, typed
from .scenario import PLANNER_FIELDS, Flight, Scenario, error
from .translate import Prepared

# The core's node kinds (planner/grid.hpp) by name, for code that reads Field.kind.
NodeKind = enum.IntEnum("NodeKind", {k: int(v) for k, v in _core.planner.NodeKind.__members__.items()})
# What a sensing vehicle's known map holds of a node (planner/sensing.hpp), by name.
KnownState = enum.IntEnum("KnownState", {k: int(v) for k, v in _core.planner.KnownState.__members__.items()})


class Field:
    """A solved planner field, sampled anywhere in the world (every value from the core).

    ``potential`` is V on the nodes in the paper's convention (index order x, y[, z]); it rounds to 1 deep in
    a maze, where ``log_attraction`` = ln(1 - V) keeps the information the planner uses.
    """

    def __init__(self, core: Any, reference: Any, spec: Any, goal_radius: float):
        self.core = core
        self.reference = reference  # the core's HarmonicReference: P_r_dot
        self.spec = spec
        self.goal_radius = goal_radius
        grid = core.grid
        self.dims = grid.dims
        self.lower = np.asarray(grid.lower[: self.dims])
        self.upper = np.asarray(grid.upper[: self.dims])
        self.spacing = grid.spacing
        self.kind = core.kind()
        self.potential = core.potential()
        self.log_attraction = core.log_attraction()

    def __repr__(self) -> str:
        return f"Field({self.spec.type}, {' x '.join(map(str, self.kind.shape))} nodes, spacing {self.spacing:g})"

    @property
    def obstacle(self) -> np.ndarray:
        """Nodes marked as obstacle (the outer boundary included when it is an obstacle)."""
        return self.kind == NodeKind.obstacle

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
        """P_r_dot = speed * ramp * (-grad V / |grad V|) (N x 3), from the core; for 2-D worlds z is the
        altitude hold (at the points' z, or z = 0 for N x 2 points)."""
        pts = self._points(points)
        full = np.zeros((len(pts), 3))
        full[:, : pts.shape[1]] = pts
        out = self.reference.velocities(full)
        if pts.shape[1] < 3:
            out[:, 2] = 0.0  # no altitude given: no altitude hold
        return out

    def sample(self, points: np.ndarray) -> dict[str, np.ndarray]:
        """Everything at N points: direction, defined, reference_velocity, potential V and ln(1 - V)."""
        pts = self._points(points)
        log_w = self.core.log_attractions(np.ascontiguousarray(pts[:, : self.dims]))
        d, ok = self.direction(pts)
        return {"direction": d, "defined": ok, "reference_velocity": self.reference_velocity(pts),
                "potential": 1.0 - np.exp(log_w), "log_attraction": log_w}


@dataclass(repr=False)
class Plan:
    """A solved plan as plain data: the field, the path of eq. (2), the core's report."""

    scenario: Scenario
    flight: Flight
    field: Field
    result: PlanResult  # typed: the core's report, taken when the plan was solved
    path: np.ndarray  # N x dims
    arc_length: np.ndarray
    shapes: list
    forbidden: list = field(default_factory=list)
    settings: Any = None  # the _core.planner.PlannerSettings solved
    warnings: list[str] = field(default_factory=list)  # what the translation stage had to say (a strong wind)

    def __repr__(self) -> str:
        r = self.result
        return (f"Plan({self.scenario.title!r}, {r.problem}, {r.status}, path length {r.path.length:.4g}, "
                f"{r.nodes.cells} cells, {r.nodes.flat_cells} flat)")

    @property
    def status(self) -> str:
        return self.result.status

    @property
    def obstacles2d(self) -> Any:
        """A 2-D world's obstacles as polygons (hpfvva.route2d.Obstacles2D), or None: a 3-D world, or a field with
        forbidden regions (weighted), built once."""
        if "_obstacles2d" not in self.__dict__:
            from .route2d import Obstacles2D

            w = self.scenario.world
            self.__dict__["_obstacles2d"] = (Obstacles2D.from_world(w, self.result.margin)
                                             if w is not None and w.dims == 2 and not self.forbidden else None)
        return self.__dict__["_obstacles2d"]

    @property
    def route_report(self) -> Any:
        """The shortened route with how it was made (hpfvva.route2d.Route: points, clearance, exact, why),
        computed once. 2-D: the shortest path in the path's homotopy class at least the world's margin from every
        obstacle as given (hpfvva.route2d); where there is none, or in 3-D, the grid's shortening (hpfvva.shorten:
        every point's nearest grid node free)."""
        cached = self.__dict__.get("_route")
        if cached is None:
            from .route2d import shortened
            from .shorten import FreeSpace

            space = FreeSpace(self.field.obstacle, self.field.lower, self.field.spacing, self.field.dims)
            why = "a field with forbidden regions" if self.forbidden else ""
            cached = self.__dict__["_route"] = shortened(self.path, space, self.obstacles2d, why)
        return cached

    @property
    def route(self) -> np.ndarray:
        """The shortened route (M x dims, contract v3): route_report's points."""
        return self.route_report.points

    @property
    def route_length(self) -> float:
        from .shorten import length

        return length(self.route)

    def summary(self) -> dict[str, Any]:
        from .outputs import plan_summary

        return plan_summary(self)

    def write(self, out: str | os.PathLike, plots: bool = True, view: bool = True, audit: list | None = None) -> Path:
        """field.npz, path.csv, plan.png, view.html (unless view is False) and summary.json into out
        (outputs.write_plan; `audit`: a list that gathers the figures' defects, figure_audit)."""
        from .outputs import write_plan

        return write_plan(self, Path(out), plots=plots, view=view, audit=audit)


def plan(scenario: Scenario, vehicle: int = 0) -> Plan:
    """Solve the scenario's planner field (eq. 1, 3 or 4) and trace the kinematic path (eq. 2) from the vehicle.
    The scenario is checked against the core first (it may have changed since it was loaded)."""
    return solve(translate.prepare(scenario), vehicle)


def solve(prepared: Prepared, vehicle: int = 0) -> Plan:
    """plan() of a prepared scenario (translate.prepare): the core's planner on the vehicle's settings."""
    scenario = prepared.scenario
    pv = prepared.vehicles[vehicle]
    flight = pv.flight
    spec = flight.field
    if spec.type not in PLANNER_FIELDS:
        raise error(scenario.path, flight.field_table, "type",
                    f"`plan` needs a harmonic, drift, directional or weighted field, got {spec.type!r}")
    st = pv.planner
    with translate.keyed(scenario, flight):
        result = _core.planner.plan(st)
    reference = translate.harmonic_reference(flight, result.field, result.goal_radius, prepared.known_wind)
    return Plan(scenario=scenario, flight=flight, field=Field(result.field, reference, spec, result.goal_radius),
                result=typed(PlanResult, result), path=np.asarray(result.points), arc_length=np.asarray(result.path.s),
                shapes=list(st.obstacles), forbidden=list(st.forbidden), settings=st, warnings=prepared.warnings)


class ShippedPlan:
    """A plan reduced to what a run needs, picklable: the core field (its own pickle), the path, the summary and
    the goal radius. hpfvva.sweep solves a field once in the calling process and ships one of these to every
    worker (processes or a Dask cluster); for_flight() gives the Plan-like object a run uses, with the reference
    velocity built from that run's own [field] speed and altitude keys."""

    def __init__(self, p: Plan):
        self.core = p.field.core
        self.goal_radius = p.field.goal_radius
        self.path = np.asarray(p.path)
        self.arc_length = np.asarray(p.arc_length)
        self._summary = p.summary()
        self.status = p.status

    def summary(self) -> dict[str, Any]:
        return self._summary

    def for_flight(self, flight: Flight, known_wind: Any = None) -> ShippedPlan:
        import copy

        out = copy.copy(self)
        out.flight = flight
        reference = translate.harmonic_reference(flight, self.core, self.goal_radius, known_wind)
        out.field = Field(self.core, reference, flight.field, self.goal_radius)
        return out


__all__ = ["Field", "KnownState", "NodeKind", "Plan", "ShippedPlan", "plan", "solve"]
