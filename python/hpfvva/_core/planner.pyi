"""
Eq. (1)-(4): problems, solver, field, kinematic path (planner/)
"""
from __future__ import annotations
import collections.abc
import hpfvva._core.geometry
import numpy
import numpy.typing
import typing
__all__: list[str] = ['DirectionalRegion', 'DirectionalReport', 'DirectionalStatus', 'DriftReport', 'Formulation', 'HarmonicField', 'KinematicPath', 'KnownMap', 'KnownState', 'MULTIGRID_UNKNOWNS_2D', 'MULTIGRID_UNKNOWNS_3D', 'MultigridSolver', 'NodeCounts', 'NodeKind', 'PathSettings', 'PathStatus', 'PlanResult', 'PlanStatus', 'PlanTimings', 'PlannerSettings', 'ProblemType', 'Replanner', 'SensorSettings', 'SolverMethod', 'SolverReport', 'assemble_laplacian', 'chooses_multigrid', 'default_margin', 'integrate_path', 'mpi_first_refusal', 'mpi_world', 'path_from', 'plan', 'polyline_distances', 'solve_laplacian']
class ProblemType:
    """
    Eq. (1) harmonic, eq. (3) directional, eq. (4) weighted, the drift planner
    
    Members:
    
      harmonic
    
      directional
    
      weighted
    
      drift
    """
    __members__: typing.ClassVar[dict[str, ProblemType]]
    directional: typing.ClassVar[ProblemType]
    drift: typing.ClassVar[ProblemType]
    harmonic: typing.ClassVar[ProblemType]
    weighted: typing.ClassVar[ProblemType]
    @typing.overload
    def __eq__(self, other: ProblemType) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: ProblemType) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class Formulation:
    """
    Members:
    
      scaled
    
      direct
    """
    __members__: typing.ClassVar[dict[str, Formulation]]
    direct: typing.ClassVar[Formulation]
    scaled: typing.ClassVar[Formulation]
    @typing.overload
    def __eq__(self, other: Formulation) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: Formulation) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class SolverMethod:
    """
    Members:
    
      automatic
    
      direct
    
      multigrid
    """
    __members__: typing.ClassVar[dict[str, SolverMethod]]
    automatic: typing.ClassVar[SolverMethod]
    direct: typing.ClassVar[SolverMethod]
    multigrid: typing.ClassVar[SolverMethod]
    @typing.overload
    def __eq__(self, other: SolverMethod) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: SolverMethod) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class PlanStatus:
    """
    Members:
    
      reached
    
      not_reached
    """
    __members__: typing.ClassVar[dict[str, PlanStatus]]
    not_reached: typing.ClassVar[PlanStatus]
    reached: typing.ClassVar[PlanStatus]
    @typing.overload
    def __eq__(self, other: PlanStatus) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: PlanStatus) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class PathStatus:
    """
    Members:
    
      reached
    
      stalled
    
      collided
    
      left_world
    
      length_limit
    
      failed
    
      unreachable
    """
    __members__: typing.ClassVar[dict[str, PathStatus]]
    collided: typing.ClassVar[PathStatus]
    failed: typing.ClassVar[PathStatus]
    left_world: typing.ClassVar[PathStatus]
    length_limit: typing.ClassVar[PathStatus]
    reached: typing.ClassVar[PathStatus]
    stalled: typing.ClassVar[PathStatus]
    unreachable: typing.ClassVar[PathStatus]
    @typing.overload
    def __eq__(self, other: PathStatus) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: PathStatus) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class DirectionalStatus:
    """
    Members:
    
      none
    
      settled
    
      cycle
    
      not_settled
    """
    __members__: typing.ClassVar[dict[str, DirectionalStatus]]
    cycle: typing.ClassVar[DirectionalStatus]
    none: typing.ClassVar[DirectionalStatus]
    not_settled: typing.ClassVar[DirectionalStatus]
    settled: typing.ClassVar[DirectionalStatus]
    @typing.overload
    def __eq__(self, other: DirectionalStatus) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: DirectionalStatus) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class NodeKind:
    """
    Node kinds of HarmonicField.kind()
    
    Members:
    
      free
    
      obstacle
    
      goal
    
      unreached
    
      excluded
    
      start
    """
    __members__: typing.ClassVar[dict[str, NodeKind]]
    excluded: typing.ClassVar[NodeKind]
    free: typing.ClassVar[NodeKind]
    goal: typing.ClassVar[NodeKind]
    obstacle: typing.ClassVar[NodeKind]
    start: typing.ClassVar[NodeKind]
    unreached: typing.ClassVar[NodeKind]
    @typing.overload
    def __eq__(self, other: NodeKind) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.SupportsInt | typing.SupportsIndex) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: NodeKind) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.SupportsInt | typing.SupportsIndex) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class PathSettings:
    def __init__(self) -> None:
        ...
    @property
    def atol(self) -> float:
        ...
    @atol.setter
    def atol(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_length(self) -> float:
        ...
    @max_length.setter
    def max_length(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_steps(self) -> int:
        ...
    @max_steps.setter
    def max_steps(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def output_spacing(self) -> float:
        ...
    @output_spacing.setter
    def output_spacing(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def rtol(self) -> float:
        ...
    @rtol.setter
    def rtol(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class DirectionalRegion:
    def __init__(self, shape: hpfvva._core.geometry.Shape, direction: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(3)"]) -> None:
        ...
    @property
    def direction(self) -> typing.Annotated[list[float], "FixedSize(3)"]:
        ...
    @property
    def shape(self) -> hpfvva._core.geometry.Shape:
        ...
class PlannerSettings:
    """
    Defaults are the C++ constructor's.
    """
    certify: bool
    certify_always: bool
    compute_path: bool
    drift: bool
    formulation: Formulation
    grid: hpfvva._core.geometry.Grid
    method: SolverMethod
    open_boundary: bool
    path: PathSettings
    sensed: bool
    def __copy__(self) -> PlannerSettings:
        ...
    def __init__(self) -> None:
        ...
    @property
    def certificate_tolerance(self) -> float:
        ...
    @certificate_tolerance.setter
    def certificate_tolerance(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def certified_accuracy(self) -> float:
        ...
    @certified_accuracy.setter
    def certified_accuracy(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def drift_gain(self) -> float:
        ...
    @drift_gain.setter
    def drift_gain(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def drift_speed(self) -> float:
        ...
    @drift_speed.setter
    def drift_speed(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def drift_tolerance(self) -> float:
        ...
    @drift_tolerance.setter
    def drift_tolerance(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def drift_wind(self) -> list[float]:
        ...
    @drift_wind.setter
    def drift_wind(self, arg0: collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex]) -> None:
        ...
    @property
    def fitness(self) -> list[float]:
        ...
    @fitness.setter
    def fitness(self, arg0: collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex]) -> None:
        ...
    @property
    def flat_tolerance(self) -> float:
        ...
    @flat_tolerance.setter
    def flat_tolerance(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def forbidden(self) -> list[hpfvva._core.geometry.Shape]:
        ...
    @forbidden.setter
    def forbidden(self, arg1: collections.abc.Sequence[hpfvva._core.geometry.Shape]) -> None:
        ...
    @property
    def goal(self) -> typing.Annotated[list[float], "FixedSize(3)"]:
        ...
    @goal.setter
    def goal(self, arg0: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(3)"]) -> None:
        ...
    @property
    def goal_radius(self) -> float:
        ...
    @goal_radius.setter
    def goal_radius(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def margin(self) -> float:
        ...
    @margin.setter
    def margin(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_directional_iterations(self) -> int:
        ...
    @max_directional_iterations.setter
    def max_directional_iterations(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def max_drift_iterations(self) -> int:
        ...
    @max_drift_iterations.setter
    def max_drift_iterations(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def max_iterations(self) -> int:
        ...
    @max_iterations.setter
    def max_iterations(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def obstacles(self) -> list[hpfvva._core.geometry.Shape]:
        ...
    @obstacles.setter
    def obstacles(self, arg1: collections.abc.Sequence[hpfvva._core.geometry.Shape]) -> None:
        ...
    @property
    def regions(self) -> list[DirectionalRegion]:
        ...
    @regions.setter
    def regions(self, arg0: collections.abc.Sequence[DirectionalRegion]) -> None:
        ...
    @property
    def sigma_backward(self) -> float:
        ...
    @sigma_backward.setter
    def sigma_backward(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def sigma_forward(self) -> float:
        ...
    @sigma_forward.setter
    def sigma_forward(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def start(self) -> typing.Annotated[list[float], "FixedSize(3)"]:
        ...
    @start.setter
    def start(self, arg0: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(3)"]) -> None:
        ...
    @property
    def start_radius(self) -> float:
        ...
    @start_radius.setter
    def start_radius(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def tolerance(self) -> float:
        ...
    @tolerance.setter
    def tolerance(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class HarmonicField:
    def __getstate__(self) -> tuple[int, typing.Annotated[list[float], "FixedSize(3)"], typing.Annotated[list[float], "FixedSize(3)"], float, numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.int64], numpy.typing.NDArray[numpy.uint8], bool, bool, typing.Annotated[list[float], "FixedSize(3)"], float, typing.Annotated[list[float], "FixedSize(3)"], numpy.typing.NDArray[numpy.float64]]:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, arg0: tuple) -> None:
        ...
    def directions(self, points: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> tuple[numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.bool]]:
        """
        Unit vectors of -grad V at N points (N x dims) and whether each is defined.
        """
    def kind(self) -> numpy.typing.NDArray[numpy.uint8]:
        """
        NodeKind per node (uint8).
        """
    def log_attraction(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        ln(1 - V) at every node; -inf where 1 - V = 0.
        """
    def log_attractions(self, points: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> numpy.typing.NDArray[numpy.float64]:
        """
        Interpolated ln W = ln(1 - V) at N points (-inf where W = 0).
        """
    def potential(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        V = 1 - W at every node, in the paper's convention (index order x, y[, z]).
        """
    @property
    def grid(self) -> hpfvva._core.geometry.Grid:
        ...
    @property
    def open_boundary(self) -> bool:
        ...
class KinematicPath:
    @property
    def length(self) -> float:
        ...
    @property
    def message(self) -> str:
        ...
    @property
    def min_boundary_clearance(self) -> float:
        ...
    @property
    def min_clearance(self) -> float:
        ...
    @property
    def points(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        The stored points (N x 3; z is 0 on a 2-D world).
        """
    @property
    def rhs_evals(self) -> int:
        ...
    @property
    def s(self) -> list[float]:
        ...
    @property
    def status(self) -> PathStatus:
        ...
    @property
    def steps(self) -> int:
        ...
class NodeCounts:
    @property
    def cells(self) -> int:
        ...
    @property
    def flat_cells(self) -> int:
        ...
    @property
    def free_cells(self) -> int:
        ...
    @property
    def goal_cells(self) -> int:
        ...
    @property
    def reachable_cells(self) -> int:
        ...
    @property
    def unknowns(self) -> int:
        ...
class SolverReport:
    @property
    def certificate_iterations(self) -> int:
        ...
    @property
    def certified(self) -> bool:
        ...
    @property
    def classification_ranks(self) -> int:
        ...
    @property
    def deep_multigrid_levels(self) -> int:
        ...
    @property
    def deep_unknowns(self) -> int:
        ...
    @property
    def factor_nonzeros(self) -> float:
        ...
    @property
    def iterations(self) -> int:
        ...
    @property
    def levels(self) -> int:
        ...
    @property
    def method(self) -> SolverMethod:
        ...
    @property
    def ordering(self) -> str:
        ...
    @property
    def ranks(self) -> int:
        ...
    @property
    def relative_residual(self) -> float:
        ...
class DriftReport:
    @property
    def change(self) -> float:
        ...
    @property
    def iterations(self) -> int:
        ...
    @property
    def sigma_max(self) -> float:
        ...
    @property
    def sigma_min(self) -> float:
        ...
    @property
    def status(self) -> DirectionalStatus:
        ...
class DirectionalReport:
    @property
    def backward(self) -> int:
        ...
    @property
    def change(self) -> float:
        ...
    @property
    def changed(self) -> int:
        ...
    @property
    def changed_lower(self) -> typing.Annotated[list[float], "FixedSize(3)"]:
        ...
    @property
    def changed_upper(self) -> typing.Annotated[list[float], "FixedSize(3)"]:
        ...
    @property
    def iterations(self) -> int:
        ...
    @property
    def nodes(self) -> int:
        ...
    @property
    def period(self) -> int:
        ...
    @property
    def status(self) -> DirectionalStatus:
        ...
class PlanTimings:
    @property
    def assemble(self) -> float:
        ...
    @property
    def factor(self) -> float:
        ...
    @property
    def path(self) -> float:
        ...
    @property
    def solve(self) -> float:
        ...
    @property
    def triangular(self) -> float:
        ...
class PlanResult:
    def __repr__(self) -> str:
        ...
    @property
    def directional(self) -> DirectionalReport:
        ...
    @property
    def drift(self) -> DriftReport:
        ...
    @property
    def field(self) -> HarmonicField:
        ...
    @property
    def goal_radius(self) -> float:
        ...
    @property
    def margin(self) -> float:
        ...
    @property
    def message(self) -> str:
        ...
    @property
    def nodes(self) -> NodeCounts:
        ...
    @property
    def path(self) -> KinematicPath:
        ...
    @property
    def points(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
    @property
    def problem(self) -> ProblemType:
        ...
    @property
    def solver(self) -> SolverReport:
        ...
    @property
    def start_connected(self) -> bool:
        ...
    @property
    def start_radius(self) -> float:
        ...
    @property
    def status(self) -> PlanStatus:
        ...
    @property
    def timings(self) -> PlanTimings:
        ...
class Replanner:
    def __init__(self, settings: PlannerSettings) -> None:
        ...
    def replan(self, centers: collections.abc.Sequence[typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(3)"]], radii: collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], blocked: typing.Annotated[numpy.typing.ArrayLike, numpy.uint8] | None = None) -> HarmonicField:
        """
        The field with these spheres, and the nodes flagged in `blocked` (one per node), as obstacles (direct: a refactorization; multigrid: a warm-started solve).
        """
    @property
    def analyses(self) -> int:
        ...
    @property
    def goal_radius(self) -> float:
        ...
    @property
    def initial_plan(self) -> PlanResult:
        ...
    @property
    def iterations(self) -> int:
        ...
    @property
    def last_flat_cells(self) -> int:
        ...
    @property
    def method(self) -> SolverMethod:
        ...
    @property
    def ranks(self) -> int:
        """
        MPI ranks the replans are split over (mpiexec -n N)
        """
    @property
    def replans(self) -> int:
        ...
    @property
    def seconds(self) -> float:
        ...
class MultigridSolver:
    """
    HYPRE's PFMG-preconditioned CG on the planner's stencil over one grid (planner/multigrid.hpp); under mpiexec -n N its calls are collective over the N ranks.
    """
    def __init__(self, grid: hpfvva._core.geometry.Grid, tolerance: typing.SupportsFloat | typing.SupportsIndex = 1e-10, max_iterations: typing.SupportsInt | typing.SupportsIndex = 500) -> None:
        ...
    def apply(self, v: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> tuple[numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64]]:
        """
        (out, magnitude): the operator's row sums sum_j w_ij (v_i - v_j) at every free node (0 at Dirichlet nodes) and sum_j w_ij (|v_i| + |v_j|), whose 16 eps bounds the rounding of out.
        """
    def certify(self, values: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], x: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], tolerance: typing.SupportsFloat | typing.SupportsIndex = 0.01, accuracy: typing.SupportsFloat | typing.SupportsIndex = 0.001) -> typing.Any:
        """
        The certificate of docs/planner.md for a solution x of this operator with the Dirichlet nodes at `values`: {bound (|W - x| <= bound at every node, W the exact solution; None when no certificate was found), resolved (the free nodes with a usable certified direction), iterations, scale, repaired}.
        """
    def set_operator(self, dirichlet: typing.Annotated[numpy.typing.ArrayLike, numpy.uint8], open_boundary: bool = False) -> None:
        """
        The Laplacian with identity rows at the nodes flagged in `dirichlet` (one per node), and its multigrid set-up.
        """
    def solve(self, values: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> numpy.typing.NDArray[numpy.float64]:
        """
        The solution with the Dirichlet nodes at `values` (one per node), from zero; RuntimeError when CG does not reach the tolerance.
        """
    def solve_source(self, source: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], tolerance: typing.SupportsFloat | typing.SupportsIndex) -> numpy.typing.NDArray[numpy.float64]:
        """
        y with (A y) = source at the free nodes and 0 at the Dirichlet nodes, by CG from zero on the same hierarchy, to `tolerance` or the iteration limit (never raises for a CG that stopped short: see converged).
        """
    @property
    def converged(self) -> bool:
        """
        whether the last solve reached its tolerance
        """
    @property
    def iterations(self) -> int:
        """
        CG iterations of the last solve
        """
    @property
    def ranks(self) -> int:
        ...
    @property
    def relative_residual(self) -> float:
        """
        ||b - A x|| / ||b|| at the end of the last solve
        """
class KnownState:
    """
    What a known map holds of a node (KnownMap.state).
    
    Members:
    
      unseen
    
      seen_free
    
      seen_occupied
    """
    __members__: typing.ClassVar[dict[str, KnownState]]
    seen_free: typing.ClassVar[KnownState]
    seen_occupied: typing.ClassVar[KnownState]
    unseen: typing.ClassVar[KnownState]
    @typing.overload
    def __eq__(self, other: KnownState) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.SupportsInt | typing.SupportsIndex) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: KnownState) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.SupportsInt | typing.SupportsIndex) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class SensorSettings:
    """
    Defaults are the C++ constructor's.
    """
    def __init__(self) -> None:
        ...
    @property
    def fov(self) -> float:
        ...
    @fov.setter
    def fov(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def range(self) -> float:
        ...
    @range.setter
    def range(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class KnownMap:
    """
    What a sensing vehicle has seen of the grid's nodes.
    """
    def __init__(self, grid: hpfvva._core.geometry.Grid, truth: typing.Annotated[numpy.typing.ArrayLike, numpy.uint8]) -> None:
        ...
    def blocked(self, unknown_is_obstacle: bool) -> numpy.typing.NDArray[numpy.uint8]:
        """
        The planner's extra obstacle nodes (flat, one per node).
        """
    def sense(self, position: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(3)"], heading: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(3)"], settings: SensorSettings, t: typing.SupportsFloat | typing.SupportsIndex) -> tuple[int, int, int]:
        """
        Look from position along heading at time t: (nodes that became known, of them occupied, free).
        """
    @property
    def grid(self) -> hpfvva._core.geometry.Grid:
        ...
    @property
    def known(self) -> int:
        ...
    @property
    def known_fraction(self) -> float:
        ...
    @property
    def seen_time(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        Per node: the time it became known (-1: never).
        """
    @property
    def state(self) -> numpy.typing.NDArray[numpy.uint8]:
        """
        Per node: 0 unseen, 1 seen free, 2 seen occupied (the grid's shape).
        """
    @property
    def truth(self) -> numpy.typing.NDArray[numpy.uint8]:
        ...
def assemble_laplacian(grid: hpfvva._core.geometry.Grid, dirichlet: typing.Annotated[numpy.typing.ArrayLike, numpy.uint8], open_boundary: bool = False) -> tuple[numpy.ndarray, numpy.ndarray, numpy.ndarray, numpy.ndarray]:
    """
    Upper triangle (CSC: colptr, rowind, values) of the stencil matrix over the non-Dirichlet nodes, and their node ids.
    """
def chooses_multigrid(method: SolverMethod, formulation: Formulation, dims: typing.SupportsInt | typing.SupportsIndex, unknowns: typing.SupportsInt | typing.SupportsIndex, sensed: bool = False) -> bool:
    """
    Whether plan() solves a problem of this many unknowns by multigrid (sensed: replanned on what a sensor sees).
    """
def default_margin(grid: hpfvva._core.geometry.Grid) -> float:
    ...
def integrate_path(field: HarmonicField, obstacles: collections.abc.Sequence[hpfvva._core.geometry.Shape], start: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(3)"], goal: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(3)"], goal_radius: typing.SupportsFloat | typing.SupportsIndex, settings: PathSettings) -> KinematicPath:
    """
    The kinematic path of eq. (2) on a field (a replanned one, for instance).
    """
def mpi_first_refusal(refused: bool, message: str = '') -> tuple[int, str]:
    """
    Collective over MPI_COMM_WORLD (every rank calls it, before a collective solve): (rank, message) of the lowest rank that refused, or (-1, '') when none did.
    """
def mpi_world() -> tuple[int, int]:
    """
    (rank, size) of MPI_COMM_WORLD, starting MPI in this thread if it is not running: under mpiexec -n N the multigrid solves are split over the N ranks.
    """
def path_from(settings: PlannerSettings, plan: PlanResult, start: typing.Annotated[collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], "FixedSize(3)"]) -> KinematicPath:
    """
    The kinematic path of eq. (2) on a solved plan's field from another start (unreachable at once when the start's cell is cut off from the goal).
    """
def plan(settings: PlannerSettings) -> PlanResult:
    """
    Solve eq. (1), (3) or (4) and trace the kinematic path of eq. (2).
    """
def polyline_distances(points: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], path: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> numpy.ndarray:
    """
    Distance from each point (N x d) to the polyline through path (M x d): proposition 3's deviation.
    """
def solve_laplacian(grid: hpfvva._core.geometry.Grid, dirichlet: typing.Annotated[numpy.typing.ArrayLike, numpy.uint8], values: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], open_boundary: bool = False, extended: bool = False) -> numpy.typing.NDArray[numpy.float64]:
    """
    Solve the discrete Laplace equation with Dirichlet values at the masked nodes; extended=True returns ln of the solution.
    """
MULTIGRID_UNKNOWNS_2D: int = 250000
MULTIGRID_UNKNOWNS_3D: int = 150000
