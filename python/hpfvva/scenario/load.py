"""Reading a scenario file: TOML, then the typed models, then the checks that need the whole file (vector
lengths from world.dims, images). Every problem is a ScenarioError whose message is one line naming the file,
the table and the key."""

from __future__ import annotations

import difflib
import os
import re
import stat
import tomllib
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import ValidationError

from ..errors import ScenarioError
from . import model as M
from .images import MAX_IMAGE_PIXELS, ImageError, read_image  # noqa: F401 - MAX_IMAGE_PIXELS: load's public name

# the registry of tables, tags and arrays of tables, read from the models
_REG = M.REGISTRY


def error(path: Path, table: str, key: str | None, problem: str) -> ScenarioError:
    where = f"[{table}]" if table else "top level"
    if key:
        where += f" {key}"
    return ScenarioError(f"{path}: {where}: {problem}", path, table, key)


def _describe(value: Any) -> str:
    return M._describe(value)


def _split(loc: tuple) -> tuple[list, str | None, type | None]:
    """(table parts, key, class of the table) of a pydantic error location, tags dropped."""
    parts: list = []
    cls: type | None = M.Scenario
    i = 0
    while i < len(loc):
        el = loc[i]
        if isinstance(el, int):
            parts.append(el)
        elif el in _REG.tags and parts and (isinstance(parts[-1], int) or parts[-1] == "field"):
            cls = _REG.tags[el]
        elif el in _REG.tables and cls is not None and el in getattr(cls, "model_fields", {}) and i < len(loc) - 1:
            parts.append(el)
            cls = _REG.tables[el]
        else:
            break
        i += 1
    key = ".".join(str(x) for x in loc[i:]) if i < len(loc) else None
    return parts, key, cls


def _choices(expected: str) -> list[str]:
    quoted = re.findall(r"'([^']*)'", expected)
    return quoted or [x.strip() for x in re.split(r",| or ", expected) if x.strip()]


def _message(err: dict, cls: type | None, key: str | None) -> tuple[str | None, str]:
    """The key (possibly adjusted) and the problem, in this tool's words."""
    kind, value, ctx = err["type"], err.get("input"), err.get("ctx") or {}
    got = _describe(value)
    if kind == "extra_forbidden":
        known = list(getattr(cls, "model_fields", {})) if cls is not None else []
        close = difflib.get_close_matches(str(key), known, n=1, cutoff=0.5)
        if not str(key).strip():
            return repr(key), f"unknown key {key!r} (known keys: {', '.join(known)})"
        return key, f"unknown key (did you mean '{close[0]}'?)" if close else \
            f"unknown key (known keys: {', '.join(known)})"
    if kind == "missing":
        return key, "missing required key"
    if kind in ("float_type", "float_parsing"):
        return key, f"must be a number, got {got}"
    if kind in ("int_type", "int_parsing", "int_from_float"):
        return key, f"must be an integer, got {got}"
    if kind == "string_pattern_mismatch":
        return key, (f"must be a safe file name (letters, digits, '.', '_', '-'; 1 to 64 characters, not starting "
                     f"with '.' or '-'), got {got}")
    if kind == "string_type":
        return key, f"must be a string, got {got}"
    if kind == "bool_type":
        return key, f"must be true or false, got {got}"
    if kind == "finite_number":
        return key, f"must be a finite number, got {value}"
    if kind in ("greater_than", "greater_than_equal", "less_than", "less_than_equal"):
        return key, _bound_message(cls, str(key), value, ctx)
    if kind == "literal_error":
        choices = _choices(str(ctx.get("expected", "")))
        if "'" in str(ctx.get("expected", "")) and not isinstance(value, str):
            return key, f"must be a string, got {got}"
        close = difflib.get_close_matches(str(value), choices, n=1, cutoff=0.5)
        hint = f"; did you mean '{close[0]}'?" if close else ""
        return key, f"must be one of {', '.join(repr(c) for c in choices)}, got {value!r}{hint}"
    if kind == "union_tag_invalid":
        tag = str(ctx.get("discriminator", "")).strip("'")
        choices = _choices(str(ctx.get("expected_tags", "")))
        close = difflib.get_close_matches(str(ctx.get("tag")), choices, n=1, cutoff=0.5)
        hint = f"; did you mean '{close[0]}'?" if close else ""
        return (f"{key}.{tag}" if key else tag), \
            f"must be one of {', '.join(repr(c) for c in choices)}, got {ctx.get('tag')!r}{hint}"
    if kind == "union_tag_not_found":
        tag = str(ctx.get("discriminator", "")).strip("'")
        return (f"{key}.{tag}" if key else tag), "missing required key"
    if kind in ("model_type", "dict_type", "model_attributes_type"):
        return key, f"must be a table, got {got}"
    if kind in ("list_type", "too_short"):
        array = _REG.arrays.get(str(key).rsplit(".", 1)[-1])
        if array:
            return key, f"must be a non-empty array of tables ([[{array}]])" if kind == "too_short" else \
                f"must be an array of tables ([[{array}]])"
        return key, f"must be a list, got {got}"
    return key, err.get("msg", "invalid value")


def _bound_message(cls: type | None, key: str, value: Any, ctx: dict) -> str:
    """A number outside its bounds, in words: the bounds declared on the key (its model's metadata)."""
    b = M.bounds(cls, key.split(".")[0]) if cls is not None and key.split(".")[0] in cls.model_fields else {}
    b = b or {k: ctx[k] for k in ("gt", "ge", "lt", "le") if k in ctx}
    unit = M.extra(cls, key.split(".")[0]).get("x-unit") if b and cls is not None and key.split(".")[0] in \
        cls.model_fields else None
    unit = f" {unit}" if unit else ""
    lo, hi = b.get("gt", b.get("ge")), b.get("lt", b.get("le"))
    got = f"got {value:g}" if isinstance(value, (int, float)) else f"got {_describe(value)}"
    if lo is not None and hi is not None:
        return (f"must lie in {'(' if 'gt' in b else '['}{lo:g}, {hi:g}{')' if 'lt' in b else ']'}{unit}, {got}")
    if "gt" in b:
        return f"must be positive, {got}" if b["gt"] == 0 else f"must exceed {b['gt']:g}{unit}, {got}"
    if "ge" in b:
        return f"must not be negative, {got}" if b["ge"] == 0 else f"must be at least {b['ge']:g}{unit}, {got}"
    if "lt" in b:
        return f"must be less than {b['lt']:g}{unit}, {got}"
    return f"must be at most {b['le']:g}{unit}, {got}"


def from_validation_error(exc: ValidationError, path: Path) -> ScenarioError:
    err = exc.errors(include_url=False)[0]
    parts, key, cls = _split(tuple(err["loc"]))
    key, problem = _message(err, cls, key)
    if key is None and parts:  # an error about a table as a whole
        key = str(parts.pop())
    table = ".".join(str(p) for p in parts)
    if key and "." in key and err["type"] in ("union_tag_invalid", "union_tag_not_found"):
        head, _, key = key.rpartition(".")  # the tag of the table named before it, e.g. [field] type
        table = ".".join(filter(None, [table, head]))
    if key and "." in key and err["type"] in ("model_type", "dict_type") and key.split(".")[0] in _REG.tables:
        table = ".".join(filter(None, [table, *key.split(".")[:-1]]))
        key = key.split(".")[-1]
    return error(path, table, key, problem)


# ---- checks that need the whole file -------------------------------------------------------------------


def _len(path: Path, table: str, key: str, v: np.ndarray | None, n: int) -> None:
    if v is not None and len(v) != n:
        raise error(path, table, key, f"must have {n} entries, got {len(v)}")


def _shape_checks(path: Path, table: str, ob: Any, dims: int) -> None:
    shape = ob.shape
    cls = _REG.tags[shape]  # the obstacle class of the shape (a region takes a box's, sphere's or cylinder's keys)
    required = tuple(k for k, info in cls.model_fields.items() if info.is_required() and k != "shape")
    allowed = set(cls.model_fields) | {"direction", "value"}
    for k in required:
        if getattr(ob, k, None) is None:
            raise error(path, table, k, "missing required key")
    for k in ob.model_fields_set - allowed:
        raise error(path, table, k, f"unknown key for shape {shape!r} (keys: {', '.join(sorted(required))})")
    if shape == "cylinder" and dims != 3:
        raise error(path, table, "shape", "a cylinder needs a 3-D world (use a sphere, a disk, in 2-D)")
    if shape == "box":
        _len(path, table, "min", ob.min, dims)
        _len(path, table, "max", ob.max, dims)
        for k in range(dims):
            if not ob.max[k] > ob.min[k]:
                raise error(path, table, "max", f"must exceed min on every axis (axis {'xyz'[k]}: {ob.max[k]:g} <= "
                                                f"{ob.min[k]:g})")
    elif shape == "sphere":
        _len(path, table, "center", ob.center, dims)
    elif shape == "cylinder":
        _len(path, table, "center", ob.center, 2)
        if not ob.z_max > ob.z_min:
            raise error(path, table, "z_max", f"must exceed z_min ({ob.z_max:g} <= {ob.z_min:g})")
    elif shape in ("image", "map") and dims == 2 and (ob.z_min is not None or ob.z_max is not None):
        raise error(path, table, "z_min" if ob.z_min is not None else "z_max", "applies to 3-D worlds only")
    if shape in ("image", "map") and ob.z_min is not None and ob.z_max is not None and not ob.z_max > ob.z_min:
        raise error(path, table, "z_max", f"must exceed z_min ({ob.z_max:g} <= {ob.z_min:g})")


def _read_map(path: Path, table: str, ob: Any, file: Path, dims: int) -> None:
    """Read a map obstacle's file (once per file name and resolution_map) and mark its occupied cells."""
    from .maps import OCCUPIED, UNKNOWN, MapError, read_map

    key = (file, ob.resolution_map)
    if ob._data is None or ob._key != key:
        try:
            data = read_map(file, ob.resolution_map)
        except MapError as exc:
            raise error(path, table, "file", str(exc)) from None
        if not np.all(np.isfinite(data.upper)):
            raise error(path, table, "resolution_map", f"{ob.resolution_map:g} makes the map's extent "
                        f"({data.state.shape[1]} x {data.state.shape[0]} cells) larger than any number")
        ob._data, ob._path = data, file
        ob._key = key
    data = ob._data
    if data.dims == 3:
        if dims != 3:
            raise error(path, table, "file", f"{file} is a 3-D OctoMap; it needs a 3-D world (dims = 3)")
        for k in ("z_min", "z_max"):
            if getattr(ob, k) is not None:
                raise error(path, table, k, "applies to 2-D maps only (an OctoMap places itself in z)")
    occupied = data.state == OCCUPIED
    if ob.unknown == "obstacle":
        occupied |= data.state == UNKNOWN
    ob._occupied = occupied


def map_extent(ob: Any, world: Any) -> tuple[np.ndarray, np.ndarray]:
    """The box (3 entries each; z 0 in 2-D) a map or image obstacle covers in the world."""
    lo, hi = np.zeros(3), np.zeros(3)
    if ob.shape == "image":
        lo[:2], hi[:2] = world.lower[:2], world.upper[:2]
    else:
        lo[: ob.data.dims], hi[: ob.data.dims] = ob.data.lower, ob.data.upper
    if world.dims == 3 and (ob.shape == "image" or ob.data.dims == 2):
        lo[2] = ob.z_min if ob.z_min is not None else world.lower[2]
        hi[2] = ob.z_max if ob.z_max is not None else world.upper[2]
    return lo, hi


def _world_bounds(path: Path, world: Any, maps: list) -> None:
    """lower and upper left out: the extent of the maps; with a map, the world rounded outward to whole cells."""
    d = world.dims
    for key in ("lower", "upper"):
        if getattr(world, key) is None:
            world._auto.add(key)
    if not maps:
        for key in ("lower", "upper"):
            if key in world._auto:
                raise error(path, "world", key, "missing required key (it may be left out only with a map obstacle)")
        return
    for key, pick in (("lower", np.min), ("upper", np.max)):
        if key not in world._auto:
            continue
        values = []
        for ob in maps:
            lo, hi = ob.data.bounds()  # a map turned by its yaw: the box around it
            v = np.full(d, np.nan)
            m = min(d, ob.data.dims)
            v[:m] = (lo if key == "lower" else hi)[:m]
            if d == 3 and ob.data.dims == 2:
                z = ob.z_min if key == "lower" else ob.z_max
                v[2] = np.nan if z is None else z
            values.append(v)
        arr = np.array(values)
        if d == 3 and np.all(np.isnan(arr[:, 2])):
            raise error(path, "world", key, "missing required key (a 2-D map has no z extent: give the world's "
                                            "lower and upper, or z_min and z_max on the map)")
        world.__dict__[key] = np.array([pick(arr[:, k][~np.isnan(arr[:, k])]) for k in range(d)])
    lower, upper, h = world.lower, world.upper, world.resolution
    if len(lower) == d and len(upper) == d and np.all(upper > lower):
        cells = np.ceil((upper - lower) / h - 1e-9)
        world.__dict__["upper"] = np.round(lower + cells * h, 9)  # not 15.100000000000003 in scenario.json


def read_grey(path: Path, table: str, key: str, file: Path) -> np.ndarray:
    """An image as grey levels / 255 in [0, 1], rows top (y = upper) to bottom; a regular file, pixel-capped."""
    try:
        grey = read_image(file, lambda img: np.asarray(img.convert("L"), dtype=float) / 255.0)
    except ImageError as exc:
        raise error(path, table, key, str(exc)) from None
    if grey.ndim != 2:
        raise error(path, table, key, f"image {file} has no pixels")
    return grey


def _resolve(base: Path, name: str) -> Path:
    return Path(name) if os.path.isabs(name) else (base / name).resolve()


def check(sc: M.Scenario, path: Path | None = None) -> None:
    """The checks pydantic cannot do alone: vector lengths from world.dims, tables that go together, images
    (each read once per file name)."""
    path = sc.path if path is None else path
    base = path.parent
    if sc.vehicles is not None:
        for key in ("vehicle", "field", "controller"):
            if getattr(sc, key) is not None:
                raise error(path, "", key, "a scenario with [[vehicles]] takes no top-level [vehicle], [field], "
                                           "[controller]")
        seen: set[str] = set()
        for i, v in enumerate(sc.vehicles):
            if v.name in seen:
                raise error(path, f"vehicles.{i}", "name", f"duplicate vehicle name {v.name!r}")
            seen.add(v.name)
    else:
        if sc.vehicle is None:
            raise error(path, "", "vehicle", "missing required table")
        if sc.field is None:
            raise error(path, "", "field", "missing required table")
    world = sc.world
    dims = world.dims if world is not None else 3
    if world is not None:
        maps = []
        for i, ob in enumerate(world.obstacles):
            if ob.shape == "map":
                table = f"world.obstacles.{i}"
                _shape_checks(path, table, ob, dims)
                _read_map(path, table, ob, _resolve(base, ob.file), dims)
                maps.append(ob)
        _world_bounds(path, world, maps)
        _len(path, "world", "lower", world.lower, dims)
        _len(path, "world", "upper", world.upper, dims)
        for k in range(dims):
            if not world.upper[k] > world.lower[k]:
                raise error(path, "world", "upper", f"must exceed lower on every axis (axis {'xyz'[k]}: "
                                                    f"{world.upper[k]:g} <= {world.lower[k]:g})")
        for i, ob in enumerate(world.obstacles):
            table = f"world.obstacles.{i}"
            _shape_checks(path, table, ob, dims)
            if ob.shape == "image":
                file = _resolve(base, ob.file)
                if ob._path != file or ob._grey is None:
                    ob._grey = read_grey(path, table, "file", file)
                    ob._path = file
                ob._occupied = ob._grey < ob.threshold
    for f in sc.flights:
        _len(path, f.table, "position", f.vehicle.position, 3)
        spec, ft = f.field, f.field_table
        if spec.type in M.PLANNER_FIELDS:
            if world is None:
                raise error(path, "", "world", f"missing required table (a {spec.type} field plans on the world's "
                                               "grid)")
            _len(path, ft, "goal", spec.goal, dims)
        if spec.type == "directional":
            for i, reg in enumerate(spec.regions):
                rt = f"{ft}.regions.{i}"
                _len(path, rt, "direction", reg.direction, dims)
                if not np.linalg.norm(reg.direction) > 0:
                    raise error(path, rt, "direction", "must not be the zero vector")
                _shape_checks(path, rt, reg, dims)
        if spec.type == "weighted":
            for i, reg in enumerate(spec.fitness_regions):
                _shape_checks(path, f"{ft}.fitness_regions.{i}", reg, dims)
            if spec.fitness is None:
                spec._fitness_image, spec._fitness_path = None, None
            elif spec._fitness_path != _resolve(base, spec.fitness):
                spec._fitness_path = _resolve(base, spec.fitness)
                spec._fitness_image = read_grey(path, ft, "fitness", spec._fitness_path)
        if spec.type == "attractor":
            _len(path, ft, "target", spec.target, 3)
        if spec.type == "line":
            _len(path, ft, "point", spec.point, 3)
            _len(path, ft, "direction", spec.direction, 3)
            if not np.linalg.norm(spec.direction) > 0:
                raise error(path, ft, "direction", "must not be the zero vector")
        if spec.type in ("orbit", "spiral"):
            _len(path, ft, "center", spec.center, 2)
        c = f.controller
        for name, lo in c.u_min.items():
            hi = c.u_max.get(name)
            if hi is not None and not lo <= hi:
                raise error(path, f.controller_table, f"u_min.{name}", f"exceeds u_max.{name} ({lo:g} > {hi:g})")
    _check_wind(path, sc, base)
    if sc.export.altitude == "amsl" and world is not None and world.origin is not None \
            and world.origin.datum != "amsl":
        raise error(path, "export", "altitude", '"amsl" needs [world] origin.datum = "amsl" (an ellipsoidal height '
                    "is not converted to one above sea level)")
    if sc.sensing is not None:
        if world is None:
            raise error(path, "sensing", None, "a sensing vehicle plans on the world's grid: it needs a [world] table")
        for f in sc.flights:
            if f.field.type != "harmonic":
                raise error(path, f.field_table, "type", f"a vehicle flying on what it has seen needs a harmonic field "
                                                         f"(replanned on its map), got {f.field.type!r}")
        if sc.sensing.share and not sc.multi:
            raise error(path, "sensing", "share", "applies to several vehicles ([[vehicles]])")
        if world.boundary == "open" and sc.sensing.unknown == "free":
            # Eq. (1) then has V = 1 nowhere until an obstacle is seen: a constant field, no direction to fly.
            raise error(path, "sensing", "unknown", '"free" with [world] boundary = "open" leaves eq. (1) without '
                                                    'V = 1 anywhere until an obstacle is seen (a constant field); use '
                                                    'boundary = "obstacle" (V = 1 far away, as around free space) or '
                                                    'unknown = "obstacle"')
    elif world is not None and world.boundary == "open" and not world.obstacles:
        # The same without sensing: eq. (1), (3) and the drift field set V = 1 on the obstacles only, so an open
        # world without any has a constant V and no direction anywhere (a vehicle that avoids the others has
        # them as its obstacles; eq. (4) has V = 1 on its start region).
        for f in sc.flights:
            if f.field.type in ("harmonic", "directional", "drift") and not f.avoid:
                raise error(path, "world", "boundary", f'"open" with no obstacles leaves the {f.field.type} field '
                                                       'without V = 1 anywhere (a constant field, no direction to '
                                                       'fly); add obstacles or use boundary = "obstacle"')


def _check_wind(path: Path, sc: M.Scenario, base: Path) -> None:
    """[wind]: the mean's length, the file (read once per name; its box must cover the world), the turbulence keys."""
    from .windfile import WindFileError, read_wind

    wind, world = sc.wind, sc.world
    if wind is None:
        for f in sc.flights:
            if f.field.type == "drift":
                raise error(path, f.field_table, "type", "a drift field plans with the wind: it needs a [wind] table")
        return
    _len(path, "wind", "mean", wind.mean, 3)
    if wind.turbulence is None:
        for k in ("intensity", "length_scale", "seed"):
            if getattr(wind, k) is not None:
                raise error(path, "wind", k, 'applies with turbulence = "dryden"')
    elif wind.intensity is None:
        raise error(path, "wind", "intensity", 'missing required key (turbulence = "dryden" needs the gusts\' '
                                               'standard deviation)')
    if wind.file is None:
        wind._data, wind._path = None, None
        return
    file = _resolve(base, wind.file)
    if wind._path != file or wind._data is None:
        try:
            wind._data = read_wind(file)
        except WindFileError as exc:
            raise error(path, "wind", "file", str(exc)) from None
        wind._path = file
    data = wind._data
    if world is not None:
        if data.dims > world.dims:
            raise error(path, "wind", "file", f"{file} is a 3-D wind field; it needs a 3-D world")
        d = data.dims
        lo, hi = world.lower[:d], world.upper[:d]
        tol = 1e-9 * np.maximum(1.0, np.abs(hi - lo))
        if np.any(data.lower > lo + tol) or np.any(data.upper < hi - tol):
            axis = int(np.argmax((data.lower > lo + tol) | (data.upper < hi - tol)))
            raise error(path, "wind", "file", f"the wind box [{_fmt(data.lower)} .. {_fmt(data.upper)}] does not "
                                              f"cover the world [{_fmt(lo)} .. {_fmt(hi)}] (axis {'xyz'[axis]})")


def _fmt(v: np.ndarray) -> str:
    return ", ".join(f"{x:g}" for x in v)


def parse_scenario(raw: dict[str, Any], path: Path) -> M.Scenario:
    """The typed scenario of a parsed TOML document (ScenarioError on bad input)."""
    try:
        sc = M.Scenario.model_validate(raw)
    except ValidationError as exc:
        raise from_validation_error(exc, path) from None
    sc._path = path
    check(sc, path)
    M.attach(sc)
    return sc


def read_scenario(path: str | os.PathLike) -> M.Scenario:
    """Read and validate a scenario file (the pure part: no core object is made)."""
    path = Path(path)
    try:
        st = os.stat(path)
        if stat.S_ISDIR(st.st_mode):
            raise ScenarioError(f"{path}: is a directory, not a scenario file", path, "", None)
        if not stat.S_ISREG(st.st_mode):
            raise ScenarioError(f"{path}: is not a regular file", path, "", None)
        text = path.read_bytes().decode("utf-8")
    except FileNotFoundError:
        raise ScenarioError(f"{path}: no such scenario file", path, "", None) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{path}: cannot read: {exc}", path, "", None) from None
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        msg = str(exc)
        if "at end of document" in msg:
            msg = msg.replace("at end of document", f"at end of document, line {text.count(chr(10)) + 1}")
        raise ScenarioError(f"{path}: TOML syntax error: {msg}", path, "", None) from None
    except RecursionError:  # tomllib parses nested arrays recursively: 1,000 of them exhaust the stack
        raise ScenarioError(f"{path}: nested too deeply (arrays or inline tables within one another; a scenario "
                            "needs at most a matrix)", path, "", None) from None
    try:
        return parse_scenario(raw, path)
    except RecursionError:
        raise ScenarioError(f"{path}: nested too deeply (arrays or inline tables within one another; a scenario "
                            "needs at most a matrix)", path, "", None) from None


M.cross_check = check
