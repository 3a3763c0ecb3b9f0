"""The scenario as a pure, typed description (contract v1 and v2): one model per table, one per field type
and per obstacle shape. Validated on construction and on assignment; nothing here solves, integrates or holds
a core object. Optional keys left out are None: their defaults live in the core's settings structs (or, for
what the core does not hold, once here), and ``translate`` fills them in."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any, Literal, get_args, get_origin

import numpy as np
from pydantic import (
    AfterValidator,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    PlainSerializer,
    PrivateAttr,
    WithJsonSchema,
    model_validator,
)
from pydantic.fields import FieldInfo
from pydantic_core import PydanticCustomError, PydanticUndefined


def _describe(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _vector(value: Any) -> np.ndarray:
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if not isinstance(value, list) or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in value):
        raise PydanticCustomError("vector", "must be a list of numbers, got {got}", {"got": _describe(value)})
    try:
        arr = np.asarray(value, dtype=float)
    except OverflowError:  # an integer beyond the largest float
        raise PydanticCustomError("vector", "must hold finite numbers, got {got}", {"got": _describe(value)}) from None
    if not np.all(np.isfinite(arr)):
        raise PydanticCustomError("vector", "must hold finite numbers, got {got}", {"got": _describe(value)})
    return arr


def _matrix_or_number(value: Any) -> float | np.ndarray | str:
    if value == "control":  # a multirotor's params.yaw = "control" (contract v3): the model says where it fits
        return "control"
    if isinstance(value, (list, np.ndarray)):
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError, OverflowError):
            raise PydanticCustomError("number", "must be a number or a matrix of numbers, got {got}",
                                      {"got": _describe(value)}) from None
        if arr.dtype == object or not np.all(np.isfinite(arr)):
            raise PydanticCustomError("number", "must hold finite numbers", {})
        return arr
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise PydanticCustomError("number", "must be a number, got {got}", {"got": _describe(value)})
    try:
        number = float(value)
    except OverflowError:
        number = math.inf
    if not math.isfinite(number):
        raise PydanticCustomError("number", "must be a finite number, got {got}", {"got": _describe(value)})
    return number


_ARRAY_SCHEMA = {"type": "array", "items": {"type": "number"}}
Vector = Annotated[np.ndarray, BeforeValidator(_vector), PlainSerializer(lambda a: a.tolist()),
                   WithJsonSchema(_ARRAY_SCHEMA)]
Param = Annotated[float | np.ndarray | str, BeforeValidator(_matrix_or_number),
                  PlainSerializer(lambda a: a.tolist() if isinstance(a, np.ndarray) else a),
                  WithJsonSchema({"anyOf": [{"type": "number"}, {"type": "array"}]})]
def _file_name(value: Any) -> Any:
    if isinstance(value, str) and "\x00" in value:
        raise PydanticCustomError("file_name", "must not hold a NUL character (\\x00)", {})
    return value


PathName = Annotated[str, AfterValidator(_file_name)]  # a path: no NUL (open() refuses it with a traceback)


def _certify(value: Any) -> Any:
    if value is True or value is False or (isinstance(value, str) and value == "always"):
        return value
    raise PydanticCustomError("certify", 'must be true, false or "always", got {got}', {"got": _describe(value)})


# [solver] certify: one message for the three choices (a bool | Literal union would report its first member's)
Certify = Annotated[bool | Literal["always"], BeforeValidator(_certify)]
Positive = Annotated[float, Field(gt=0)]
NonNegative = Annotated[float, Field(ge=0)]
Fraction = Annotated[float, Field(ge=0, le=1)]
Gain = Annotated[float, Field(gt=0, le=1e6)]  # an attractor's gain (1/s): see Controller.k_u
ApproachAngle = Annotated[float, Field(gt=0, le=math.pi / 2)]  # beyond pi/2 the field would turn away from its path
Seed = Annotated[int, Field(ge=0, lt=2**64)]  # the core's generators take 64 bits: no seed is reduced without a word
Names = dict[str, float]  # inline tables of name = number (state, control, u_min, u_max, noise.std)
# Scenario and vehicle names name output folders and files: a safe file name, never a path.
SAFE_NAME = r"^[A-Za-z0-9_][A-Za-z0-9._-]{0,63}$"
FileName = Annotated[str, Field(pattern=SAFE_NAME)]


def key(meaning: str, default: Any = PydanticUndefined, *, type: str | None = None, shown: str | None = None,
        hpfvva: bool = False, core: str | None = None, unit: str | None = None, **kw: Any) -> Any:
    """A scenario key's metadata, the one place it is written: `meaning` (docs/scenario.md and the JSON Schema's
    description), `type` and `shown` (the type and default docs/scenario.md prints, where the schema's own would
    not say it: vector lengths, defaults computed from other keys), `hpfvva` (an addition to the contract), `core`
    (the name of the core setting it sets, where it differs: errors the core raises on it name this key), `unit`
    (printed after a bound in messages)."""
    extra = {name: value for name, value in (("x-type", type), ("x-default", shown), ("x-hpfvva", hpfvva or None),
                                            ("x-core", core), ("x-unit", unit)) if value is not None}
    return Field(default, description=meaning, json_schema_extra=extra or None, **kw)


def extra(cls: type[BaseModel], name: str) -> dict[str, Any]:
    """The x- metadata of a key (see `key`)."""
    info = cls.model_fields[name].json_schema_extra
    return dict(info) if isinstance(info, dict) else {}


def bounds(cls: type[BaseModel], name: str) -> dict[str, float]:
    """The numeric bounds (gt, ge, lt, le) declared on a key, through Optional, Annotated, list and dict."""
    out: dict[str, float] = {}

    def take(items: Any) -> None:
        for m in items:
            for b in ("gt", "ge", "lt", "le"):
                if getattr(m, b, None) is not None and not isinstance(m, FieldInfo):
                    out[b] = getattr(m, b)
            if isinstance(m, FieldInfo):
                take(m.metadata)

    def walk(a: Any) -> None:
        if get_origin(a) is Annotated:
            take(get_args(a)[1:])
        for x in get_args(a):
            if not isinstance(x, (str, int, float, FieldInfo)):
                walk(x)

    info = cls.model_fields.get(name)
    if info is not None:
        take(info.metadata)
        walk(info.annotation)
    return out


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
    """axis-aligned box"""

    shape: Literal["box"] = key("the shape")
    min: Vector = key("the lower corner", type="dims numbers")
    max: Vector = key("the upper corner; `max > min` on every axis", type="dims numbers")


class Sphere(Table):
    """a ball, a disk when `dims = 2`"""

    shape: Literal["sphere"] = key("the shape")
    center: Vector = key("the centre", type="dims numbers")
    radius: Positive = key("the radius")


class Cylinder(Table):
    """vertical cylinder (3-D worlds only)"""

    shape: Literal["cylinder"] = key("the shape")
    center: Vector = key("the axis", type="[x, y]")
    radius: Positive = key("the radius")
    z_min: float = key("the bottom")
    z_max: float = key("the top; `z_max > z_min`")


class Image(Table):
    """an occupancy map: a pixel whose grey level / 255 is below `threshold` is an obstacle; the image spans the
    world's x-y box, row 0 at y = `upper`; each dark pixel is a closed square; in 3-D it is extruded between
    `z_min` and `z_max`"""

    shape: Literal["image"] = key("the shape")
    file: PathName = key("the image (PNG, PGM, ...)", type="file name")
    threshold: Annotated[float, Field(gt=0, le=1)] = key("grey level / 255 below which a pixel is an obstacle", 0.5)
    z_min: float | None = key("3-D worlds: the bottom", None, shown="the world's")
    z_max: float | None = key("3-D worlds: the top", None, shown="the world's")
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
    """a map made by another tool, placed by its own resolution and origin: a ROS map_server `.yaml`, a MovingAI
    `.map`, an OctoMap `.bt` or `.ot` (3-D); a grid node is an obstacle when any occupied (by default, or unknown)
    map cell overlaps its cell ([maps.md](maps.md))"""

    shape: Literal["map"] = key("the shape")
    file: PathName = key("the map", type="file name")
    unknown: Literal["obstacle", "free"] = key("what the map's unknown cells are", "obstacle")
    z_min: float | None = key("a 2-D map in a 3-D world: the bottom", None, shown="the world's")
    z_max: float | None = key("a 2-D map in a 3-D world: the top", None, shown="the world's")
    resolution_map: Positive | None = key("MovingAI: the length of one map cell", None, shown="1")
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

    shape: Literal["box", "sphere", "cylinder"] = key("`box`, `sphere` or `cylinder`, with that obstacle's keys")
    min: Vector | None = key("box: the lower corner", None, type="dims numbers", shown="required (box)")
    max: Vector | None = key("box: the upper corner", None, type="dims numbers", shown="required (box)")
    center: Vector | None = key("sphere, cylinder: the centre (a cylinder's: [x, y])", None, type="dims numbers",
                                shown="required (sphere, cylinder)")
    radius: Positive | None = key("sphere, cylinder: the radius", None, shown="required (sphere, cylinder)")
    z_min: float | None = key("cylinder: the bottom", None, shown="required (cylinder)")
    z_max: float | None = key("cylinder: the top", None, shown="required (cylinder)")


class DirectionalRegion(_Region):
    """A region Omega' of eq. (3) where motion along `direction` (Lambda) is preferred."""

    direction: Vector = key("Lambda, the preferred direction; not zero", type="dims numbers")


class FitnessRegion(_Region):
    """A region of eq. (4) with fitness beta = value."""

    value: Fraction = key("beta inside the region; later regions win")


class GeodeticOrigin(Table):
    """The geodetic position (WGS-84) of the world point (0, 0, 0); x east, y north, z up."""

    lat: Annotated[float, Field(ge=-90, le=90)] = key("latitude", unit="degrees")
    lon: Annotated[float, Field(ge=-180, le=180)] = key("longitude", unit="degrees")
    alt: Annotated[float, Field(ge=-1e4, le=1e5)] = key("altitude (metres) in `datum`", 0.0, unit="m")
    datum: Literal["amsl", "ellipsoid"] = key(
        "what `alt` is measured from: mean sea level, or the WGS-84 ellipsoid; every export states it and none "
        "changes it ([export.md](export.md#altitudes))", "amsl")


class World(Table):
    dims: Literal[2, 3] = key("the world's dimension")
    lower: Vector | None = key("the world box's lower corner", None, type="dims numbers",
                               shown="required; with a `map` obstacle, the maps' extent")
    upper: Vector | None = key("the world box's upper corner; `upper > lower` on every axis", None,
                               type="dims numbers", shown="required; with a `map` obstacle, the maps' extent")
    resolution: Positive = key(
        "grid spacing h, the same on every axis; it must divide each extent into a whole number (at least 2) of "
        "cells, so that the nodes `lower + i h` end exactly on `upper`. With a `map` obstacle it need not: `upper` "
        "is rounded outward to whole cells from `lower`", core="spacing")
    boundary: Literal["obstacle", "open"] | None = key(
        'outer boundary at V = 1 (Dirichlet) or zero flux; `"open"` needs obstacles for a harmonic, directional or '
        "drift field (without any, V = 1 nowhere and the field is constant: bad input), unless the vehicle avoids "
        'others (they are its obstacles) or senses with `unknown = "obstacle"`', None)
    margin: NonNegative | None = key(
        "a node is an obstacle node when it lies closer than this to an obstacle; the default makes every cell whose "
        "corners are all free disjoint from the obstacles as given", None, shown="`h * sqrt(dims) / 2`", hpfvva=True)
    obstacles: list[Obstacle] = key("the obstacles (below)", [], type="array of tables", shown="none")
    origin: GeodeticOrigin | None = key(
        "the WGS-84 position of the world point (0, 0, 0), x east, y north, z up (`alt` in metres, default 0): for "
        "`hpfvva export` ([export.md](export.md)); lat in [-90, 90], lon in [-180, 180]", None,
        type="`{ lat, lon, alt }`")
    _auto: set = PrivateAttr(default_factory=set)  # lower, upper: filled in from the maps by the loader

    def __setattr__(self, name: str, value: Any) -> None:
        if name in ("lower", "upper"):
            self._auto.discard(name)  # the user's value from now on
        super().__setattr__(name, value)


# ---- reference fields: one spec per [field] type -------------------------------------------------------


class _FieldBase(Table):
    speed: Positive = key("v_r, the commanded speed of the reference field (> 0)", 1.0, type="number",
                          core="airspeed")
    altitude: float | None = key("2-D worlds (and orbit, spiral): the altitude held", None,
                                 shown="the start altitude")
    altitude_gain: float = key("on a 2-D world, the z part of the reference velocity is "
                               "`altitude_gain * (altitude - z)`", 1.0)


class _PlannedField(_FieldBase):
    goal: Vector = key("the goal; must lie inside the world and outside every obstacle", type="dims numbers")
    goal_radius: Positive | None = key("the goal region: nodes within this distance hold V = 0; the path stops on "
                                       "entering it", None, shown="2 h")
    slow_radius: NonNegative = key("speed ramp `min(1, d / slow_radius)` on the distance d to the goal (0: no ramp)",
                                   1.0)
    max_acceleration: NonNegative = key(
        "cap the speed so that flying the field's streamlines asks for at most this acceleration, in turns "
        "(v^2 kappa) and braking to the turns ahead; 0: no cap ([controller.md](controller.md#turns-the-vehicle-can-"
        "fly-field-max_acceleration))", 0.0, hpfvva=True)


class HarmonicField(_PlannedField):
    """Eq. (1): V = 1 on obstacles (and the outer boundary), V = 0 at the goal."""

    type: Literal["harmonic"] = key(
        "`harmonic`, `drift` (wind-aware, [wind.md](wind.md#drift-aware-planning-field-type--drift)), `directional` "
        "(eq. 3), `weighted` (eq. 4), `attractor`, `line`, `orbit`, `spiral`", type="string")
    formulation: Literal["scaled", "direct"] | None = key(
        "`scaled`: solve for 1 - V in extended-exponent arithmetic (robust on mazes); `direct`: eq. (1) as printed in "
        "double precision, for comparison — it goes flat on mazes ([planner.md](planner.md))", None, hpfvva=True)


class DriftField(_PlannedField):
    """The drift planner (contract v2, "Wind"; docs/planner.md): eq. (1)'s boundary data with a conductance per axis
    that grows with the alignment of the motion with the known wind, sigma_k = exp(drift_gain w_k d_k / speed).
    drift_gain = 0 is eq. (1) exactly. `speed` is the airspeed: the ground velocity asked for is the wind
    triangle's along the field's direction."""

    type: Literal["drift"] = key("`drift`")
    formulation: Literal["scaled"] | None = key('only `"scaled"` (eq. (1) as printed has no drift variant)', None,
                                                hpfvva=True)
    drift_gain: NonNegative | None = key("the conductance's growth with the known wind along the motion; 0 is eq. (1) "
                                         "exactly", None)


class DirectionalField(_PlannedField):
    """Eq. (3): directional constraints in regions Omega'."""

    type: Literal["directional"] = key("`directional`")
    sigma_forward: Positive | None = key("sigma_f, the conductivity where -grad V . Lambda > 0", None)
    sigma_backward: Positive | None = key("sigma_b, elsewhere in the regions", None)
    regions: Annotated[list[DirectionalRegion], Field(min_length=1)] = key(
        "each a `box`, `sphere` or `cylinder` (the obstacle keys) with `direction` (world dims numbers, not zero)",
        type="array of tables `[[field.regions]]`")


class WeightedField(_PlannedField):
    """Eq. (4), the G-harmonic planner: div(beta grad V) = 0, V = 1 at the start, 0 at the goal."""

    type: Literal["weighted"] = key("`weighted`")
    start_radius: Positive | None = key("the start region around the vehicle's position, V = 1", None, shown="2 h")
    fitness: PathName | None = key("image: beta = grey level / 255 (bright = fit), spanning the world's x-y box, "
                                   "row 0 at y = upper", None, type="file name")
    default_fitness: Fraction = key("beta where neither the image nor a region sets it", 1.0)
    fitness_regions: list[FitnessRegion] = key("`box`, `sphere` or `cylinder` with `value` in [0, 1]; later ones win",
                                               [], type="array of tables `[[field.fitness_regions]]`")
    _fitness_image: np.ndarray | None = PrivateAttr(default=None)
    _fitness_path: Path | None = PrivateAttr(default=None)

    @property
    def fitness_image(self) -> np.ndarray | None:
        """Grey levels / 255, rows top (y = upper) to bottom (read by the loader)."""
        return self._fitness_image


class AttractorField(_FieldBase):
    type: Literal["attractor"] = key("`attractor`")
    target: Vector = key("the point attracted to", type="3 numbers")
    slow_radius: NonNegative = key("speed ramp `min(1, d / slow_radius)` on the distance d to the target", 1.0)


class LineField(_FieldBase):
    type: Literal["line"] = key("`line`")
    point: Vector = key("a point of the line", type="3 numbers")
    direction: Vector = key("the line's direction of travel; not zero", type="3 numbers")
    approach_angle: ApproachAngle = key("the largest angle (radians) at which the field turns towards the line, in "
                                        "(0, pi/2]", math.pi / 3, shown="pi/3")
    gain: NonNegative = key("how fast the approach angle grows with the distance to the line", 1.0)


class OrbitField(_FieldBase):
    type: Literal["orbit"] = key("`orbit`", hpfvva=True)
    center: Vector = key("the circle's centre", type="[x, y]")
    radius: Positive = key("the circle's radius")
    altitude: float = key("the altitude held")
    clockwise: bool = key("the direction of the orbit seen from above", False)
    approach_angle: ApproachAngle = key("the largest angle (radians) at which the field turns towards the circle, in "
                                        "(0, pi/2]", math.pi / 3, shown="pi/3")
    gain: NonNegative = key("how fast the approach angle grows with the distance to the circle", 1.0)


class SpiralField(_FieldBase):
    type: Literal["spiral"] = key("`spiral`")
    center: Vector = key("the spiral's centre", type="[x, y]")
    altitude: float = key("the altitude held")
    spacing: Positive = key("the distance between the spiral's turns", 1.0)


FieldSpec = Annotated[HarmonicField | DriftField | DirectionalField | WeightedField | AttractorField | LineField
                      | OrbitField | SpiralField, Field(discriminator="type")]
PLANNER_FIELDS = ("harmonic", "drift", "directional", "weighted")


# ---- vehicle, controller, simulation, expect -----------------------------------------------------------


class Controller(Table):
    # At 1e6 the quick start's attractor already outruns CVODE's error test (it fails at t = 1.2 s); at 1e12 a run
    # never ends. Beyond 1e6 no flight is integrable on this tool's clock: refused.
    k_u: Gain | None = key("K_u of eq. (14), at most 1e6", None)
    k_lambda: Gain | None = key("K_lambda of eq. (14), at most 1e6", None)
    u_min: Names = key("the box of eq. (16), enforced by the barrier; `u_min <= u_max`", {},
                       type="table of control = number", shown="unbounded")
    u_max: Names = key("the box of eq. (16)", {}, type="table of control = number", shown="unbounded")
    u_scale: Names = key(
        "eq. (14) with K_u on each control measured in this unit, u' = K_u S^2 J_u^T (...), so that controls of unlike "
        "units settle at like rates (1 / |dF/du_i| at the start gives each channel the rate K_u); every entry > 0 "
        "([controller.md](controller.md#control-scales-controller-u_scale))", {}, type="table of control = number",
        shown="1 for every control", hpfvva=True, core="u_scale")
    lambda_scale: Names = key(
        "eq. (10) with K_lambda on each local state measured in this unit, lambda_r_dot = K_lambda L^2 J_lambda^T P_e; "
        "a fixed wing in SI: `{ gamma = 1 / v, psi = 1 / v }` gives its angles the speed's rate; every entry > 0 "
        "([controller.md](controller.md#control-scales-controller-u_scale))", {}, type="table of state = number",
        shown="1 for every state", hpfvva=True, core="lambda_scale")
    barrier_gain: Positive | None = key("K of eq. (17), checked against eq. (45) and reported", None, shown="chosen")
    feed_forward: bool | None = key(
        "add J_lambda^+ dP_r_dot/dt to eq. (10), removing the steady lag on curved fields; needed for a tight loiter "
        "([controller.md](controller.md#feed-forward-of-the-reference-controller-feed_forward))", None)
    lambda_rate: Literal["model", "measured"] | None = key(
        "the lambda' of eq. (14)'s first line: `\"model\"`, F(lambda, u) of the controller's model (eq. (14) as "
        "printed, with the known wind when compensating); `\"measured\"`, the plant's (integral action on a "
        "disturbance the model does not know) ([multirotor.md](multirotor.md#lambda_rate))", "model",
        core="measured_lambda_rate")
    lead_time: NonNegative = key(
        "a sampled plant (`[plant] rate`): eq. (14) taken at the state predicted this many seconds ahead of the "
        "measured one (its filtered rate carries it), to offset the plant's attitude or motor delay; 0: the measured "
        "state ([plants.md](plants.md#lead-controller-lead_time))", 0.0, hpfvva=True)
    loiter_feed_forward: bool | None = key(
        "a fixed wing loitering at its goal: the feed-forward term on within the loiter (weighted by the loiter's "
        "blend), whatever `feed_forward`, so the circle is held with the gains the vehicle flies; `false`: the "
        "feedback of eq. (14) alone ([controller.md](controller.md#loitering-at-a-goal))", True, hpfvva=True)
    wind_compensation: bool | None = key(
        "with `[wind]`: eq. (14) enforces G + w = P_r_dot with the known (mean and spatial) wind; `false`: the "
        "paper's eq. (14), blind to the wind ([wind.md](wind.md#compensation-controller-wind_compensation))", None)
    turn_speed: NonNegative | None = key(
        "eq. (10)'s J_lambda columns other than the speed's taken at the speed sqrt(v^2 + turn_speed^2), so the "
        "heading turns towards the reference at rest; divided by the reference's ramp near a goal, so the turning "
        "does not vanish with the speed asked for; 0: eq. (10) as printed "
        "([controller.md](controller.md#turning-from-rest-controller-turn_speed))", None,
        shown="1.5 / `k_lambda` for a model that can rest (spherical), 0 for the fixed wings")


class Vehicle(Table):
    model: str = key("`fixed_wing`, `fixed_wing_aero`, `spherical` or `multirotor` (`hpfvva models`), or "
                     "`\"FILE.py:NAME\"`, a model a user writes with CasADi ([user-models.md](user-models.md)); an "
                     "unknown one is bad input that lists the known ones")
    position: Vector = key("initial P; for planning, the start (its first `dims` entries); must lie inside the world "
                           "and outside every obstacle", type="3 numbers", core="start")
    state: Names = key("initial lambda by the model's state names (an unknown name is bad input); fixed-wing models "
                       "need v > 0 and |gamma| < pi/2", {}, type="table of name = number", shown="missing names are 0",
                       core="local_state")
    control: Names = key("initial u by control name; must lie within the bounds", {},
                         type="table of name = number", shown="missing names are 0")
    params: dict[str, Param] = key(
        "model parameters by name; `actuation` (spherical) is a 3 x m matrix, a list of 3 rows; the fixed-wing "
        "models' `v_min` (stall speed, default 0.3; 0: none) and `loiter_radius` (default half of `goal_tolerance`) "
        "([controller.md](controller.md#vehicles-that-cannot-hover-stall-speed-and-loiter)); the multirotor's "
        "`drag = [dx, dy, dz]` and `yaw` (radians, or `\"control\"`) ([multirotor.md](multirotor.md))", {},
        type="table",
        shown="the model's defaults")


class FleetVehicle(Vehicle):
    """One of [[vehicles]]: a vehicle with its own field and controller."""

    name: FileName = key("required, unique; it names `trajectory-<name>.csv`", type="safe file name")
    radius: Positive = key("its size as an obstacle for the others", 0.5)
    avoid: bool = key("true needs a harmonic field, replanned around the others", False)
    replan_rate: Positive = key("Hz: how often an avoiding vehicle's field is replanned", 5.0)
    field: FieldSpec = key("its field, the `[field]` keys", type="table `[vehicles.field]`")
    controller: Controller = key("its controller, the `[controller]` keys", Controller(),
                                 type="table `[vehicles.controller]`", shown="the core's")


class Noise(Table):
    std: dict[str, NonNegative] = key("sigma by control name", type="table of control = number >= 0")
    seed: Seed | None = key("the noise's seed, 0 to 2^64 - 1 (a fleet's vehicle i: seed + 7919 i); `hpfvva sweep "
                            "--seeds` sets it", None)
    rate: Positive | None = key("Hz: each draw is held for 1/rate", None)


class WindData:
    """A [wind] file as read: the node-centred lattice and the three components (arrays of `dims` axes)."""

    __slots__ = ("dims", "lower", "upper", "spacing", "w")

    def __init__(self, lower: np.ndarray, upper: np.ndarray, spacing: np.ndarray, w: tuple):
        self.dims = len(lower)
        self.lower, self.upper, self.spacing, self.w = lower, upper, spacing, w


class Plant(Table):
    """Contract v3, "Plants": where the vehicles' motion comes from."""

    type: Literal["model", "rotorpy", "jsbsim"] = key(
        "`model`: the controller's own model, integrated with it by CVODE; `rotorpy`: RotorPy's quadrotor "
        "(`model = \"multirotor\"`), stepped at `rate` with commands sent as its `cmd_ctatt`; `jsbsim`: a JSBSim "
        "aircraft behind hpfvva's inner loops (`fixed_wing` or `fixed_wing_aero`; `[world] origin` required) "
        "([plants.md](plants.md))", "model")
    rate: Positive = key("Hz: how often the controller reads the plant and sends a command (an external plant)",
                         100.0, unit="Hz")
    attitude_time_constant: NonNegative = key("type `model`, multirotor: first-order lag of the attitude (s); > 0 "
                                              "steps the model as a plant at `rate`", 0.0, unit="s")
    motor_time_constant: NonNegative = key("type `model`, multirotor: first-order lag of the thrust (s); > 0 "
                                           "steps the model as a plant at `rate`", 0.0, unit="s")
    vehicle: Literal["crazyflie", "hummingbird"] = key("type `rotorpy`: RotorPy's parameter set", "crazyflie")
    aero: bool = key("type `rotorpy`: RotorPy's aerodynamic effects (drag, induced inflow)", True)
    aircraft: str = key("type `jsbsim`: an aircraft the jsbsim package ships, or a folder (relative to the scenario "
                        "file) holding `<folder name>.xml` ([plants.md](plants.md#jsbsim-pythonhpfvvajsbsim_plantpy))",
                        "c172p")


class Wind(Table):
    """Contract v2, "Wind": the air every vehicle moves in, P' = G(lambda) + w(P, t)."""

    mean: Vector | None = key("a constant wind, world frame", None, type="3 numbers", shown="`[0, 0, 0]`")
    file: PathName | None = key(
        "`.npz` with `lower`, `upper` (2 or 3 entries), `spacing` (a number or one per axis), `wx`, `wy`, `wz` "
        "(node-centred, x first); Catmull-Rom interpolated; with a `[world]` its box must cover the world", None,
        type="file name")
    turbulence: Literal["dryden"] | None = key("MIL-F-8785C Dryden gusts on top, unknown to the controller", None)
    intensity: NonNegative | None = key("sigma of every gust component", None, shown="required with `turbulence`")
    length_scale: Positive | None = key("L of the Dryden forms (time scale L / speed)", None)
    seed: Seed | None = key("the gusts' seed, 0 to 2^64 - 1 (a fleet's vehicle i: seed + 7919 i); `hpfvva sweep "
                            "--seeds` sets it", None)
    _path: Path | None = PrivateAttr(default=None)
    _data: WindData | None = PrivateAttr(default=None)

    @property
    def data(self) -> WindData | None:
        """The file's lattice and values (read by the loader), or None without a file."""
        return self._data


class Sensing(Table):
    """Contract v2, "Unknown environments, local sensing": the vehicle sees the world's obstacles only within
    `range` (line of sight on the planner's grid) and plans on what it has seen, replanned at `rate`."""

    range: Positive | None = key("the vehicle sees obstacles within this distance (line of sight on the planner's "
                                 "grid)", None)
    rate: Positive = key("Hz: how often what it has seen updates its map and its field", 5.0)
    fov: Annotated[float, Field(gt=0, le=360)] | None = key("degrees, centred on the direction of flight", None,
                                                            unit="degrees")
    unknown: Literal["free", "obstacle"] = key(
        'how the planner treats space not yet seen; `[world] boundary = "open"` needs `"obstacle"` (with `"free"`, '
        "eq. (1) has V = 1 nowhere until something is seen: bad input, [sensing.md](sensing.md))", "free")
    share: bool = key("several vehicles: one map of what any of them has seen", False, hpfvva=True)


class Simulation(Table):
    t_end: Positive | None = key("the run's end time", None)
    output_dt: Positive | None = key("spacing of the rows of trajectory.csv", None)
    rtol: Positive | None = key("CVODE's relative tolerance", None)
    atol: Positive | None = key("CVODE's absolute tolerance", None)
    goal_tolerance: Positive = key("`converged` when the final distance is at most this; `arrival_time` is the first "
                                   "time within it", 0.05)
    noise: Noise | None = key("additive Gaussian control noise, held for 1/rate (`[simulation.noise]`, below)", None,
                              type="`{ std = { control = sigma, ... }, seed, rate }`")
    jacobian: Literal["difference", "exact"] | None = key(
        "the Jacobian in CVODE's Newton matrix: its difference quotients, or the exact Jacobian of the whole "
        "right-hand side ([controller.md](controller.md#integration))", None, hpfvva=True)
    stop_on_arrival: bool = key("end the run at `arrival_time` (several vehicles: when every one has arrived) "
                                "([controller.md](controller.md#outputs))", False)
    compare_unconstrained: bool = key(
        "also fly the scenario without the bounds of `[controller] u_min` and `u_max` (the model's own, a "
        "multirotor's thrust range and tilt cone, kept), and draw its controls and actuation on the same axes as the "
        "bounded run's (figs. 29-33); summary.json `unconstrained` gives its outcome", False, hpfvva=True)
    max_speed_factor: Positive = key(
        "a vehicle whose speed exceeds this times the largest reference speed of its field (the field's `speed`, "
        "or the stall speed if higher, plus the fastest known wind) ends `diverged`, where and when it happened", 5.0)
    max_steps: Annotated[int, Field(ge=1, le=10**12)] = key(
        "the run's budget of CVODE steps per vehicle: a run that uses it, or that at its rate so far would need more "
        "than 4 times it to reach `t_end` (tested once a tenth of it is spent), ends `failed` with the estimate and "
        "where it was; one whose least number of steps (`t_end / output_dt` near obstacles, one per noise segment) "
        "exceeds it is refused before it starts ([controller.md](controller.md#status))", 10_000_000, hpfvva=True)


class Export(Table):
    """Contract v3, "Missions and maps, round two": how `hpfvva export` writes a mission ([export.md](export.md))."""

    takeoff_altitude: Annotated[float, Field(gt=0, le=1e4)] | None = key(
        "metres above home the NAV_TAKEOFF item climbs to (a 2-D world is flown at it by default)", None, unit="m",
        shown="2.0 for a model that can hover, 30.0 for the fixed wings")
    altitude: Literal["relative", "amsl"] = key(
        "the waypoints' altitude frame: relative to home (MAV_FRAME_GLOBAL_RELATIVE_ALT, 3) or above mean sea level "
        "(MAV_FRAME_GLOBAL, 0; needs `origin.datum = \"amsl\"`)", "relative")
    flight_altitude: Annotated[float, Field(gt=0, le=1e4)] | None = key(
        "2-D worlds: the height above home the route is flown at", None, unit="m", shown="`takeoff_altitude`")
    end: Literal["land", "rtl", "loiter"] | None = key(
        "the mission's last item: NAV_LAND (21) at the goal, NAV_RETURN_TO_LAUNCH (20), or NAV_LOITER_UNLIM (17) "
        "at the goal on the loiter radius", None, shown="loiter for the fixed wings, land for every model that "
        "can hover")


class Expect(Table):
    """Checked by `--check` (exit 1 on a miss, one line per entry)."""

    status: str | list[str] | None = key("the status equals it (a string, or a list of accepted strings)", None)
    final_distance_max: float | None = key("`final_distance <= value`", None)
    final_distance_min: float | None = key("`final_distance >= value`", None, hpfvva=True)
    loiter_distance_max: float | None = key("a fixed wing loitering at its goal: `loiter_distance <= value` (the "
                                            "distance to its loiter circle)", None, hpfvva=True)
    max_abs_control_max: float | None = key("the largest |u| over every control and row is `<= value`", None)
    min_separation_min: float | None = key("several vehicles: the smallest distance between two vehicles is at least "
                                           "this", None)
    min_clearance_min: float | None = key("`min_clearance >= value`", None, hpfvva=True)
    flat_cells_max: float | None = key("planner figure (`hpfvva plan`): `flat_cells <= value`", None, hpfvva=True)
    path_length_max: float | None = key("planner figure (`hpfvva plan`): `path_length <= value`", None, hpfvva=True)
    kinematic_deviation_max_max: float | None = key(
        "`field.kinematic_deviation.max <= value` (the largest distance of the trajectory from the kinematic path, "
        "proposition 3)", None, hpfvva=True)
    kinematic_deviation_mean_max: float | None = key("`field.kinematic_deviation.mean <= value`", None, hpfvva=True)
    kinematic_deviation_max_min: float | None = key("`field.kinematic_deviation.max >= value`", None, hpfvva=True)
    arrival_time_max: float | None = key("the run arrived (`arrival_time` not null) by this time", None, hpfvva=True)
    control_effort_max: float | None = key("`control_effort <= value`", None, hpfvva=True)

    def entries(self) -> dict[str, Any]:
        """The entries given, status as a list."""
        out = {k: getattr(self, k) for k in self.model_fields_set}
        if isinstance(out.get("status"), str):
            out["status"] = [out["status"]]
        return out


def _table_classes(annotation: Any) -> list[type[Table]]:
    """The Table classes an annotation holds, through Optional, Annotated, list and unions."""
    if isinstance(annotation, type) and issubclass(annotation, Table):
        return [annotation]
    return [c for a in get_args(annotation) for c in _table_classes(a)]


class Registry:
    """The tables of the scenario format, read from the models (the one place they are declared): the keys that
    hold sub-tables, the class of each (None for a tagged union), the class of each tag value, and where each array
    of tables is written in TOML."""

    def __init__(self, root: type[Table]):
        self.tables: dict[str, type[Table] | None] = {}
        self.tags: dict[str, type[Table]] = {}
        self.arrays: dict[str, str] = {}
        self.owner: dict[type[Table], str] = {}  # the top-level key a class is the table of (world, field, ...)
        seen: set[type] = set()

        def visit(cls: type[Table], path: str, top: str | None) -> None:
            if cls in seen:
                return
            seen.add(cls)
            for name, info in cls.model_fields.items():
                classes = _table_classes(info.annotation)
                if not classes:
                    continue
                one = classes[0] if len(classes) == 1 else None
                if self.tables.setdefault(name, one) is not one:
                    raise TypeError(f"scenario key {name!r} holds different tables in different places")
                if len(classes) > 1:
                    for c in classes:
                        tag = next(f for f in ("shape", "type") if f in c.model_fields)
                        for value in get_args(c.model_fields[tag].annotation):
                            self.tags[value] = c
                where = f"{path}.{name}" if path else name
                if get_origin(info.annotation) is list or "list[" in repr(info.annotation):
                    self.arrays.setdefault(name, where)
                for c in classes:
                    self.owner.setdefault(c, top or name)
                    visit(c, where, top or name)

        visit(root, "", None)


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

    method: Literal["auto", "direct", "multigrid"] = key(
        "the planner's linear solver: CHOLMOD, or HYPRE PFMG-preconditioned CG (eq. (1), (3) and (4), and the replans "
        "of avoiding vehicles; split over the ranks under `mpiexec -n N`); `auto` picks multigrid for 3-D problems "
        "above 150,000 unknowns (2-D: 250,000) ([planner.md](planner.md#the-linear-solver-direct-or-multigrid-solver))",
        "auto")
    tolerance: Annotated[float, Field(gt=0, lt=1e-3)] | None = key("multigrid: the relative residual of the CG "
                                                                   "iteration", None)
    certify: Certify = key(
        "multigrid: the deep remainder is the nodes whose own error a certificate does not bound to 0.1% "
        "(one more CG solve on the same hierarchy), made where the floor's remainder would need a multigrid "
        "level (`\"always\"`: also where the direct solve would take it); false: every node below 10^3 x "
        "tolerance ([planner.md](planner.md#the-linear-solver-direct-or-multigrid-solver))", True,
        type='true, false or "always"', hpfvva=True)


class Scenario(Table):
    """A whole scenario file. `path` (not a key) is the file it was read from."""

    name: FileName | None = key(
        "names the output folder `results/<name>/`; letters, digits, `.`, `_`, `-`, 1 to 64 characters, not starting "
        "with `.` or `-` (a path is bad input)", None, type="safe file name",
        shown="the file's stem (other characters than letters, digits, `.`, `_`, `-` made `_`)")
    command: Literal["run", "plan"] = key("what `hpfvva batch` does with the file", "run", hpfvva=True)
    world: World | None = key("the world and its obstacles", None, type="table", shown="required by planned fields")
    vehicle: Vehicle | None = key("the vehicle (one vehicle)", None, type="table",
                                  shown="required without `[[vehicles]]`")
    field: FieldSpec | None = key("its reference field", None, type="table", shown="required without `[[vehicles]]`")
    controller: Controller | None = key("its controller", None, type="table", shown="the core's")
    vehicles: Annotated[list[FleetVehicle], Field(min_length=1)] | None = key(
        "several vehicles, each with its field and controller, instead of `[vehicle]`, `[field]`, `[controller]`",
        None, type="array of tables", shown="none")
    simulation: Simulation = key("the run's times, tolerances and noise", Simulation(), type="table",
                                 shown="the core's")
    solver: Solver = key("the planner's linear solver", Solver(), type="table", shown="`auto`")
    wind: Wind | None = key("the air the vehicles fly in", None, type="table", shown="still air")
    plant: Plant = key("where every vehicle's motion comes from", Plant(), type="table",
                       shown="the controller's own model")
    sensing: Sensing | None = key("local sensing: the vehicles plan on what they have seen", None, type="table",
                                  shown="the whole map known")
    expect: Expect = key("what `--check` checks", Expect(), type="table", shown="nothing")
    export: Export = key("how `hpfvva export` writes the mission", Export(), type="table",
                         shown="the defaults below")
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


REGISTRY = Registry(Scenario)
