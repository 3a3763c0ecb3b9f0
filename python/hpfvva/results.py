"""The public API's typed results: frozen dataclasses holding the core's reports as plain Python data (numbers,
strings for the core's enums, read-only numpy arrays), taken once when a plan or a run ends. `Plan.result` is a
PlanResult and `Run.result` a SimulationResult; nothing outside the package needs `_core` to read them.
The field names are the C++ structs' (planner/planner.hpp, control/stepper.hpp)."""

from __future__ import annotations

import dataclasses
import typing
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np


def _array(v: Any) -> np.ndarray:
    a = np.array(v, dtype=float)
    a.flags.writeable = False
    return a


def typed(cls: type, obj: Any) -> Any:
    """An instance of the dataclass `cls` from an object with attributes of the same names (a core struct, or a
    result of the same fields): nested reports typed in turn, enums by name, sequences as read-only arrays."""
    if isinstance(obj, cls):
        return obj
    hints = typing.get_type_hints(cls)
    kw = {}
    for f in dataclasses.fields(cls):
        if not hasattr(obj, f.name) and f.default_factory is not dataclasses.MISSING:
            continue  # an optional report the source does not have (the core: no plant's own columns)
        v = getattr(obj, f.name)
        t = hints[f.name]
        if dataclasses.is_dataclass(t):
            v = typed(t, v)
        elif t is str:
            v = v.name if hasattr(v, "name") and not isinstance(v, str) else str(v)
        elif t is np.ndarray:
            v = _array(v)
        elif t in (float, int, bool):
            v = t(v)
        kw[f.name] = v
    return cls(**kw)


# ---- a run ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Barrier:
    """The barrier of eq. (15)-(18) over the run: K of eq. (17), the largest |Q| of eq. (14) met (of every control,
    and of the bounded ones), how often a bound was reached, and whether eq. (45) (K > max |Q|) held."""

    gain: float
    max_abs_q: float
    max_abs_q_bounded: float
    events: int
    condition_held: bool
    switches: int  # holds and releases
    held_inward_seconds: float  # time a control was held while its Q pointed into the box (0 when correct)
    gain_given: bool  # K from [controller] barrier_gain (else chosen after the run from the largest |Q| met)


@dataclass(frozen=True)
class IntegratorStats:
    """CVODE's counters over the run."""

    steps: int
    rhs_evals: int
    jac_evals: int
    jac_rhs_evals: int
    nonlinear_iterations: int
    error_test_fails: int
    reinits: int
    wall_seconds: float


@dataclass(frozen=True)
class SimulationResult:
    """One vehicle's integration: the rows of trajectory.csv (t, P, lambda, u, P_r_dot) and per row E_lambda of
    eq. (20), E_P of eq. (27), the distance to the target and the distance arrival is judged on; how it ended
    (`end`: "completed", "collided", "left_world", "diverged" or "failed", with `message`), the wind met (N x 3,
    empty without wind) and the control noise (N x m, empty without)."""

    t: np.ndarray
    rows: np.ndarray
    e_lambda: np.ndarray
    e_p: np.ndarray
    distance: np.ndarray
    arrival_distance: np.ndarray
    noise: np.ndarray
    wind: np.ndarray
    reference: np.ndarray  # the field's P_r_dot at each row (N x 3), before wind compensation and the stall floor
    end: str
    message: str
    t_final: float
    arrived: bool
    min_clearance: float
    collided_obstacle: int  # end "collided" with an obstacle: its index in [[world.obstacles]] (-1: none)
    barrier: Barrier
    integrator: IntegratorStats
    # An external plant's own measurements at each row, by name (a multirotor's actual roll, pitch, yaw, thrust);
    # empty for the model plant, whose actual controls are its commands.
    actual: Mapping[str, np.ndarray] = dataclasses.field(default_factory=lambda: MappingProxyType({}))

    def __repr__(self) -> str:
        return f"SimulationResult({self.end}, {len(self.t)} rows, t_final {self.t_final:g})"


# ---- a plan --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class KinematicPath:
    """Eq. (2)'s path, P' = -grad V from the start (ARKODE): its points, arc length s and status."""

    points: np.ndarray
    s: np.ndarray
    length: float
    status: str
    message: str
    min_clearance: float
    min_boundary_clearance: float
    steps: int
    rhs_evals: int


@dataclass(frozen=True)
class NodeCounts:
    cells: int
    free_cells: int
    reachable_cells: int
    goal_cells: int
    flat_cells: int
    unknowns: int


@dataclass(frozen=True)
class SolverReport:
    """The linear solve: "direct" (CHOLMOD) or "multigrid" (HYPRE), with its figures."""

    method: str
    iterations: int
    relative_residual: float
    ranks: int
    factor_nonzeros: float
    ordering: str
    levels: int
    deep_unknowns: int
    deep_multigrid_levels: int
    certified: bool = False
    certificate_iterations: int = 0
    classification_ranks: int = 1


@dataclass(frozen=True)
class DirectionalReport:
    """Eq. (3)'s fixed-point iteration ("none" without directional regions)."""

    status: str
    iterations: int
    nodes: int
    backward: int
    changed: int
    period: int
    change: float
    changed_lower: np.ndarray
    changed_upper: np.ndarray


@dataclass(frozen=True)
class DriftReport:
    status: str
    iterations: int
    change: float
    sigma_min: float
    sigma_max: float


@dataclass(frozen=True)
class PlanTimings:
    """Seconds spent in each stage."""

    assemble: float
    factor: float
    triangular: float
    solve: float
    path: float


@dataclass(frozen=True)
class PlanResult:
    """A plan: "reached" or "not_reached" (with `message`), the problem solved, the path and the solve's reports.
    The field itself is `Plan.field`."""

    status: str
    message: str
    problem: str
    points: np.ndarray
    path: KinematicPath
    nodes: NodeCounts
    solver: SolverReport
    directional: DirectionalReport
    drift: DriftReport
    timings: PlanTimings
    goal_radius: float
    start_radius: float
    margin: float
    start_connected: bool

    def __repr__(self) -> str:
        return f"PlanResult({self.problem}, {self.status}, path length {self.path.length:.4g})"
