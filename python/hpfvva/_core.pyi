"""Type stubs of the compiled core (python/bindings)."""


import numpy as np
import numpy.typing as npt

Vec3 = tuple[float, float, float] | list[float]

class Grid:
    @staticmethod
    def from_box(dims: int, lower: Vec3, upper: Vec3, spacing: float) -> Grid: ...
    @property
    def dims(self) -> int: ...
    @property
    def lower(self) -> list[float]: ...
    @property
    def upper(self) -> list[float]: ...
    @property
    def spacing(self) -> float: ...
    @property
    def shape(self) -> tuple[int, ...]: ...
    @property
    def size(self) -> int: ...

def estimate_plan_memory(dims: int, shape: list[int]) -> float: ...

class Shape:
    def signed_distance(self, point: Vec3) -> float: ...
    @property
    def kind(self) -> str: ...

class BoxShape(Shape):
    def __init__(self, dims: int, min: Vec3, max: Vec3) -> None: ...

class SphereShape(Shape):
    def __init__(self, dims: int, center: Vec3, radius: float) -> None: ...

class CylinderShape(Shape):
    def __init__(self, cx: float, cy: float, radius: float, z_min: float, z_max: float) -> None: ...

class ImageShape(Shape):
    def __init__(self, dims: int, occupied: npt.ArrayLike, x_min: float, x_max: float, y_min: float,
                 y_max: float, z_min: float = 0.0, z_max: float = 0.0) -> None: ...

def signed_distances(shapes: list[Shape], points: npt.ArrayLike) -> npt.NDArray[np.float64]: ...

class PathSettings:
    rtol: float
    atol: float
    output_spacing: float
    max_length: float
    max_steps: int
    def __init__(self) -> None: ...

class DirectionalRegion:
    def __init__(self, shape: Shape, direction: Vec3) -> None: ...
    @property
    def shape(self) -> Shape: ...
    @property
    def direction(self) -> list[float]: ...

class PlannerSettings:
    grid: Grid
    open_boundary: bool
    obstacles: list[Shape]
    start: Vec3
    goal: Vec3
    goal_radius: float
    formulation: str
    margin: float
    flat_tolerance: float
    compute_path: bool
    path: PathSettings
    regions: list[DirectionalRegion]
    sigma_forward: float
    sigma_backward: float
    max_directional_iterations: int
    fitness: list[float]
    start_radius: float
    forbidden: list[Shape]
    def __init__(self) -> None: ...

class HarmonicField:
    @property
    def grid(self) -> Grid: ...
    @property
    def open_boundary(self) -> bool: ...
    def potential(self) -> npt.NDArray[np.float64]: ...
    def log_attraction(self) -> npt.NDArray[np.float64]: ...
    def kind(self) -> npt.NDArray[np.uint8]: ...
    def directions(self, points: npt.ArrayLike) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.bool_]]: ...
    def gradients(self, points: npt.ArrayLike) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64],
                                                        npt.NDArray[np.int64]]: ...

class KinematicPath:
    s: list[float]
    status: str
    message: str
    length: float
    min_clearance: float
    min_boundary_clearance: float
    steps: int
    rhs_evals: int

class PlanResult:
    field: HarmonicField
    path: KinematicPath
    points: npt.NDArray[np.float64]
    status: str
    message: str
    start_connected: bool
    cells: int
    free_cells: int
    reachable_cells: int
    goal_cells: int
    unknowns: int
    flat_cells: int
    levels: int
    deep_unknowns: int
    directional_status: str
    directional_iterations: int
    directional_nodes: int
    directional_changed: int
    directional_backward: int
    directional_period: int
    directional_change: float
    margin: float
    goal_radius: float
    factor_nonzeros: float
    ordering: str
    assemble_seconds: float
    factor_seconds: float
    triangular_seconds: float
    solve_seconds: float
    path_seconds: float

def plan(settings: PlannerSettings) -> PlanResult: ...
def default_margin(grid: Grid) -> float: ...
def assemble_laplacian(grid: Grid, dirichlet: npt.ArrayLike, open_boundary: bool = False) -> tuple[
    npt.NDArray[np.int64], npt.NDArray[np.int64], npt.NDArray[np.float64], npt.NDArray[np.int64]]: ...
def solve_laplacian(grid: Grid, dirichlet: npt.ArrayLike, values: npt.ArrayLike, open_boundary: bool = False,
                    extended: bool = False) -> npt.NDArray[np.float64]: ...

class Replanner:
    def __init__(self, settings: PlannerSettings) -> None: ...
    def replan(self, centers: list[Vec3], radii: list[float]) -> HarmonicField: ...
    @property
    def replans(self) -> int: ...
    @property
    def analyses(self) -> int: ...
    @property
    def last_flat_cells(self) -> int: ...
    @property
    def seconds(self) -> float: ...

class ParamInfo:
    name: str
    default: float
    meaning: str

class ModelDescription:
    name: str
    description: str
    states: list[str]
    controls: list[str]
    params: list[ParamInfo]

class VehicleModel:
    @property
    def name(self) -> str: ...
    @property
    def state_names(self) -> list[str]: ...
    @property
    def control_names(self) -> list[str]: ...
    @property
    def regularity_names(self) -> list[str]: ...
    def global_velocity(self, local_state: npt.ArrayLike) -> npt.NDArray[np.float64]: ...
    def local_dynamics(self, local_state: npt.ArrayLike, control: npt.ArrayLike) -> npt.NDArray[np.float64]: ...
    def state_jacobian(self, local_state: npt.ArrayLike) -> npt.NDArray[np.float64]: ...
    def actuation_jacobian(self, local_state: npt.ArrayLike, control: npt.ArrayLike) -> npt.NDArray[np.float64]: ...
    def regularity(self, local_state: npt.ArrayLike) -> list[float]: ...

def list_models() -> list[ModelDescription]: ...
def make_model(name: str, params: dict[str, float] = ..., actuation: npt.ArrayLike = ...) -> VehicleModel: ...

class ReferenceField:
    speed: float
    @property
    def kind(self) -> str: ...
    def velocity(self, position: npt.ArrayLike) -> npt.NDArray[np.float64]: ...
    def distance(self, position: npt.ArrayLike) -> float: ...

class AttractorField(ReferenceField):
    def __init__(self, target: npt.ArrayLike, speed: float, slow_radius: float) -> None: ...

class LineField(ReferenceField):
    def __init__(self, point: npt.ArrayLike, direction: npt.ArrayLike, speed: float, approach_angle: float,
                 gain: float) -> None: ...

class OrbitField(ReferenceField):
    def __init__(self, cx: float, cy: float, radius: float, altitude: float, speed: float, clockwise: bool,
                 approach_angle: float, gain: float, altitude_gain: float) -> None: ...

class SpiralField(ReferenceField):
    def __init__(self, cx: float, cy: float, altitude: float, spacing: float, speed: float,
                 altitude_gain: float) -> None: ...

class HarmonicReference(ReferenceField):
    def __init__(self, field: HarmonicField, goal: npt.ArrayLike, goal_radius: float, speed: float,
                 slow_radius: float, altitude: float, altitude_gain: float) -> None: ...

class UniformField(ReferenceField):
    def __init__(self, velocity: npt.ArrayLike) -> None: ...

class ControllerSettings:
    k_u: float
    k_lambda: float
    u_min: npt.NDArray[np.float64]
    u_max: npt.NDArray[np.float64]
    barrier_gain: float
    frozen_local_reference: bool
    local_reference: npt.NDArray[np.float64]
    def __init__(self) -> None: ...

class SimulationSettings:
    t_end: float
    output_dt: float
    rtol: float
    atol: float
    noise_std: npt.NDArray[np.float64]
    noise_seed: int
    noise_rate: float
    max_steps: int
    max_events: int
    compiled_kernels: bool
    exact_jacobian: bool
    def __init__(self) -> None: ...

class SimulationResult:
    t: list[float]
    rows: npt.NDArray[np.float64]
    e_lambda: list[float]
    e_p: list[float]
    distance: list[float]
    end: str
    message: str
    t_final: float
    steps: int
    rhs_evals: int
    jac_evals: int
    jac_rhs_evals: int
    error_test_fails: int
    nonlinear_iterations: int
    barrier_events: int
    wall_seconds: float
    max_abs_q: float
    max_abs_q_bounded: float
    barrier_gain: float
    barrier_condition_held: bool
    min_clearance: float

def simulate(model: VehicleModel, field: ReferenceField, obstacles: list[Shape], position: npt.ArrayLike,
             local_state: npt.ArrayLike, control: npt.ArrayLike, controller: ControllerSettings,
             simulation: SimulationSettings) -> SimulationResult: ...
def attractor_rate(model: VehicleModel, field: ReferenceField, controller: ControllerSettings,
                   position: npt.ArrayLike, local_state: npt.ArrayLike,
                   control: npt.ArrayLike) -> npt.NDArray[np.float64]: ...
