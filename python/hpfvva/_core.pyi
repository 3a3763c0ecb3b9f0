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
