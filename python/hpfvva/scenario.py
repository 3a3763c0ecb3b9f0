"""Scenario files (contract v1): reading, validation and the parsed form.

Every problem with a scenario is a :class:`ScenarioError` whose message is one line naming the file,
the table and the key.
"""

from __future__ import annotations

import difflib
import math
import os
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ScenarioError

FIELD_TYPES = ("harmonic", "directional", "weighted", "attractor", "line", "orbit", "spiral")
PLANNER_FIELDS = ("harmonic", "directional", "weighted")  # field types whose planner this release solves
SHAPES = ("box", "sphere", "cylinder", "image")


# --------------------------------------------------------------------------------------------------
# Low-level checks


class _Ctx:
    """Where a value sits: file, table, key."""

    def __init__(self, path: Path, table: str):
        self.path = path
        self.table = table

    def error(self, key: str | None, problem: str) -> ScenarioError:
        where = f"[{self.table}]" if self.table else "top level"
        if key:
            where += f" {key}"
        return ScenarioError(f"{self.path}: {where}: {problem}", self.path, self.table, key)

    def sub(self, name: str) -> _Ctx:
        return _Ctx(self.path, f"{self.table}.{name}" if self.table else name)


def _check_keys(ctx: _Ctx, table: dict, known: list[str], required: tuple[str, ...] = ()) -> None:
    for key in table:
        if key not in known:
            close = difflib.get_close_matches(key, known, n=1, cutoff=0.5)
            hint = f" (did you mean '{close[0]}'?)" if close else f" (known keys: {', '.join(known)})"
            raise ctx.error(key, f"unknown key{hint}")
    for key in required:
        if key not in table:
            raise ctx.error(key, "missing required key")


def _describe(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _number(ctx: _Ctx, table: dict, key: str, default: float | None = None, *, required: bool = False,
            positive: bool = False, nonneg: bool = False) -> float | None:
    if key not in table:
        if required:
            raise ctx.error(key, "missing required key")
        return default
    value = table[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ctx.error(key, f"must be a number, got {_describe(value)}")
    value = float(value)
    if not math.isfinite(value):
        raise ctx.error(key, f"must be a finite number, got {value}")
    if positive and not value > 0:
        raise ctx.error(key, f"must be positive, got {value:g}")
    if nonneg and value < 0:
        raise ctx.error(key, f"must not be negative, got {value:g}")
    return value


def _int(ctx: _Ctx, table: dict, key: str, default: int | None = None, *, required: bool = False) -> int | None:
    if key not in table:
        if required:
            raise ctx.error(key, "missing required key")
        return default
    value = table[key]
    if isinstance(value, bool) or not isinstance(value, int):
        raise ctx.error(key, f"must be an integer, got {_describe(value)}")
    return value


def _string(ctx: _Ctx, table: dict, key: str, default: str | None = None, *, required: bool = False,
            choices: tuple[str, ...] | None = None) -> str | None:
    if key not in table:
        if required:
            raise ctx.error(key, "missing required key")
        return default
    value = table[key]
    if not isinstance(value, str):
        raise ctx.error(key, f"must be a string, got {_describe(value)}")
    if choices is not None and value not in choices:
        close = difflib.get_close_matches(value, choices, n=1, cutoff=0.5)
        hint = f"; did you mean '{close[0]}'?" if close else ""
        raise ctx.error(key, f"must be one of {', '.join(repr(c) for c in choices)}, got {value!r}{hint}")
    return value


def _bool(ctx: _Ctx, table: dict, key: str, default: bool) -> bool:
    if key not in table:
        return default
    value = table[key]
    if not isinstance(value, bool):
        raise ctx.error(key, f"must be true or false, got {_describe(value)}")
    return value


def _vector(ctx: _Ctx, table: dict, key: str, length: int, default: list[float] | None = None, *,
            required: bool = False) -> np.ndarray | None:
    if key not in table:
        if required:
            raise ctx.error(key, "missing required key")
        return None if default is None else np.asarray(default, dtype=float)
    value = table[key]
    if not isinstance(value, list) or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in value):
        raise ctx.error(key, f"must be a list of {length} numbers, got {_describe(value)}")
    if len(value) != length:
        raise ctx.error(key, f"must have {length} entries, got {len(value)}")
    arr = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise ctx.error(key, f"must hold finite numbers, got {_describe(value)}")
    return arr


def _table(ctx: _Ctx, parent: dict, key: str, *, required: bool = False) -> dict | None:
    if key not in parent:
        if required:
            raise ctx.error(key, "missing required table")
        return None
    value = parent[key]
    if not isinstance(value, dict):
        raise ctx.error(key, f"must be a table, got {_describe(value)}")
    return value


def _name_table(ctx: _Ctx, table: dict, key: str) -> dict[str, Any]:
    """An inline table of name -> number (or, for params, number or matrix)."""
    if key not in table:
        return {}
    value = table[key]
    if not isinstance(value, dict):
        raise ctx.error(key, f"must be a table of name = number, got {_describe(value)}")
    out: dict[str, Any] = {}
    for name, v in value.items():
        if isinstance(v, list):
            try:
                arr = np.asarray(v, dtype=float)
            except (TypeError, ValueError):
                problem = f"must be a number or a matrix of numbers, got {_describe(v)}"
                raise ctx.error(f"{key}.{name}", problem) from None
            if not np.all(np.isfinite(arr)):
                raise ctx.error(f"{key}.{name}", "must hold finite numbers")
            out[name] = arr
            continue
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ctx.error(f"{key}.{name}", f"must be a number, got {_describe(v)}")
        if not math.isfinite(float(v)):
            raise ctx.error(f"{key}.{name}", f"must be a finite number, got {v}")
        out[name] = float(v)
    return out


# --------------------------------------------------------------------------------------------------
# Parsed form


@dataclass
class Obstacle:
    shape: str
    index: int
    min: np.ndarray | None = None
    max: np.ndarray | None = None
    center: np.ndarray | None = None
    radius: float | None = None
    z_min: float | None = None
    z_max: float | None = None
    file: Path | None = None
    threshold: float = 0.5
    occupied: np.ndarray | None = None  # image: bool rows x cols, row 0 at y = upper


@dataclass
class World:
    dims: int
    lower: np.ndarray
    upper: np.ndarray
    resolution: float
    boundary: str = "obstacle"
    margin: float | None = None
    obstacles: list[Obstacle] = field(default_factory=list)

    def shape(self) -> tuple[int, ...]:
        return tuple(int(round((self.upper[k] - self.lower[k]) / self.resolution)) + 1 for k in range(self.dims))


@dataclass
class FieldSpec:
    type: str
    speed: float = 1.0
    goal: np.ndarray | None = None
    goal_radius: float | None = None
    slow_radius: float = 1.0
    formulation: str = "scaled"
    target: np.ndarray | None = None
    point: np.ndarray | None = None
    direction: np.ndarray | None = None
    approach_angle: float = math.pi / 3
    gain: float = 1.0
    altitude: float | None = None
    altitude_gain: float = 1.0
    extra: dict[str, Any] = field(default_factory=dict)


@dataclass
class Vehicle:
    name: str
    model: str
    position: np.ndarray
    state: dict[str, float]
    control: dict[str, float]
    params: dict[str, Any]
    field: FieldSpec | None
    controller: dict[str, Any]
    radius: float = 0.5
    avoid: bool = False
    replan_rate: float = 5.0
    table: str = "vehicle"


@dataclass
class Simulation:
    t_end: float = 30.0
    output_dt: float = 0.01
    rtol: float = 1e-6
    atol: float = 1e-9
    goal_tolerance: float = 0.05
    noise: dict[str, Any] | None = None
    jacobian: str = "difference"


@dataclass
class Scenario:
    path: Path
    name: str
    world: World | None
    vehicles: list[Vehicle]
    simulation: Simulation
    expect: dict[str, Any]
    raw: dict[str, Any]

    @property
    def vehicle(self) -> Vehicle:
        return self.vehicles[0]

    def error(self, table: str, key: str | None, problem: str) -> ScenarioError:
        return _Ctx(self.path, table).error(key, problem)


# --------------------------------------------------------------------------------------------------
# Tables


def _parse_obstacle(ctx: _Ctx, table: dict, dims: int, index: int, base: Path) -> Obstacle:
    shape = _string(ctx, table, "shape", required=True, choices=SHAPES)
    known = {
        "box": ["shape", "min", "max"],
        "sphere": ["shape", "center", "radius"],
        "cylinder": ["shape", "center", "radius", "z_min", "z_max"],
        "image": ["shape", "file", "threshold", "z_min", "z_max"],
    }[shape]
    required = {"box": ("min", "max"), "sphere": ("center", "radius"),
                "cylinder": ("center", "radius", "z_min", "z_max"), "image": ("file",)}[shape]
    _check_keys(ctx, table, known, required)
    ob = Obstacle(shape=shape, index=index)
    if shape == "box":
        ob.min = _vector(ctx, table, "min", dims, required=True)
        ob.max = _vector(ctx, table, "max", dims, required=True)
        for k in range(dims):
            if not ob.max[k] > ob.min[k]:
                axis = "xyz"[k]
                raise ctx.error("max", f"must exceed min on every axis (axis {axis}: {ob.max[k]:g} <= {ob.min[k]:g})")
    elif shape == "sphere":
        ob.center = _vector(ctx, table, "center", dims, required=True)
        ob.radius = _number(ctx, table, "radius", required=True, positive=True)
    elif shape == "cylinder":
        if dims != 3:
            raise ctx.error("shape", "a cylinder needs a 3-D world (use a sphere, a disk, in 2-D)")
        ob.center = _vector(ctx, table, "center", 2, required=True)
        ob.radius = _number(ctx, table, "radius", required=True, positive=True)
        ob.z_min = _number(ctx, table, "z_min", required=True)
        ob.z_max = _number(ctx, table, "z_max", required=True)
        if not ob.z_max > ob.z_min:
            raise ctx.error("z_max", f"must exceed z_min ({ob.z_max:g} <= {ob.z_min:g})")
    else:
        name = _string(ctx, table, "file", required=True)
        ob.file = (base / name).resolve() if not os.path.isabs(name) else Path(name)
        ob.threshold = _number(ctx, table, "threshold", 0.5)
        if not 0.0 < ob.threshold <= 1.0:
            raise ctx.error("threshold", f"must lie in (0, 1], got {ob.threshold:g}")
        ob.z_min = _number(ctx, table, "z_min")
        ob.z_max = _number(ctx, table, "z_max")
        if dims == 2 and (ob.z_min is not None or ob.z_max is not None):
            raise ctx.error("z_min" if ob.z_min is not None else "z_max", "applies to 3-D worlds only")
        ob.occupied = load_occupancy(ctx, ob.file, ob.threshold)
    return ob


def load_occupancy(ctx: _Ctx, path: Path, threshold: float) -> np.ndarray:
    """Occupancy from an image: pixels darker than threshold (grey level / 255) are obstacles."""
    return load_grey(ctx, path, "file") < threshold


def load_grey(ctx: _Ctx, path: Path, key: str) -> np.ndarray:
    """An image as grey levels / 255 in [0, 1], rows top (y = upper) to bottom."""
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(path) as img:
            grey = np.asarray(img.convert("L"), dtype=float) / 255.0
    except FileNotFoundError:
        raise ctx.error(key, f"image file not found: {path}") from None
    except (UnidentifiedImageError, OSError, ValueError) as exc:
        raise ctx.error(key, f"cannot read image {path}: {exc}") from None
    if grey.ndim != 2 or grey.size == 0:
        raise ctx.error(key, f"image {path} has no pixels")
    return grey


def _parse_world(ctx: _Ctx, table: dict, base: Path) -> World:
    _check_keys(ctx, table, ["dims", "lower", "upper", "resolution", "boundary", "margin", "obstacles"],
                ("dims", "lower", "upper", "resolution"))
    dims = _int(ctx, table, "dims", required=True)
    if dims not in (2, 3):
        raise ctx.error("dims", f"must be 2 or 3, got {dims}")
    lower = _vector(ctx, table, "lower", dims, required=True)
    upper = _vector(ctx, table, "upper", dims, required=True)
    for k in range(dims):
        if not upper[k] > lower[k]:
            raise ctx.error("upper", f"must exceed lower on every axis (axis {'xyz'[k]}: {upper[k]:g} <= {lower[k]:g})")
    resolution = _number(ctx, table, "resolution", required=True, positive=True)
    for k in range(dims):
        cells = (upper[k] - lower[k]) / resolution
        if round(cells) < 2 or abs(cells - round(cells)) > 1e-6 * max(1.0, round(cells)):
            raise ctx.error("resolution", f"must divide the extent of axis {'xyz'[k]} into a whole number of "
                                          f"at least 2 cells ({upper[k] - lower[k]:g} / {resolution:g} = {cells:.6g})")
    boundary = _string(ctx, table, "boundary", "obstacle", choices=("obstacle", "open"))
    margin = _number(ctx, table, "margin", nonneg=True)
    obstacles = []
    raw_obs = table.get("obstacles", [])
    if not isinstance(raw_obs, list) or any(not isinstance(o, dict) for o in raw_obs):
        raise ctx.error("obstacles", "must be an array of tables ([[world.obstacles]])")
    for i, ob in enumerate(raw_obs):
        octx = ctx.sub(f"obstacles.{i}")
        parsed = _parse_obstacle(octx, ob, dims, i, base)
        if parsed.shape == "image" and dims == 3:
            z0 = parsed.z_min if parsed.z_min is not None else lower[2]
            z1 = parsed.z_max if parsed.z_max is not None else upper[2]
            if not z1 > z0:
                raise octx.error("z_max", f"must exceed z_min ({z1:g} <= {z0:g})")
        obstacles.append(parsed)
    return World(dims=dims, lower=lower, upper=upper, resolution=resolution, boundary=boundary, margin=margin,
                 obstacles=obstacles)


_FIELD_KEYS = {
    "harmonic": ["goal", "goal_radius", "slow_radius", "formulation"],
    "attractor": ["target", "slow_radius"],
    "line": ["point", "direction", "approach_angle", "gain"],
    "orbit": ["center", "radius", "altitude", "clockwise", "approach_angle", "gain"],
    "spiral": ["center", "altitude", "spacing"],
    "directional": ["goal", "goal_radius", "slow_radius", "sigma_forward", "sigma_backward", "regions"],
    "weighted": ["goal", "goal_radius", "slow_radius", "start_radius", "fitness", "default_fitness",
                 "fitness_regions"],
}


def _parse_field(ctx: _Ctx, table: dict, world: World | None, base: Path = Path(".")) -> FieldSpec:
    ftype = _string(ctx, table, "type", required=True, choices=FIELD_TYPES)
    known = ["type", "speed", "altitude_gain"] + _FIELD_KEYS[ftype]
    if "altitude" not in known:
        known.append("altitude")
    _check_keys(ctx, table, known)
    spec = FieldSpec(type=ftype)
    spec.speed = _number(ctx, table, "speed", 1.0, positive=True)
    spec.altitude = _number(ctx, table, "altitude")
    spec.altitude_gain = _number(ctx, table, "altitude_gain", 1.0, nonneg=True)
    if ftype in ("harmonic", "directional", "weighted"):
        if world is None:
            raise ctx.error("type", f"a {ftype} field needs a [world] table")
        spec.goal = _vector(ctx, table, "goal", world.dims, required=True)
        spec.goal_radius = _number(ctx, table, "goal_radius", positive=True)
        spec.slow_radius = _number(ctx, table, "slow_radius", 1.0, nonneg=True)
        spec.formulation = _string(ctx, table, "formulation", "scaled", choices=("scaled", "direct"))
        if ftype == "directional":
            spec.formulation = "scaled"
            spec.extra["sigma_forward"] = _number(ctx, table, "sigma_forward", 1.0, positive=True)
            spec.extra["sigma_backward"] = _number(ctx, table, "sigma_backward", 0.01, positive=True)
            regions = table.get("regions", [])
            if not isinstance(regions, list) or not regions or any(not isinstance(r, dict) for r in regions):
                raise ctx.error("regions", "must be a non-empty array of tables ([[field.regions]])")
            parsed = []
            for i, reg in enumerate(regions):
                rctx = ctx.sub(f"regions.{i}")
                if "direction" not in reg:
                    raise rctx.error("direction", "missing required key")
                direction = _vector(rctx, reg, "direction", world.dims, required=True)
                if not np.linalg.norm(direction) > 0:
                    raise rctx.error("direction", "must not be the zero vector")
                shape_table = {k: v for k, v in reg.items() if k != "direction"}
                if shape_table.get("shape") == "image":
                    raise rctx.error("shape", "directional regions take box, sphere or cylinder")
                ob = _parse_obstacle(rctx, shape_table, world.dims, i, Path("."))
                parsed.append((ob, direction / np.linalg.norm(direction)))
            spec.extra["regions"] = parsed
        if ftype == "weighted":
            spec.formulation = "scaled"
            spec.extra["start_radius"] = _number(ctx, table, "start_radius", None, positive=True)
            spec.extra["default_fitness"] = _number(ctx, table, "default_fitness", 1.0, nonneg=True)
            if spec.extra["default_fitness"] > 1.0:
                raise ctx.error("default_fitness", f"must lie in [0, 1], got {spec.extra['default_fitness']:g}")
            spec.extra["fitness_image"] = None
            if "fitness" in table:
                name = _string(ctx, table, "fitness")
                fpath = (base / name).resolve() if not os.path.isabs(name) else Path(name)
                spec.extra["fitness_image"] = load_grey(ctx, fpath, "fitness")
            regions = table.get("fitness_regions", [])
            if not isinstance(regions, list) or any(not isinstance(r, dict) for r in regions):
                raise ctx.error("fitness_regions", "must be an array of tables ([[field.fitness_regions]])")
            parsed = []
            for i, reg in enumerate(regions):
                rctx = ctx.sub(f"fitness_regions.{i}")
                value = _number(rctx, reg, "value", required=True, nonneg=True)
                if value > 1.0:
                    raise rctx.error("value", f"must lie in [0, 1], got {value:g}")
                shape_table = {k: v for k, v in reg.items() if k != "value"}
                if shape_table.get("shape") == "image":
                    raise rctx.error("shape", "fitness regions take box, sphere or cylinder (images: `fitness`)")
                parsed.append((_parse_obstacle(rctx, shape_table, world.dims, i, base), value))
            spec.extra["fitness_regions"] = parsed
        if ftype not in PLANNER_FIELDS:
            raise ctx.error("type", f"the {ftype!r} planner is not available in this release (available: "
                                    f"{', '.join(PLANNER_FIELDS + ('attractor', 'line', 'orbit', 'spiral'))})")
    elif ftype == "attractor":
        spec.target = _vector(ctx, table, "target", 3, required=True)
        spec.slow_radius = _number(ctx, table, "slow_radius", 1.0, nonneg=True)
    elif ftype == "line":
        spec.point = _vector(ctx, table, "point", 3, required=True)
        spec.direction = _vector(ctx, table, "direction", 3, required=True)
        if not np.linalg.norm(spec.direction) > 0:
            raise ctx.error("direction", "must not be the zero vector")
        spec.approach_angle = _number(ctx, table, "approach_angle", math.pi / 3)
        spec.gain = _number(ctx, table, "gain", 1.0, nonneg=True)
    elif ftype == "orbit":
        spec.extra["center"] = _vector(ctx, table, "center", 2, required=True)
        spec.extra["radius"] = _number(ctx, table, "radius", required=True, positive=True)
        spec.altitude = _number(ctx, table, "altitude", required=True)
        spec.extra["clockwise"] = _bool(ctx, table, "clockwise", False)
        spec.approach_angle = _number(ctx, table, "approach_angle", math.pi / 3)
        spec.gain = _number(ctx, table, "gain", 1.0, nonneg=True)
    else:  # spiral
        spec.extra["center"] = _vector(ctx, table, "center", 2, required=True)
        spec.altitude = _number(ctx, table, "altitude", required=True)
        spec.extra["spacing"] = _number(ctx, table, "spacing", 1.0, positive=True)
    return spec


def _parse_vehicle(ctx: _Ctx, table: dict, world: World | None, multi: bool, index: int) -> Vehicle:
    known = ["model", "position", "state", "control", "params"]
    if multi:
        known += ["name", "radius", "avoid", "replan_rate", "field", "controller"]
    _check_keys(ctx, table, known, ("model", "position") + (("name",) if multi else ()))
    name = _string(ctx, table, "name", f"vehicle{index}") if multi else "vehicle"
    model = _string(ctx, table, "model", required=True)
    position = _vector(ctx, table, "position", 3, required=True)
    veh = Vehicle(name=name, model=model, position=position, state=_name_table(ctx, table, "state"),
                  control=_name_table(ctx, table, "control"), params=_name_table(ctx, table, "params"),
                  field=None, controller={}, table=ctx.table)
    if multi:
        veh.radius = _number(ctx, table, "radius", 0.5, positive=True)
        veh.avoid = _bool(ctx, table, "avoid", False)
        veh.replan_rate = _number(ctx, table, "replan_rate", 5.0, positive=True)
    return veh


def _parse_controller(ctx: _Ctx, table: dict) -> dict[str, Any]:
    _check_keys(ctx, table, ["k_u", "k_lambda", "u_min", "u_max", "barrier_gain"])
    out: dict[str, Any] = {
        "k_u": _number(ctx, table, "k_u", 1.0, positive=True),
        "k_lambda": _number(ctx, table, "k_lambda", 1.0, positive=True),
        "u_min": _name_table(ctx, table, "u_min"),
        "u_max": _name_table(ctx, table, "u_max"),
        "barrier_gain": _number(ctx, table, "barrier_gain", None, positive=True),
    }
    for name, lo in out["u_min"].items():
        hi = out["u_max"].get(name)
        if hi is not None and not lo <= hi:
            raise ctx.error(f"u_min.{name}", f"exceeds u_max.{name} ({lo:g} > {hi:g})")
    return out


def _parse_simulation(ctx: _Ctx, table: dict) -> Simulation:
    _check_keys(ctx, table, ["t_end", "output_dt", "rtol", "atol", "goal_tolerance", "noise", "jacobian"])
    sim = Simulation(
        t_end=_number(ctx, table, "t_end", 30.0, positive=True),
        output_dt=_number(ctx, table, "output_dt", 0.01, positive=True),
        rtol=_number(ctx, table, "rtol", 1e-6, positive=True),
        atol=_number(ctx, table, "atol", 1e-9, positive=True),
        goal_tolerance=_number(ctx, table, "goal_tolerance", 0.05, positive=True),
        jacobian=_string(ctx, table, "jacobian", "difference", choices=("difference", "exact")),
    )
    noise = _table(ctx, table, "noise")
    if noise is not None:
        nctx = ctx.sub("noise")
        _check_keys(nctx, noise, ["std", "seed", "rate"], ("std",))
        std = _name_table(nctx, noise, "std")
        for k, v in std.items():
            if not (isinstance(v, float) and v >= 0):
                raise nctx.error(f"std.{k}", f"must be a non-negative number, got {v}")
        sim.noise = {"std": std, "seed": _int(nctx, noise, "seed", 0), "rate": _number(nctx, noise, "rate", 20.0,
                                                                                        positive=True)}
    return sim


_EXPECT_KEYS = ["status", "final_distance_max", "max_abs_control_max", "min_separation_min", "min_clearance_min",
                "flat_cells_max", "path_length_max", "kinematic_deviation_max_max", "kinematic_deviation_mean_max",
                "kinematic_deviation_max_min"]


def _parse_expect(ctx: _Ctx, table: dict) -> dict[str, Any]:
    _check_keys(ctx, table, _EXPECT_KEYS)
    out: dict[str, Any] = {}
    for key, value in table.items():
        if key == "status":
            if isinstance(value, str):
                out[key] = [value]
            elif isinstance(value, list) and all(isinstance(v, str) for v in value):
                out[key] = list(value)
            else:
                raise ctx.error(key, f"must be a status string or a list of them, got {_describe(value)}")
        else:
            out[key] = _number(ctx, table, key)
    return out


def load_scenario(path: str | os.PathLike) -> Scenario:
    """Read and validate a scenario file; raise ScenarioError (one line: file, table, key) on bad input."""
    path = Path(path)
    try:
        text = path.read_bytes().decode("utf-8")
    except FileNotFoundError:
        raise ScenarioError(f"{path}: no such scenario file", path, "", None) from None
    except IsADirectoryError:
        raise ScenarioError(f"{path}: is a directory, not a scenario file", path, "", None) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{path}: cannot read: {exc}", path, "", None) from None
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        msg = str(exc)
        if "at end of document" in msg:
            msg = msg.replace("at end of document", f"at end of document, line {text.count(chr(10)) + 1}")
        raise ScenarioError(f"{path}: TOML syntax error: {msg}", path, "", None) from None
    return parse_scenario(raw, path)


def parse_scenario(raw: dict[str, Any], path: Path) -> Scenario:
    top = _Ctx(path, "")
    multi = "vehicles" in raw
    known = ["name", "command", "world", "simulation", "expect"] + (
        ["vehicles"] if multi else ["vehicle", "field", "controller"])
    if multi:
        for key in ("vehicle", "field", "controller"):
            if key in raw:
                raise top.error(key, "a scenario with [[vehicles]] takes no top-level [vehicle], [field], [controller]")
    _check_keys(top, raw, known)
    name = _string(top, raw, "name", path.stem)
    _string(top, raw, "command", "run", choices=("run", "plan"))
    base = path.parent
    world_t = _table(top, raw, "world")
    world = _parse_world(_Ctx(path, "world"), world_t, base) if world_t is not None else None
    sim_t = _table(top, raw, "simulation")
    simulation = _parse_simulation(_Ctx(path, "simulation"), sim_t) if sim_t is not None else Simulation()
    exp_t = _table(top, raw, "expect")
    expect = _parse_expect(_Ctx(path, "expect"), exp_t) if exp_t is not None else {}

    vehicles: list[Vehicle] = []
    if multi:
        items = raw["vehicles"]
        if not isinstance(items, list) or not items or any(not isinstance(v, dict) for v in items):
            raise top.error("vehicles", "must be a non-empty array of tables ([[vehicles]])")
        seen: set[str] = set()
        for i, item in enumerate(items):
            ctx = _Ctx(path, f"vehicles.{i}")
            veh = _parse_vehicle(ctx, item, world, True, i)
            if veh.name in seen:
                raise ctx.error("name", f"duplicate vehicle name {veh.name!r}")
            seen.add(veh.name)
            f_t = _table(ctx, item, "field", required=True)
            veh.field = _parse_field(ctx.sub("field"), f_t, world, base)
            c_t = _table(ctx, item, "controller")
            veh.controller = _parse_controller(ctx.sub("controller"), c_t or {})
            vehicles.append(veh)
    else:
        v_t = _table(top, raw, "vehicle", required=True)
        veh = _parse_vehicle(_Ctx(path, "vehicle"), v_t, world, False, 0)
        f_t = _table(top, raw, "field", required=True)
        veh.field = _parse_field(_Ctx(path, "field"), f_t, world, base)
        c_t = _table(top, raw, "controller")
        veh.controller = _parse_controller(_Ctx(path, "controller"), c_t or {})
        vehicles.append(veh)

    scenario = Scenario(path=path, name=name, world=world, vehicles=vehicles, simulation=simulation, expect=expect,
                        raw=raw)
    _check_geometry(scenario)
    return scenario


def _check_geometry(sc: Scenario) -> None:
    """Starts and goals inside the world and outside every obstacle."""
    world = sc.world
    if world is None:
        return
    from . import _core

    shapes = build_shapes(world)
    d = world.dims
    for veh in sc.vehicles:
        pos = veh.position[:d]
        if np.any(pos < world.lower) or np.any(pos > world.upper):
            raise sc.error(veh.table, "position", f"lies outside the world {_box(world)}: {_fmt(veh.position)}")
        if shapes and _core.signed_distances(shapes, pos[None, :])[0] <= 0.0:
            raise sc.error(veh.table, "position", f"lies inside an obstacle: {_fmt(veh.position)}")
        spec = veh.field
        if spec is not None and spec.goal is not None:
            table = "field" if veh.table == "vehicle" else f"{veh.table}.field"
            if np.any(spec.goal < world.lower) or np.any(spec.goal > world.upper):
                raise sc.error(table, "goal", f"lies outside the world {_box(world)}: {_fmt(spec.goal)}")
            if shapes and _core.signed_distances(shapes, spec.goal[None, :])[0] <= 0.0:
                raise sc.error(table, "goal", f"lies inside an obstacle: {_fmt(spec.goal)}")


def _fmt(v: np.ndarray) -> str:
    return "[" + ", ".join(f"{x:g}" for x in v) + "]"


def _box(world: World) -> str:
    return f"{_fmt(world.lower)} .. {_fmt(world.upper)}"


def build_shapes(world: World) -> list:
    """The obstacles as C++ shapes (the geometry as given)."""
    from . import _core

    d = world.dims
    shapes = []
    for ob in world.obstacles:
        if ob.shape == "box":
            shapes.append(_core.BoxShape(d, _pad3(ob.min), _pad3(ob.max)))
        elif ob.shape == "sphere":
            shapes.append(_core.SphereShape(d, _pad3(ob.center), ob.radius))
        elif ob.shape == "cylinder":
            shapes.append(_core.CylinderShape(ob.center[0], ob.center[1], ob.radius, ob.z_min, ob.z_max))
        else:
            z0 = ob.z_min if ob.z_min is not None else (world.lower[2] if d == 3 else 0.0)
            z1 = ob.z_max if ob.z_max is not None else (world.upper[2] if d == 3 else 0.0)
            shapes.append(_core.ImageShape(d, ob.occupied.astype(np.uint8), world.lower[0], world.upper[0],
                                           world.lower[1], world.upper[1], z0, z1))
    return shapes


def _pad3(v: np.ndarray) -> list[float]:
    out = [0.0, 0.0, 0.0]
    out[: len(v)] = [float(x) for x in v]
    return out
