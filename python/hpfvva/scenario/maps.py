"""Maps made by other tools, read as they define them: ROS map_server YAML (+ image), MovingAI .map, OctoMap .bt
and .ot.

Each becomes a MapData: one state per map cell (FREE, OCCUPIED, UNKNOWN) and the box the map covers in the world,
from the map's own resolution and origin. Problems are ScenarioErrors naming the scenario file, the obstacle's
table and the key (`file`), with the map file and what is wrong with it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

FREE, OCCUPIED, UNKNOWN = 0, 1, 2
MAX_MAP_CELLS = 50_000_000
MAX_OCTOMAP_VOXELS = 100_000_000
# MovingAI's grid maps (movingai.com/benchmarks/formats.html)
MOVINGAI_FREE = frozenset(".GS")
MOVINGAI_OBSTACLE = frozenset("@OTW")


@dataclass
class MapData:
    format: str  # "ros" | "movingai" | "octomap"
    state: np.ndarray  # uint8: rows x cols (row 0 at y = upper) or layers x rows x cols (layer 0 at z = lower)
    lower: np.ndarray  # (2,) for 2-D maps, (3,) for OctoMap
    upper: np.ndarray
    resolution: float  # the length of one map cell

    @property
    def dims(self) -> int:
        return self.state.ndim

    notes: list[str] | None = None  # what the reader must say though the map is valid (warnings)
    # ROS: the origin's yaw, the map's counterclockwise rotation about its origin (its lower-left pixel's corner,
    # `lower`): a cell's map-frame position, given by lower, upper and resolution as for yaw 0, is turned by it
    yaw: float = 0.0

    def to_world(self, q: np.ndarray) -> np.ndarray:
        """Map-frame points (x, y[, z]: rows) to the world: turned by yaw about lower."""
        q = np.array(q, dtype=float)
        if self.yaw == 0.0:
            return q
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        d = q[..., :2] - self.lower[:2]
        q[..., 0] = self.lower[0] + c * d[..., 0] - s * d[..., 1]
        q[..., 1] = self.lower[1] + s * d[..., 0] + c * d[..., 1]
        return q

    def to_map(self, p: np.ndarray) -> np.ndarray:
        """World points to the map frame (the inverse of to_world)."""
        p = np.array(p, dtype=float)
        if self.yaw == 0.0:
            return p
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        d = p[..., :2] - self.lower[:2]
        p[..., 0] = self.lower[0] + c * d[..., 0] + s * d[..., 1]
        p[..., 1] = self.lower[1] - s * d[..., 0] + c * d[..., 1]
        return p

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """The box the map covers in the world: lower and upper, or, turned by yaw, the box around its corners."""
        if self.yaw == 0.0:
            return self.lower.copy(), self.upper.copy()
        lo, hi = self.lower, self.upper
        corners = self.to_world(np.array([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]]))
        return corners.min(axis=0), corners.max(axis=0)

    def counts(self) -> dict[str, int]:
        c = np.bincount(self.state.ravel(), minlength=3)
        return {"free": int(c[FREE]), "occupied": int(c[OCCUPIED]), "unknown": int(c[UNKNOWN])}


class MapError(Exception):
    """A problem with a map file (the loader adds the scenario file, table and key)."""


def _regular(file: Path, what: str) -> None:
    from .images import regular_file

    regular_file(file, what, MapError)


def read_map(file: Path, resolution_map: float | None = None) -> MapData:
    """The map in `file`, by its extension: .yaml/.yml (ROS), .map (MovingAI), .bt and .ot (OctoMap)."""
    suffix = file.suffix.lower()
    if suffix in (".yaml", ".yml"):
        data = read_ros(file)
    elif suffix == ".map":
        data = read_movingai(file, 1.0 if resolution_map is None else resolution_map)
    elif suffix in (".bt", ".ot"):
        data = read_octomap(file)
    elif suffix in (".pgm", ".png", ".bmp", ".jpg", ".jpeg", ".tif", ".tiff"):
        raise MapError(f"map {file}: an image is half of a ROS map: give its map_server YAML, a file {file.stem}.yaml "
                       f"holding 'image: {file.name}', 'resolution: <metres per pixel>', 'origin: [x, y, 0.0]' (and "
                       "optionally 'negate: 0', 'occupied_thresh: 0.65', 'free_thresh: 0.196'); or use shape = "
                       '"image" for a plain picture')
    else:
        raise MapError(f"map {file}: unknown map format {suffix or '(no extension)'!r} (a ROS map_server .yaml, a "
                       "MovingAI .map or an OctoMap .bt or .ot)")
    if resolution_map is not None and data.format != "movingai":
        raise MapError(f"map {file}: resolution_map applies to MovingAI .map files only (a {data.format} map "
                       "carries its own resolution)")
    return data


# ---- ROS map_server -------------------------------------------------------------------------------------------


def _number(doc: dict, key: str, file: Path, default: float | None = None) -> float:
    if key not in doc:
        if default is None:
            raise MapError(f"map {file}: missing required key {key!r}")
        return default
    v = doc[key]
    if isinstance(v, str):
        # YAML 1.1 (PyYAML) reads 1e-1 and a quoted "0.05" as strings; map_server's yaml-cpp reads both as numbers
        try:
            v = float(v.strip()) if v.strip().lower().lstrip("+-") not in ("nan", "inf", "infinity", ".nan", ".inf") \
                else v
        except ValueError:
            pass
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)):
        raise MapError(f"map {file}: {key} must be a finite number, got {v!r}")
    return float(v)


def read_ros(file: Path) -> MapData:
    """A map_server map: the YAML (image, resolution, origin, occupied_thresh, free_thresh, negate, mode) and its
    image, classified per pixel as map_server's image loader does (ROS 1 map_server, nav2 map_io)."""
    import yaml

    _regular(file, "map file")
    try:
        doc = yaml.safe_load(file.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise MapError(f"cannot read map {file}: {exc}") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1})" if mark is not None else ""
        raise MapError(f"map {file}: not valid YAML{where}: {getattr(exc, 'problem', None) or exc}") from None
    except RecursionError:
        raise MapError(f"map {file}: nested too deeply to be a map_server map") from None
    if not isinstance(doc, dict):
        raise MapError(f"map {file}: not a map_server map (expected keys image, resolution, origin)")
    if "image" not in doc:
        raise MapError(f"map {file}: missing required key 'image'")
    if not isinstance(doc["image"], str) or not doc["image"]:
        raise MapError(f"map {file}: image must be a file name, got {doc['image']!r}")
    resolution = _number(doc, "resolution", file)
    if not resolution > 0:
        raise MapError(f"map {file}: resolution must be positive, got {resolution:g}")
    origin = doc.get("origin")
    if origin is None:
        raise MapError(f"map {file}: missing required key 'origin'")
    if (not isinstance(origin, list) or len(origin) != 3
            or any(isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) for v in origin)):
        raise MapError(f"map {file}: origin must be [x, y, yaw], three finite numbers, got {origin!r}")
    occ_th = _number(doc, "occupied_thresh", file, 0.65)
    free_th = _number(doc, "free_thresh", file, 0.196)
    for key, v in (("occupied_thresh", occ_th), ("free_thresh", free_th)):
        if not 0 <= v <= 1:
            raise MapError(f"map {file}: {key} must lie in [0, 1], got {v:g}")
    if not free_th <= occ_th:
        raise MapError(f"map {file}: free_thresh {free_th:g} exceeds occupied_thresh {occ_th:g}")
    negate = doc.get("negate", 0)
    if negate not in (0, 1, True, False):
        raise MapError(f"map {file}: negate must be 0 or 1, got {negate!r}")
    mode = doc.get("mode", "trinary")
    if mode not in ("trinary", "scale", "raw"):
        raise MapError(f"map {file}: mode must be one of 'trinary', 'scale', 'raw', got {mode!r}")
    # map_server ignores the keys it does not read: so does this reader
    image = Path(doc["image"])
    image = image if image.is_absolute() else file.parent / image
    pixels, alpha = _read_pixels(image, file)
    state = classify_ros(pixels, alpha, occ_th, free_th, bool(negate), mode)
    notes = []
    if mode != "raw":  # map_saver writes unknown cells grey 205 (p = 0.196): a free_thresh above it makes them free
        grey = 205.0 if not negate else 50.0
        p_grey = (255.0 - (255.0 - grey if negate else grey)) / 255.0
        if np.any(np.abs(pixels - grey) < 0.5) and p_grey < free_th:
            n = int(np.count_nonzero(np.abs(pixels - grey) < 0.5))
            notes.append(f"map {file}: free_thresh {free_th:g} makes the image's {n} unknown grey pixels "
                         f"(value {grey:g}, occupancy {p_grey:.3f}) free; map_saver writes unknown space so: set "
                         f"free_thresh to at most {p_grey:.3f} to keep it unknown")
    rows, cols = state.shape
    lower = np.array([float(origin[0]), float(origin[1])])
    upper = lower + np.array([cols, rows]) * resolution
    # the yaw as map_server gives it (a turn of exactly 0 keeps the map axis-aligned, bit for bit)
    yaw = math.remainder(float(origin[2]), 2.0 * math.pi)
    return MapData("ros", state, lower, upper, resolution, notes, yaw if yaw != 0.0 else 0.0)


def _read_pixels(image: Path, file: Path) -> tuple[np.ndarray, np.ndarray | None]:
    """The image's channel average (0..255, float) and its alpha channel (None without one)."""
    from .images import ImageError, read_image

    def channels(img) -> np.ndarray:
        if img.mode in ("I;16", "I;16B", "I;16L", "I"):
            # 16-bit PGM and PNG (Pillow gives both on 0..65535, a PGM's maxval scaled to it): scaled to 0..255, as
            # nav2's map_io (GraphicsMagick) reads them
            return (np.asarray(img, dtype=float) * (255.0 / 65535.0))[..., None]
        if img.mode == "F":
            raise ImageError(f"image {image} has floating-point pixels; map_server reads 8- and 16-bit images")
        if img.mode in ("1", "L"):
            return np.asarray(img.convert("L"), dtype=float)[..., None]
        if img.mode in ("LA", "RGBA", "PA") or (img.mode == "P" and "transparency" in img.info):
            return np.asarray(img.convert("LA" if img.mode == "LA" else "RGBA"), dtype=float)
        return np.asarray(img.convert("RGB"), dtype=float)

    try:
        arr = read_image(image, channels)
    except ImageError as exc:
        raise MapError(f"map {file}: {exc}") from None
    if arr.shape[-1] in (2, 4):  # the last channel is alpha
        return arr[..., :-1].mean(axis=-1), arr[..., -1]
    return arr.mean(axis=-1), None


def classify_ros(pixels: np.ndarray, alpha: np.ndarray | None, occupied_thresh: float, free_thresh: float,
                 negate: bool, mode: str) -> np.ndarray:
    """map_server's per-pixel rule. pixels: the channel average 0..255 (alpha excluded); alpha 0..255 or None.
    trinary: p = (255 - v) / 255 (v / 255 with negate); p > occupied_thresh occupied, p < free_thresh free, else
    unknown. scale: the same, but a pixel in between is a known, partly occupied cell (free for the planner) unless
    it is transparent (alpha 0: unknown). raw: the value is the occupancy itself (0..100; 255, i.e. -1, unknown);
    occupied above occupied_thresh x 100, above 100 unknown."""
    v = 255.0 - pixels if negate else pixels
    state = np.full(pixels.shape, FREE, dtype=np.uint8)
    if mode == "raw":
        value = np.rint(v)
        state[value > occupied_thresh * 100.0] = OCCUPIED
        state[value > 100] = UNKNOWN  # 255 is -1 (unknown); 101..254 are no occupancy: unknown too
        return state
    p = (255.0 - v) / 255.0
    occupied = p > occupied_thresh
    free = p < free_thresh
    state[occupied] = OCCUPIED
    between = ~occupied & ~free
    if mode == "trinary":
        state[between] = UNKNOWN
    elif alpha is not None:
        state[between & (alpha < 1.0)] = UNKNOWN
    return state


# ---- MovingAI ---------------------------------------------------------------------------------------------------


def read_movingai(file: Path, resolution: float) -> MapData:
    """A MovingAI grid map: 'type octile', 'height H', 'width W', 'map', then H rows of W characters; '.', 'G',
    'S' free, '@', 'O', 'T', 'W' obstacles. Row 0 at y = upper; cell (row r, column c) covers
    x in [c, c + 1] r_map, y in [H - r - 1, H - r] r_map."""
    _regular(file, "map file")
    try:
        lines = file.read_text(encoding="ascii").splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise MapError(f"cannot read map {file}: {exc}") from None
    header: dict[str, str] = {}
    i = 0
    while i < len(lines) and lines[i].strip().lower() != "map":
        parts = lines[i].split()
        if len(parts) == 2:
            header[parts[0].lower()] = parts[1]
        elif parts:
            raise MapError(f"map {file}: line {i + 1}: expected 'type', 'height', 'width' or 'map', got "
                           f"{lines[i].strip()[:40]!r}")
        i += 1
    if i == len(lines):
        raise MapError(f"map {file}: not a MovingAI map (no 'map' line)")
    try:
        height, width = int(header["height"]), int(header["width"])
    except KeyError as exc:
        raise MapError(f"map {file}: missing the {exc.args[0]!r} line") from None
    except ValueError:
        raise MapError(f"map {file}: height and width must be integers") from None
    if height < 1 or width < 1 or height * width > MAX_MAP_CELLS:
        raise MapError(f"map {file}: {width} x {height} cells (at least 1 x 1, at most {MAX_MAP_CELLS:,})")
    rows = lines[i + 1: i + 1 + height]
    if len(rows) < height:
        raise MapError(f"map {file}: {len(rows)} map rows, the header says {height}")
    extra = [n for n, line in enumerate(lines[i + 1 + height:], start=i + 2 + height) if line.strip()]
    if extra:
        raise MapError(f"map {file}: line {extra[0]}: {len(extra)} more map rows than the header's height {height}")
    state = np.empty((height, width), dtype=np.uint8)
    for r, row in enumerate(rows):
        row = row.rstrip("\r")
        if len(row) != width:
            raise MapError(f"map {file}: row {r} (line {i + 2 + r}) has {len(row)} cells, the header says {width}")
        bad = set(row) - MOVINGAI_FREE - MOVINGAI_OBSTACLE
        if bad:
            raise MapError(f"map {file}: row {r} (line {i + 2 + r}): unknown cell {sorted(bad)[0]!r} (free: . G S; "
                           "obstacles: @ O T W)")
        state[r] = [OCCUPIED if ch in MOVINGAI_OBSTACLE else FREE for ch in row]
    return MapData("movingai", state, np.zeros(2), np.array([width, height], dtype=float) * resolution, resolution)


# ---- OctoMap ----------------------------------------------------------------------------------------------------


# The OctoMap library is reached through the compiled module, which the pure scenario layer does not import:
# hpfvva's package set-up (hpfvva/__init__.py) puts _core.geometry.read_octomap here, a file reader and nothing
# more (it returns plain arrays and holds nothing).
octomap_reader: Callable[[str, int], dict[str, Any]] | None = None


def read_octomap(file: Path) -> MapData:
    """An OctoMap binary tree, by the OctoMap library (liboctomap): occupied leaves occupied, free leaves free, the
    rest of the tree's bounding box unknown, at the tree's finest resolution."""
    _regular(file, "map file")
    if octomap_reader is None:
        raise MapError(f"map {file}: OctoMap files need the compiled module (import hpfvva)")
    try:
        m: dict[str, Any] = octomap_reader(str(file), MAX_OCTOMAP_VOXELS)
    except (RuntimeError, ValueError) as exc:
        text = str(exc)
        prefix = f"read_octomap: {file}: "
        raise MapError(f"map {file}: {text[len(prefix):] if text.startswith(prefix) else text}") from None
    r = float(m["resolution"])
    lower = np.round(np.asarray(m["lower"], dtype=float) / r) * r
    state = np.asarray(m["state"], dtype=np.uint8)
    upper = lower + np.array(state.shape[::-1], dtype=float) * r
    return MapData("octomap", state, lower, upper, r)


def read_scen(file: Path) -> list[dict]:
    """A MovingAI scenario file (version 1): bucket, map, width, height, start x, y, goal x, y, optimal length
    (8-connected, diagonal sqrt 2, no corner cutting); x a column, y a row (row 0 at the top)."""
    out = []
    lines = Path(file).read_text(encoding="ascii").splitlines()
    for n, line in enumerate(lines[1:] if lines and lines[0].lower().startswith("version") else lines):
        parts = line.split()
        if not parts:
            continue
        if len(parts) != 9:
            raise MapError(f"scenario {file}: line {n + 2}: expected 9 fields, got {len(parts)}")
        out.append({"bucket": int(parts[0]), "map": parts[1], "width": int(parts[2]), "height": int(parts[3]),
                    "start": (int(parts[4]), int(parts[5])), "goal": (int(parts[6]), int(parts[7])),
                    "optimal": float(parts[8])})
    return out
