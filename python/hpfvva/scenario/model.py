"""The scenario as a pure, typed description (contract v1 and v2): one model per table, one per field type
and per obstacle shape. Validated on construction and on assignment; nothing here solves, integrates or holds
a core object. Optional keys left out are None: their defaults live in the core's settings structs (or, for
what the core does not hold, once here), and ``translate`` fills them in."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    PlainSerializer,
    PrivateAttr,
    WithJsonSchema,
    model_validator,
)
from pydantic_core import PydanticCustomError


def _describe(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _vector(value: Any) -> np.ndarray:
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if not isinstance(value, list) or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in value):
        raise PydanticCustomError("vector", "must be a list of numbers, got {got}", {"got": _describe(value)})
    arr = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise PydanticCustomError("vector", "must hold finite numbers, got {got}", {"got": _describe(value)})
    return arr


def _matrix_or_number(value: Any) -> float | np.ndarray:
    if isinstance(value, (list, np.ndarray)):
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise PydanticCustomError("number", "must be a number or a matrix of numbers, got {got}",
                                      {"got": _describe(value)}) from None
        if arr.dtype == object or not np.all(np.isfinite(arr)):
            raise PydanticCustomError("number", "must hold finite numbers", {})
        return arr
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise PydanticCustomError("number", "must be a number, got {got}", {"got": _describe(value)})
    if not math.isfinite(float(value)):
        raise PydanticCustomError("number", "must be a finite number, got {got}", {"got": value})
    return float(value)


_ARRAY_SCHEMA = {"type": "array", "items": {"type": "number"}}
Vector = Annotated[np.ndarray, BeforeValidator(_vector), PlainSerializer(lambda a: a.tolist()),
                   WithJsonSchema(_ARRAY_SCHEMA)]
Param = Annotated[float | np.ndarray, BeforeValidator(_matrix_or_number),
                  PlainSerializer(lambda a: a.tolist() if isinstance(a, np.ndarray) else a),
                  WithJsonSchema({"anyOf": [{"type": "number"}, {"type": "array"}]})]
Positive = Annotated[float, Field(gt=0)]
NonNegative = Annotated[float, Field(ge=0)]
Fraction = Annotated[float, Field(ge=0, le=1)]
Names = dict[str, float]  # inline tables of name = number (state, control, u_min, u_max, noise.std)
# Scenario and vehicle names name output folders and files: a safe file name, never a path.
SAFE_NAME = r"^[A-Za-z0-9_][A-Za-z0-9._-]{0,63}$"
FileName = Annotated[str, Field(pattern=SAFE_NAME)]


# The checks that span tables (load.check), run after every assignment inside a loaded scenario.
cross_check: Callable[[Scenario], None] | None = None


class Table(BaseModel):
    """A TOML table: unknown keys, wrong types and non-finite numbers are refused, on assignment too. Inside a
    loaded scenario an assignment is also checked against the rest of the file (vector lengths from
    world.dims, tables that go together); a refused value is not kept."""

    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False, validate_assignment=True,
                              arbitrary_types_allowed=True, populate_by_name=True)
    _root: Any = PrivateAttr(default=None)

    def __setattr__(self, name: str, value: Any) -> None:
        root = self._root if not name.startswith("_") else None
        if root is None:
            super().__setattr__(name, value)
            return
        old = self.__dict__.get(name)
        super().__setattr__(name, value)
        try:
            attach(root)
            if cross_check is not None:
                cross_check(root)
        except Exception:
            self.__dict__[name] = old
            attach(root)
            raise

    def __repr__(self) -> str:  # short: the keys that are set
        keys = ", ".join(f"{k}={_short(getattr(self, k))}" for k in self.model_fields_set if k != "shape")
        head = getattr(self, "shape", None) or getattr(self, "type", None)
        return f"{type(self).__name__}({head + (', ' if keys else '') if head else ''}{keys})"

    __str__ = __repr__


def safe_name(text: str) -> str:
    """text as a safe file name: characters other than letters, digits, '.', '_', '-' become '_'."""
    out = "".join(c if c.isascii() and (c.isalnum() or c in "._-") else "_" for c in text)[:64]
    return out if out and out[0] not in ".-" else "_" + out[:63]


def attach(root: Table) -> None:
    """Point every table of a scenario at it, so that assignments anywhere in it are cross-checked."""

    def walk(v: Any) -> None:
        if isinstance(v, Table):
            v._root = root
            for key in type(v).model_fields:
                walk(v.__dict__.get(key))
        elif isinstance(v, list):
            for x in v:
                walk(x)

    walk(root)


def _short(v: Any) -> str:
    if isinstance(v, np.ndarray):
        return "[" + ", ".join(f"{x:g}" for x in v.ravel()[:4]) + (", ..." if v.size > 4 else "") + "]"
    if isinstance(v, list):
        return f"[{len(v)} items]"
    if isinstance(v, BaseModel):
        return type(v).__name__
    return _describe(v)


# ---- obstacles and regions -------------------------------------------------------------------------------


class Box(Table):
    shape: Literal["box"]
    min: Vector
    max: Vector


class Sphere(Table):
    """A sphere (a disk when dims = 2)."""

    shape: Literal["sphere"]
    center: Vector
    radius: Positive


class Cylinder(Table):
    """A vertical cylinder (3-D worlds)."""

    shape: Literal["cylinder"]
    center: Vector
    radius: Positive
    z_min: float
    z_max: float


class Image(Table):
    """An occupancy image: pixels darker than threshold are obstacles; it spans the world's x-y box."""

    shape: Literal["image"]
    file: str
    threshold: Annotated[float, Field(gt=0, le=1)] = 0.5
    z_min: float | None = None
    z_max: float | None = None
    _path: Path | None = PrivateAttr(default=None)
    _grey: np.ndarray | None = PrivateAttr(default=None)
    _occupied: np.ndarray | None = PrivateAttr(default=None)

    @property
    def path(self) -> Path:
        return self._path if self._path is not None else Path(self.file)

    @property
    def occupied(self) -> np.ndarray:
        """Bool rows x cols, row 0 at y = upper (read by the loader)."""
        return self._occupied


class Map(Table):
    """An occupancy map made by another tool, placed by its own resolution and origin: a ROS map_server YAML, a
    MovingAI .map or an OctoMap .bt (3-D). Cells the map marks unknown are obstacles unless unknown = "free"."""

    shape: Literal["map"]
    file: str
    unknown: Literal["obstacle", "free"] = "obstacle"
    z_min: float | None = None
    z_max: float | None = None
    resolution_map: Positive | None = None  # MovingAI: the length of one map cell (default 1)
    _path: Path | None = PrivateAttr(default=None)
    _data: Any = PrivateAttr(default=None)  # scenario.maps.MapData, read by the loader
    _key: Any = PrivateAttr(default=None)  # (file, resolution_map) it was read with
    _occupied: np.ndarray | None = PrivateAttr(default=None)

    @property
    def path(self) -> Path:
        return self._path if self._path is not None else Path(self.file)

    @property
    def data(self) -> Any:
        """The map as read (scenario.maps.MapData): format, cell states, extent."""
        return self._data

    @property
    def occupied(self) -> np.ndarray:
        """Bool rows x cols (2-D maps, row 0 at y = upper) or layers x rows x cols (OctoMap, layer 0 at z = lower):
        occupied cells, and unknown ones unless unknown = "free"."""
        return self._occupied


Obstacle = Annotated[Box | Sphere | Cylinder | Image | Map, Field(discriminator="shape")]
Shape = Annotated[Box | Sphere | Cylinder, Field(discriminator="shape")]


class _Region(Table):
    """A region given as an obstacle shape: the keys of its shape are checked when the file is loaded."""

    shape: Literal["box", "sphere", "cylinder"]
    min: Vector | None = None
    max: Vector | None = None
    center: Vector | None = None
    radius: Positive | None = None
    z_min: float | None = None
    z_max: float | None = None


class DirectionalRegion(_Region):
    """A region Omega' of eq. (3) where motion along `direction` (Lambda) is preferred."""

    direction: Vector


class FitnessRegion(_Region):
    """A region of eq. (4) with fitness beta = value."""

    value: Fraction


class GeodeticOrigin(Table):
    """The geodetic position (WGS-84) of the world point (0, 0, 0); x east, y north, z up."""

    lat: Annotated[float, Field(ge=-90, le=90)]
    lon: Annotated[float, Field(ge=-180, le=180)]
    alt: float = 0.0


class World(Table):
    dims: Literal[2, 3]
    lower: Vector | None = None  # None: the extent of the map obstacles (required without one)
    upper: Vector | None = None
    resolution: Positive
    boundary: Literal["obstacle", "open"] | None = None  # None: the core's (obstacle)
    margin: NonNegative | None = None
    obstacles: list[Obstacle] = []
    origin: GeodeticOrigin | None = None  # the geodetic position of the world point (0, 0, 0), for exports
    _auto: set = PrivateAttr(default_factory=set)  # lower, upper: filled in from the maps by the loader

    def __setattr__(self, name: str, value: Any) -> None:
        if name in ("lower", "upper"):
            self._auto.discard(name)  # the user's value from now on
        super().__setattr__(name, value)


# ---- reference fields: one spec per [field] type -------------------------------------------------------


class _FieldBase(Table):
    speed: float = 1.0
    altitude: float | None = None  # 2-D worlds (and orbit, spiral): the altitude held
    altitude_gain: float = 1.0


class _PlannedField(_FieldBase):
    goal: Vector
    goal_radius: Positive | None = None
    slow_radius: NonNegative = 1.0


class HarmonicField(_PlannedField):
    """Eq. (1): V = 1 on obstacles (and the outer boundary), V = 0 at the goal."""

    type: Literal["harmonic"]
    formulation: Literal["scaled", "direct"] | None = None  # None: the core's (scaled)


class DriftField(_PlannedField):
    """The drift planner (contract v2, "Wind"; docs/planner.md): eq. (1)'s boundary data with a conductance per axis
    that grows with the alignment of the motion with the known wind, sigma_k = exp(drift_gain w_k d_k / speed).
    drift_gain = 0 is eq. (1) exactly. `speed` is the airspeed: the ground velocity asked for is the wind
    triangle's along the field's direction."""

    type: Literal["drift"]
    formulation: Literal["scaled"] | None = None  # eq. (1) as printed ("direct") has no drift variant
    drift_gain: NonNegative | None = None  # None: the core's (2)


class DirectionalField(_PlannedField):
    """Eq. (3): directional constraints in regions Omega'."""

    type: Literal["directional"]
    sigma_forward: Positive | None = None
    sigma_backward: Positive | None = None
    regions: Annotated[list[DirectionalRegion], Field(min_length=1)]


class WeightedField(_PlannedField):
    """Eq. (4), the G-harmonic planner: div(beta grad V) = 0, V = 1 at the start, 0 at the goal."""

    type: Literal["weighted"]
    start_radius: Positive | None = None
    fitness: str | None = None
    default_fitness: Fraction = 1.0
    fitness_regions: list[FitnessRegion] = []
    _fitness_image: np.ndarray | None = PrivateAttr(default=None)
    _fitness_path: Path | None = PrivateAttr(default=None)

    @property
    def fitness_image(self) -> np.ndarray | None:
        """Grey levels / 255, rows top (y = upper) to bottom (read by the loader)."""
        return self._fitness_image


class AttractorField(_FieldBase):
    type: Literal["attractor"]
    target: Vector
    slow_radius: NonNegative = 1.0


class LineField(_FieldBase):
    type: Literal["line"]
    point: Vector
    direction: Vector
    approach_angle: float = math.pi / 3
    gain: NonNegative = 1.0


class OrbitField(_FieldBase):
    type: Literal["orbit"]
    center: Vector
    radius: Positive
    altitude: float
    clockwise: bool = False
    approach_angle: float = math.pi / 3
    gain: NonNegative = 1.0


class SpiralField(_FieldBase):
    type: Literal["spiral"]
    center: Vector
    altitude: float
    spacing: Positive = 1.0


FieldSpec = Annotated[HarmonicField | DriftField | DirectionalField | WeightedField | AttractorField | LineField
                      | OrbitField | SpiralField, Field(discriminator="type")]
PLANNER_FIELDS = ("harmonic", "drift", "directional", "weighted")


# ---- vehicle, controller, simulation, expect -----------------------------------------------------------


class Controller(Table):
    k_u: Positive | None = None  # K_u of eq. (14)
    k_lambda: Positive | None = None  # K_lambda of eq. (14)
    u_min: Names = {}
    u_max: Names = {}
    barrier_gain: Positive | None = None  # K of eq. (17); None: chosen and reported
    # lambda_r_dot += J_lambda^+ (dP_r_dot/dP) G (docs/controller.md); None: the core's default (off, eq. (14))
    feed_forward: bool | None = None
    # contract v2, "Wind": eq. (14) enforces G + w = P_r_dot with the known wind; None: the core's default (true)
    wind_compensation: bool | None = None
    # eq. (10)'s angle columns at the speed sqrt(v^2 + turn_speed^2), so the heading turns at rest
    # (docs/controller.md, "Turning from rest"); None: the core's default (0, eq. (10) as printed)
    turn_speed: NonNegative | None = None


class Vehicle(Table):
    model: str
    position: Vector
    state: Names = {}
    control: Names = {}
    params: dict[str, Param] = {}


class FleetVehicle(Vehicle):
    """One of [[vehicles]]: a vehicle with its own field and controller."""

    name: FileName
    radius: Positive = 0.5
    avoid: bool = False
    replan_rate: Positive = 5.0
    field: FieldSpec
    controller: Controller = Controller()


class Noise(Table):
    std: dict[str, NonNegative]
    seed: int | None = None
    rate: Positive | None = None


class WindData:
    """A [wind] file as read: the node-centred lattice and the three components (arrays of `dims` axes)."""

    __slots__ = ("dims", "lower", "upper", "spacing", "w")

    def __init__(self, lower: np.ndarray, upper: np.ndarray, spacing: np.ndarray, w: tuple):
        self.dims = len(lower)
        self.lower, self.upper, self.spacing, self.w = lower, upper, spacing, w


class Wind(Table):
    """Contract v2, "Wind": the air every vehicle moves in, P' = G(lambda) + w(P, t)."""

    mean: Vector | None = None  # world frame, 3 entries; None: zero
    file: str | None = None  # npz: lower, upper, spacing, wx, wy, wz (node-centred)
    turbulence: Literal["dryden"] | None = None
    intensity: NonNegative | None = None  # the gusts' standard deviation (required with turbulence)
    length_scale: Positive | None = None  # None: the core's (20)
    seed: int | None = None  # None: the core's (1)
    _path: Path | None = PrivateAttr(default=None)
    _data: WindData | None = PrivateAttr(default=None)

    @property
    def data(self) -> WindData | None:
        """The file's lattice and values (read by the loader), or None without a file."""
        return self._data


class Sensing(Table):
    """Contract v2, "Unknown environments, local sensing": the vehicle sees the world's obstacles only within
    `range` (line of sight on the planner's grid) and plans on what it has seen, replanned at `rate`."""

    range: Positive | None = None  # None: the core's SensorSettings (2)
    rate: Positive = 5.0  # Hz
    fov: Annotated[float, Field(gt=0, le=360)] | None = None  # degrees, centred on the flight direction; None: 360
    unknown: Literal["free", "obstacle"] = "free"
    share: bool = False  # several vehicles: one map of what any of them has seen (hpfvva)


class Simulation(Table):
    t_end: Positive | None = None
    output_dt: Positive | None = None
    rtol: Positive | None = None
    atol: Positive | None = None
    goal_tolerance: Positive = 0.05
    noise: Noise | None = None
    jacobian: Literal["difference", "exact"] | None = None  # None: the core's (difference quotients)
    stop_on_arrival: bool = False  # end the run at arrival_time (several vehicles: when every one has arrived)


class Expect(Table):
    status: str | list[str] | None = None
    final_distance_max: float | None = None
    final_distance_min: float | None = None
    max_abs_control_max: float | None = None
    min_separation_min: float | None = None
    min_clearance_min: float | None = None
    flat_cells_max: float | None = None
    path_length_max: float | None = None
    kinematic_deviation_max_max: float | None = None
    kinematic_deviation_mean_max: float | None = None
    kinematic_deviation_max_min: float | None = None
    arrival_time_max: float | None = None  # the run arrives (arrival_time not null) by this time
    control_effort_max: float | None = None

    def entries(self) -> dict[str, Any]:
        """The entries given, status as a list."""
        out = {k: getattr(self, k) for k in self.model_fields_set}
        if isinstance(out.get("status"), str):
            out["status"] = [out["status"]]
        return out


class Flight:
    """One vehicle of a scenario with its field and controller, and the tables they came from."""

    __slots__ = ("index", "name", "vehicle", "field", "controller", "table", "field_table", "controller_table",
                 "radius", "avoid", "replan_rate")

    def __init__(self, index: int, vehicle: Vehicle, field: Any, controller: Controller, table: str):
        self.index = index
        self.vehicle = vehicle
        self.field = field
        self.controller = controller
        self.table = table
        fleet = isinstance(vehicle, FleetVehicle)
        self.name = vehicle.name if fleet else "vehicle"
        self.field_table = f"{table}.field" if fleet else "field"
        self.controller_table = f"{table}.controller" if fleet else "controller"
        defaults = FleetVehicle.model_fields  # a single vehicle: the fleet defaults (it avoids nothing)
        self.radius = vehicle.radius if fleet else defaults["radius"].default
        self.avoid = vehicle.avoid if fleet else defaults["avoid"].default
        self.replan_rate = vehicle.replan_rate if fleet else defaults["replan_rate"].default

    @property
    def position(self) -> np.ndarray:
        return self.vehicle.position

    def __repr__(self) -> str:
        return f"Flight({self.name}, {self.vehicle.model}, {self.field.type})"


class Solver(Table):
    """Contract v2: the linear solver of the planner's boundary-value problem."""

    method: Literal["auto", "direct", "multigrid"] = "auto"
    tolerance: Annotated[float, Field(gt=0, lt=1e-3)] | None = None  # multigrid's relative residual


class Scenario(Table):
    """A whole scenario file. `path` (not a key) is the file it was read from."""

    name: FileName | None = None
    command: Literal["run", "plan"] = "run"
    world: World | None = None
    vehicle: Vehicle | None = None
    field: FieldSpec | None = None
    controller: Controller | None = None
    vehicles: Annotated[list[FleetVehicle], Field(min_length=1)] | None = None
    simulation: Simulation = Simulation()
    solver: Solver = Solver()
    wind: Wind | None = None
    sensing: Sensing | None = None
    expect: Expect = Expect()
    _path: Path = PrivateAttr(default=Path("scenario.toml"))

    @model_validator(mode="after")
    def _own_controller(self) -> Scenario:
        # A single vehicle always has its [controller] table (all defaults when absent), so that assigning to
        # sc.controller.k_u is validated and kept.
        if self.vehicles is None and self.controller is None:
            self.__dict__["controller"] = Controller()
        return self

    @property
    def path(self) -> Path:
        return self._path

    @property
    def title(self) -> str:
        """`name`, or the file's stem made a safe file name."""
        if self.name is not None:
            return self.name
        return safe_name(self._path.stem)

    @property
    def flights(self) -> list[Flight]:
        if self.vehicles is not None:
            return [Flight(i, v, v.field, v.controller, f"vehicles.{i}") for i, v in enumerate(self.vehicles)]
        return [Flight(0, self.vehicle, self.field, self.controller, "vehicle")]

    @property
    def multi(self) -> bool:
        return self.vehicles is not None

    def __repr__(self) -> str:
        n = len(self.vehicles) if self.vehicles is not None else 1
        kinds = sorted({f.field.type for f in self.flights})
        world = f"{self.world.dims}-D world" if self.world is not None else "no world"
        return f"Scenario({self.title!r}, {world}, {n} vehicle{'s' if n != 1 else ''}, field {'/'.join(kinds)})"

    __str__ = __repr__
