"""Mission export: the route of a plan or run output folder as waypoints a flight stack or a GIS reads.

The route (path.csv of `plan`, trajectory[-NAME].csv of `run`) is simplified (Ramer-Douglas-Peucker) to within a
tolerance, and every straight segment between consecutive waypoints is checked on the planner's grid
(field[-NAME].npz): it may pass only through points whose nearest grid node is free. With the planner's default
margin (half a cell diagonal) such a point lies outside every obstacle as given, so a segment that passes is clear
of the obstacles, not only of the nodes. A segment that fails is split at the route point farthest from it until
all pass. Geodetic coordinates come from [world] origin (x east, y north, z up) by pymap3d's ENU conversion.
"""

from __future__ import annotations

import json
import math
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

FORMATS = ("qgc", "mavlink", "geojson", "kml", "csv")
EXTENSIONS = {"qgc": "plan", "mavlink": "waypoints", "geojson": "geojson", "kml": "kml", "csv": "csv"}
GEODETIC = ("qgc", "mavlink", "geojson", "kml")


class ExportError(Exception):
    """Bad input to export (exit 2) when bad_input, else a route that cannot be exported (exit 1)."""

    def __init__(self, message: str, bad_input: bool = True):
        super().__init__(message)
        self.bad_input = bad_input


@dataclass
class Route:
    """The route of one vehicle in an output folder."""

    points: np.ndarray  # N x 3, world coordinates
    source: str  # "plan" (path.csv) or "run" (trajectory csv)
    vehicle: str | None
    grid: dict[str, np.ndarray] | None  # field.npz, where a grid exists
    goal: np.ndarray | None  # 3 entries, the field's goal (planner fields) or target
    origin: dict[str, float] | None
    dims: int
    fleet: int  # the number of [[vehicles]] (0 for a scenario with one top-level [vehicle])
    model: str = "spherical"  # the vehicle's model
    speed: float | None = None  # the field's speed (m/s): the mission's cruise and hover speed
    loiter_radius: float | None = None  # a fixed wing's loiter radius (params.loiter_radius), where given
    settings: dict[str, Any] | None = None  # the scenario's [export] table
    # the geometric shortened route's obstacles (hpfvva.route2d.Obstacles2D): its waypoints keep the margin from
    # them as geometry, checked so, rather than the grid's nearest-node sense
    keep_clear: Any = None


# ---- reading an output folder --------------------------------------------------------------------------------


def _read_csv(path: Path) -> tuple[list[str], np.ndarray]:
    import warnings

    with open(path, encoding="utf-8") as fh:
        header = fh.readline().strip().split(",")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # numpy's "input contained no data" is a damaged file, not a warning
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return header, data


# What reading a damaged output folder raises (a file truncated, replaced, or a key of scenario.json retyped).
DAMAGED = (OSError, ValueError, KeyError, IndexError, TypeError, AttributeError, EOFError, OverflowError,
           UserWarning, RuntimeWarning)


def read_route(out: Path, vehicle: str | None = None) -> Route:
    """The route, grid and geodetic origin of one vehicle of OUT (written by plan or run)."""
    out = Path(out)
    if not out.is_dir():
        raise ExportError(f"{out}: no such output folder (write it with `hpfvva plan` or `hpfvva run`)")
    scen = out / "scenario.json"
    if not scen.is_file():
        raise ExportError(f"{out}: no scenario.json (write the folder with `hpfvva plan` or `hpfvva run` of this "
                          "version)")
    try:
        sc = json.loads(scen.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise ExportError(f"{scen}: cannot read: {exc}") from None
    world = sc.get("world") or {}
    dims = int(world.get("dims", 3))
    fleet = sc.get("vehicles")
    names = [v["name"] for v in fleet] if fleet else []
    if vehicle is None and len(names) > 1:
        raise ExportError(f"{out}: the scenario has {len(names)} vehicles ({', '.join(names)}): choose one with "
                          "--vehicle NAME")
    if vehicle is not None and vehicle not in names:
        known = ", ".join(names) if names else "none by name: the scenario has one [vehicle]"
        raise ExportError(f"{out}: --vehicle {vehicle!r}: no such vehicle (vehicles: {known})")
    index = names.index(vehicle) if vehicle is not None else 0
    flight = fleet[index] if fleet else {"field": sc.get("field") or {}, "vehicle": sc.get("vehicle") or {}}
    plan_file = out / "path.csv"
    run = (out / "trajectory.csv").is_file() or any(out.glob("trajectory-*.csv"))
    multi = len(names) > 1
    if run:
        suffix = f"-{names[index]}" if multi else ""
        table = out / f"trajectory{suffix}.csv"
        header, data = _read_csv(table)
        cols = [header.index(c) for c in ("x", "y", "z")]
        points = data[:, cols]
        source = "run"
        grid_file = out / f"field{suffix}.npz"
    elif plan_file.is_file():
        if multi and index != 0:
            raise ExportError(f"{out}: `plan` wrote the path of the first vehicle ({names[0]}) only; export "
                              f"{vehicle!r} from a `run` folder")
        header, data = _read_csv(plan_file)
        points = np.zeros((len(data), 3))
        points[:, : dims] = data[:, 1: 1 + dims]
        if dims == 2:
            fld = flight.get("field") or {}
            veh = flight.get("vehicle") or flight
            alt = fld.get("altitude")
            points[:, 2] = alt if alt is not None else float((veh.get("position") or [0, 0, 0])[2])
        source = "plan"
        grid_file = out / "field.npz"
    else:
        raise ExportError(f"{out}: neither path.csv (plan) nor trajectory.csv (run): nothing to export")
    if len(points) == 0 or not np.all(np.isfinite(points)):
        raise ExportError(f"{out}: the route is empty or not finite", bad_input=False)
    grid = None
    if grid_file.is_file():
        # the file opened here: numpy leaves its own handle open when a damaged archive fails to load
        with open(grid_file, "rb") as fh, np.load(fh, allow_pickle=False) as z:
            grid = {k: z[k] for k in ("obstacle", "lower", "upper", "spacing")}
            # 2-D: the obstacle polygons for --route shortened (read as they are; built only when asked for)
            grid.update({k: z[k] for k in ("obstacles_wkb", "margin") if dims == 2 and k in z})
    fld = flight.get("field") or {}
    goal = fld.get("goal") or fld.get("target")
    goal3 = None
    if goal is not None:
        goal3 = np.zeros(3)
        goal3[: len(goal)] = goal
        if len(goal) == 2:
            goal3[2] = points[-1, 2]
    origin = world.get("origin")
    if origin is not None:  # scenario.json is JSON: NaN and absurd latitudes pass json, not the geodesy
        bounds = {"lat": 90.0, "lon": 180.0, "alt": 1e7}
        for k, limit in bounds.items():
            v = origin.get(k, 0.0)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (abs(float(v)) <= limit):
                raise ExportError(f"{out}/scenario.json: [world] origin.{k} = {v!r} is not a {k} "
                                  f"(|{k}| <= {limit:g})")
    veh = flight.get("vehicle") or {}
    params = veh.get("params") or {}
    speed = fld.get("speed")
    radius = params.get("loiter_radius")
    if not (isinstance(radius, (int, float)) and radius > 0):  # the run's default: half of goal_tolerance
        tol = (sc.get("simulation") or {}).get("goal_tolerance", 0.05)
        radius = 0.5 * float(tol) if isinstance(tol, (int, float)) and not isinstance(tol, bool) else None
    return Route(points, source, names[index] if names else None, grid, goal3, origin, dims, len(names),
                 model=str(veh.get("model") or "spherical"),
                 speed=float(speed) if isinstance(speed, (int, float)) and not isinstance(speed, bool) else None,
                 loiter_radius=float(radius) if isinstance(radius, (int, float)) and radius > 0 else None,
                 settings=sc.get("export") if isinstance(sc.get("export"), dict) else {})


# ---- simplification and the segment check ---------------------------------------------------------------------


def _rdp(points: np.ndarray, tol: float) -> list[int]:
    """Indices kept by Ramer-Douglas-Peucker: every dropped point within tol of the segment that replaces it."""
    keep = [0, len(points) - 1]
    stack = [(0, len(points) - 1)]
    while stack:
        a, b = stack.pop()
        if b <= a + 1:
            continue
        i, d = _farthest(points, a, b)
        if d > tol:
            keep.append(i)
            stack += [(a, i), (i, b)]
    return sorted(set(keep))


def _farthest(points: np.ndarray, a: int, b: int) -> tuple[int, float]:
    """The index strictly between a and b farthest from segment a-b, and its distance."""
    p, q = points[a], points[b]
    seg = q - p
    inner = points[a + 1: b]
    L2 = float(seg @ seg)
    t = np.clip((inner - p) @ seg / L2, 0.0, 1.0) if L2 > 0 else np.zeros(len(inner))
    d = np.linalg.norm(inner - (p + t[:, None] * seg), axis=1)
    k = int(np.argmax(d))
    return a + 1 + k, float(d[k])


def segment_blocked(grid: dict[str, np.ndarray], dims: int, p: np.ndarray, q: np.ndarray) -> np.ndarray | None:
    """None if every point of segment p-q has a free nearest grid node; else the first point that does not.

    The nearest node of a point is the centre of the grid's dual cell (a box of side h) that holds it: the segment
    is walked through the dual cells it crosses (Amanatides and Woo), exactly, a corner crossing visiting every
    cell that meets the corner."""
    obstacle = np.asarray(grid["obstacle"]).astype(bool)
    lower = np.asarray(grid["lower"], dtype=float)[:dims]
    h = float(grid["spacing"])
    shape = obstacle.shape[:dims]
    if obstacle.ndim > dims:
        obstacle = obstacle.reshape(shape)
    a, b = (np.asarray(p, float)[:dims] - lower) / h, (np.asarray(q, float)[:dims] - lower) / h

    def blocked(cell: tuple[int, ...]) -> bool:
        idx = tuple(min(max(c, 0), n - 1) for c, n in zip(cell, shape, strict=True))
        return bool(obstacle[idx])

    cell = [int(math.floor(x + 0.5)) for x in a]
    end = [int(math.floor(x + 0.5)) for x in b]
    if blocked(tuple(cell)):
        return np.asarray(p, float)
    d = b - a
    d = [float(v) for v in d]
    step = [1 if v > 0 else -1 for v in d]
    t_max, t_delta = [], []
    for k in range(dims):
        if abs(d[k]) < 1e-12:  # parallel to the axis's cell faces (to 1e-12 of a cell over the segment)
            t_max.append(math.inf)
            t_delta.append(math.inf)
        else:
            boundary = cell[k] + (0.5 if d[k] > 0 else -0.5)
            t_max.append((boundary - a[k]) / d[k])
            t_delta.append(1.0 / abs(d[k]))
    eps = 1e-12
    for _ in range(sum(abs(e - c) for e, c in zip(end, cell, strict=True)) + 2 * dims + 2):
        t = min(t_max)
        if t > 1.0 + eps or cell == end:
            return None
        axes = [k for k in range(dims) if t_max[k] <= t + eps]
        if len(axes) > 1:  # through a corner or an edge: every cell that meets it
            for mask in range(1, 1 << len(axes)):
                c = list(cell)
                for j, k in enumerate(axes):
                    if mask >> j & 1:
                        c[k] += step[k]
                if blocked(tuple(c)):
                    return lower + h * (a + min(t, 1.0) * np.asarray(d))
        for k in axes:
            cell[k] += step[k]
            t_max[k] += t_delta[k]
        if blocked(tuple(cell)):
            return lower + h * (a + min(t, 1.0) * np.asarray(d))
    return None


def _blocked(route: Route, p: np.ndarray, q: np.ndarray) -> np.ndarray | None:
    """Where the segment pq fails the route's check (None: it passes): the grid's cell walk, or for the geometric
    route (keep_clear) its least distance from the obstacles against the margin."""
    obs = route.keep_clear
    if obs is None:
        return segment_blocked(route.grid, route.dims, p, q)
    seg = np.array([p[:2], q[:2]])
    if obs.clearance(seg) >= obs.margin * (1 - 1e-9) - 1e-12:
        return None
    from shapely.geometry import LineString
    from shapely.ops import nearest_points

    near = np.array(nearest_points(LineString(seg), obs.cores)[0].coords[0])
    return np.array([*near, p[2]]) if len(p) > 2 else near


def _outer_corners(pts: np.ndarray, obs: Any, tolerance: float) -> np.ndarray:
    """The geometric route's bends about one corner (its buffer's chords, a few millimetres apart) as one waypoint:
    where the incoming and outgoing segments' lines meet, outside the arc, so that the margin is kept (checked),
    when that point is within `tolerance` of the arc and the bends turn one way by at most a right angle."""
    out = [pts[0]]
    i, n = 1, len(pts)
    while i < n - 1:
        a, first = out[-1], pts[i]
        best = None
        for j in range(i + 1, n - 1):
            c, d = pts[j], pts[j + 1]
            u, v = first[:2] - a[:2], d[:2] - c[:2]
            den = u[0] * v[1] - u[1] * v[0]
            turn = math.atan2(den, float(u @ v))
            if abs(den) <= 1e-15 or abs(turn) > math.pi / 2:
                break
            w = c[:2] - a[:2]
            t = (w[0] * v[1] - w[1] * v[0]) / den
            q = a.copy()
            q[:2] = a[:2] + t * u
            if t < 1.0 or np.linalg.norm(q[:2] - first[:2]) > tolerance:
                break
            if obs.clearance(np.array([a[:2], q[:2], d[:2]])) < obs.margin * (1 - 1e-9) - 1e-12:
                break
            best = (q, j)
        if best is None:
            out.append(first)
            i += 1
        else:
            out.append(best[0])
            i = best[1] + 1
    out.append(pts[-1])
    return np.array(out)


def waypoints(route: Route, tolerance: float | None = None) -> tuple[np.ndarray, float]:
    """The simplified route (M x 3) and the tolerance used: within tolerance of the route (default: the grid
    spacing), no segment entering an obstacle cell. ExportError (exit 1) if the route itself enters one."""
    pts = route.points
    # consecutive duplicates (a vehicle at rest) say nothing about the route
    keep = np.concatenate([[True], np.any(np.abs(np.diff(pts, axis=0)) > 0, axis=1)])
    pts = pts[keep]
    if tolerance is None:
        tolerance = float(route.grid["spacing"]) if route.grid is not None else 0.0
    if len(pts) == 1:
        return pts.copy(), tolerance
    if route.keep_clear is not None and tolerance > 0 and len(pts) > 2:
        pts = _outer_corners(pts, route.keep_clear, tolerance)
    idx = _rdp(pts, tolerance) if tolerance > 0 else list(range(len(pts)))
    if route.grid is not None:
        out = [idx[0]]
        pending = list(reversed(list(zip(idx[:-1], idx[1:], strict=True))))
        while pending:
            a, b = pending.pop()
            hit = _blocked(route, pts[a], pts[b])
            if hit is None:
                out.append(b)
                continue
            if b == a + 1:
                where = ", ".join(f"{v:.4g}" for v in hit)
                raise ExportError(f"the {route.source} route itself enters an obstacle cell of the planner's grid "
                                  f"near ({where}); no clear waypoint list exists", bad_input=False)
            i, _ = _farthest(pts, a, b)
            pending += [(i, b), (a, i)]
        idx = out
    return pts[idx], tolerance


# ---- formats ---------------------------------------------------------------------------------------------------


def geodetic(points: np.ndarray, origin: dict[str, float]) -> tuple[np.ndarray, np.ndarray]:
    """Latitude and longitude (degrees, WGS-84) of world points (x east, y north, z up from the origin)."""
    import pymap3d

    lat, lon, _ = pymap3d.enu2geodetic(points[:, 0], points[:, 1], points[:, 2], origin["lat"], origin["lon"],
                                       origin.get("alt", 0.0))
    return np.atleast_1d(lat), np.atleast_1d(lon)


FIXED_WINGS = ("fixed_wing", "fixed_wing_aero")
AUTOPILOTS = ("px4", "ardupilot")
# MAVLink commands and frames (common.xml)
NAV_WAYPOINT, NAV_LOITER_UNLIM, NAV_RETURN_TO_LAUNCH, NAV_LAND, NAV_TAKEOFF = 16, 17, 20, 21, 22
FRAME_GLOBAL, FRAME_GLOBAL_RELATIVE_ALT = 0, 3
DATUM_WORDS = {"amsl": "metres above mean sea level", "ellipsoid": "metres above the WGS-84 ellipsoid"}


@dataclass
class Mission:
    """What every geodetic format writes: home, a take-off, the waypoints, the end item (contract v3, "Missions
    and maps, round two"). Altitudes `rel` are metres above home; `home_alt` is in `datum`."""

    lat: np.ndarray  # the route's waypoints, home (the start) first
    lon: np.ndarray
    rel: np.ndarray  # metres above home, >= 0; rel[0] = 0 (home itself)
    home_alt: float
    datum: str
    frame: str  # "relative" or "amsl"
    takeoff: float
    end: str  # land, rtl, loiter
    loiter_radius: float
    fixed_wing: bool
    speed: float | None

    def alt(self, rel: float) -> float:
        """The number written for a height rel above home, in the mission's frame."""
        return float(rel) if self.frame == "relative" else self.home_alt + float(rel)

    @property
    def frame_id(self) -> int:
        return FRAME_GLOBAL_RELATIVE_ALT if self.frame == "relative" else FRAME_GLOBAL

    def items(self) -> list[tuple[int, list[float | None]]]:
        """(command, [param1..4, lat, lon, alt]) in flight order: NAV_TAKEOFF above home, a NAV_WAYPOINT per
        waypoint after home, then NAV_LAND at the goal, NAV_RETURN_TO_LAUNCH or NAV_LOITER_UNLIM at the goal."""
        pitch = 15.0 if self.fixed_wing else 0.0  # a fixed wing's take-off climb angle (degrees; PX4's default)
        out: list[tuple[int, list[float | None]]] = [
            (NAV_TAKEOFF, [pitch, 0.0, 0.0, None, float(self.lat[0]), float(self.lon[0]), self.alt(self.takeoff)])]
        for la, lo, r in zip(self.lat[1:], self.lon[1:], self.rel[1:], strict=True):
            out.append((NAV_WAYPOINT, [0.0, 0.0, 0.0, None, float(la), float(lo), self.alt(r)]))
        la, lo, r = float(self.lat[-1]), float(self.lon[-1]), float(self.rel[-1])
        if self.end == "land":
            out.append((NAV_LAND, [0.0, 0.0, 0.0, None, la, lo, self.alt(0.0)]))
        elif self.end == "rtl":
            out.append((NAV_RETURN_TO_LAUNCH, [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]))
        else:  # param3: the loiter radius, positive clockwise
            out.append((NAV_LOITER_UNLIM, [0.0, 0.0, self.loiter_radius, None, la, lo, self.alt(max(r, self.takeoff))]))
        return out


def mission(route: Route, points: np.ndarray) -> Mission:
    """The mission of the simplified route `points` (M x 3, the start first), with the scenario's [export]
    settings and its origin's datum."""
    cfg = dict(route.settings or {})
    origin = route.origin or {}
    datum = str(origin.get("datum", "amsl"))
    frame = str(cfg.get("altitude") or "relative")
    if frame == "amsl" and datum != "amsl":
        raise ExportError('[export] altitude = "amsl" needs [world] origin.datum = "amsl" (an ellipsoidal height is '
                          "not converted to one above sea level)")
    fixed_wing = route.model in FIXED_WINGS
    takeoff = float(cfg.get("takeoff_altitude") or (30.0 if fixed_wing else 2.0))
    end = str(cfg.get("end") or ("loiter" if fixed_wing else "land"))
    lat, lon = geodetic(points, origin)
    z0 = float(points[0, 2])
    if route.dims == 2:  # a 2-D world has no heights of its own: the route is flown at flight_altitude
        rel = np.full(len(points), float(cfg.get("flight_altitude") or takeoff))
    else:  # the route's own heights above home; none below it (a run may sink a few mm under its start)
        rel = np.maximum(points[:, 2] - z0, 0.0)
    rel[0] = 0.0
    radius = route.loiter_radius or 0.0  # the scenario's, as the run loiters (params.loiter_radius, its default)
    return Mission(lat, lon, rel, float(origin.get("alt", 0.0)) + z0, datum, frame, takeoff, end, float(radius),
                   fixed_wing, route.speed)


def to_qgc(m: Mission, autopilot: str = "px4") -> str:
    """A QGroundControl plan (version 2): the items of Mission.items, frame 3 (relative to home) or 0 (AMSL);
    plannedHomePosition the start, in the origin's datum; vehicleType 1 (fixed wing) or 2 (multirotor);
    cruiseSpeed and hoverSpeed the field's speed."""
    items = []
    for i, (cmd, params) in enumerate(m.items()):
        frame = 2 if cmd == NAV_RETURN_TO_LAUNCH else m.frame_id  # RTL has no position (MAV_FRAME_MISSION)
        items.append({"AMSLAltAboveTerrain": None, "Altitude": params[6], "AltitudeMode": 1 if m.frame == "relative"
                      else 2, "autoContinue": True, "command": cmd, "doJumpId": i + 1, "frame": frame,
                      "params": params, "type": "SimpleItem"})
    speed = m.speed if m.speed is not None else (15.0 if m.fixed_wing else 5.0)
    plan = {"fileType": "Plan", "geoFence": {"circles": [], "polygons": [], "version": 2},
            "groundStation": "QGroundControl",
            "mission": {"cruiseSpeed": speed, "firmwareType": 12 if autopilot == "px4" else 3,
                        "globalPlanAltitudeMode": 1 if m.frame == "relative" else 2, "hoverSpeed": speed,
                        "items": items, "plannedHomePosition": [float(m.lat[0]), float(m.lon[0]), m.home_alt],
                        "vehicleType": 1 if m.fixed_wing else 2, "version": 2},
            "rallyPoints": {"points": [], "version": 2}, "version": 1,
            "hpfvva": {"altitude_datum": m.datum, "home_altitude": f"{DATUM_WORDS[m.datum]}"}}
    return json.dumps(plan, indent=4) + "\n"


def to_mavlink(m: Mission, autopilot: str = "px4") -> str:
    """A `QGC WPL 110` file (tab-separated, as QGroundControl and MAVProxy write it). ArduPilot: line 0 is home
    (frame 0, in the origin's datum), its mission item 0. PX4 has no home item (it would fly line 0 as a
    waypoint): the take-off is item 0."""
    lines = ["QGC WPL 110"]
    rows: list[tuple[int, int, list[float | None]]] = []
    if autopilot == "ardupilot":
        rows.append((FRAME_GLOBAL, NAV_WAYPOINT, [0.0, 0.0, 0.0, 0.0, float(m.lat[0]), float(m.lon[0]), m.home_alt]))
    for cmd, params in m.items():
        rows.append((2 if cmd == NAV_RETURN_TO_LAUNCH else m.frame_id, cmd, params))
    for i, (frame, cmd, params) in enumerate(rows):
        p = [0.0 if v is None else v for v in params]
        lines.append("\t".join([str(i), "1" if i == 0 else "0", str(frame), str(cmd), *(f"{v:.8g}" for v in p[:4]),
                                f"{p[4]:.10f}", f"{p[5]:.10f}", f"{p[6]:.6f}", "1"]))
    return "\n".join(lines) + "\n"


def to_geojson(m: Mission, goal: tuple[float, float] | None) -> str:
    """RFC 7946: a FeatureCollection of the route (LineString of [lon, lat, alt]) and the start and goal as
    Points. Altitudes are in the origin's datum (RFC 7946 takes heights above the WGS-84 ellipsoid: with datum
    amsl they are not, and the properties say so)."""
    coords = [[float(lo), float(la), m.home_alt + float(r)] for la, lo, r in zip(m.lat, m.lon, m.rel, strict=True)]
    where = {"altitude_datum": m.datum, "altitude_unit": DATUM_WORDS[m.datum]}
    gl = [goal[1], goal[0], coords[-1][2]] if goal is not None else coords[-1]
    feats = [{"type": "Feature", "properties": {"name": "route", "waypoints": len(coords),
                                                "takeoff_altitude": m.takeoff, "end": m.end, **where},
              "geometry": {"type": "LineString", "coordinates": coords}},
             {"type": "Feature", "properties": {"name": "start", **where},
              "geometry": {"type": "Point", "coordinates": coords[0]}},
             {"type": "Feature", "properties": {"name": "goal", **where},
              "geometry": {"type": "Point", "coordinates": gl}}]
    return json.dumps({"type": "FeatureCollection", "features": feats}, indent=2) + "\n"


def to_kml(m: Mission, goal: tuple[float, float] | None, name: str) -> str:
    """OGC KML 2.2 (fastkml, valid against the OGC schema): the route as a LineString and the start and goal as
    Points, altitudeMode absolute, in the origin's datum (stated in each description: KML's absolute mode is
    above sea level, which an ellipsoidal height is not)."""
    import pygeoif.geometry as geo
    from fastkml import Document, Placemark, kml
    from fastkml.enums import AltitudeMode
    from fastkml.geometry import LineString, Point

    said = f"altitudes in {DATUM_WORDS[m.datum]} (origin datum {m.datum})"
    coords = [(float(lo), float(la), m.home_alt + float(r)) for la, lo, r in zip(m.lat, m.lon, m.rel, strict=True)]
    end = (goal[1], goal[0], coords[-1][2]) if goal is not None else coords[-1]
    marks = [Placemark(name="route", description=said,
                       kml_geometry=LineString(geometry=geo.LineString(coords) if len(coords) > 1
                                               else geo.LineString([coords[0], coords[0]]),
                                               altitude_mode=AltitudeMode.absolute)),
             Placemark(name="start", description=said,
                       kml_geometry=Point(geometry=geo.Point(*coords[0]), altitude_mode=AltitudeMode.absolute)),
             Placemark(name="goal", description=said,
                       kml_geometry=Point(geometry=geo.Point(*end), altitude_mode=AltitudeMode.absolute))]
    doc = kml.KML(features=[Document(name=name, features=marks)])
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + doc.to_string(prettyprint=True)


def to_csv(points: np.ndarray) -> str:
    return "x,y,z\n" + "".join(f"{x:.10g},{y:.10g},{z:.10g}\n" for x, y, z in points)


def render(fmt: str, route: Route, points: np.ndarray, name: str, autopilot: str = "px4") -> str:
    """The file text of `points` in `fmt` (the geodetic formats need route.origin)."""
    if fmt == "csv":
        return to_csv(points)
    m = mission(route, points)
    goal = None
    if route.goal is not None:
        glat, glon = geodetic(np.asarray(route.goal, float)[None, :], route.origin)
        goal = (float(glat[0]), float(glon[0]))
    if fmt == "qgc":
        return to_qgc(m, autopilot)
    if fmt == "mavlink":
        return to_mavlink(m, autopilot)
    if fmt == "geojson":
        return to_geojson(m, goal)
    return to_kml(m, goal, name)


def default_file(out: Path, fmt: str, vehicle: str | None, multi: bool) -> Path:
    stem = "waypoints" if fmt == "csv" else "mission"
    return Path(out) / f"{stem}{'-' + vehicle if multi and vehicle else ''}.{EXTENSIONS[fmt]}"


REACHED = ("reached", "converged")  # a plan's and a run's status that reached the goal


def route_status(out: Path, route: Route) -> tuple[str | None, float | None]:
    """(status, final distance) of the exported vehicle's plan or run, from OUT/summary.json (None where the
    folder has no summary)."""
    try:
        s = json.loads((Path(out) / "summary.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None, None
    if not isinstance(s, dict):
        return None, None
    per = s.get("vehicles")
    if route.vehicle is not None and isinstance(per, dict) and isinstance(per.get(route.vehicle), dict):
        s = per[route.vehicle]
    status, dist = s.get("status"), s.get("final_distance")
    return (status if isinstance(status, str) else None,
            float(dist) if isinstance(dist, (int, float)) and not isinstance(dist, bool) else None)


def export(out: Path, fmt: str, file: Path | None = None, tolerance: float | None = None,
           vehicle: str | None = None, allow_failed: bool = False, autopilot: str = "px4",
           route_kind: str = "path") -> dict[str, Any]:
    """Write the mission of OUT in `fmt`; returns what was written (file, waypoints, route points, tolerance).
    A route that did not reach its goal (a plan not `reached`, a run not `converged`; a run on a field with no
    goal, a line or an orbit, may also end `timeout`) is refused, exit 1, unless allow_failed."""
    if fmt not in FORMATS:
        raise ExportError(f"--format: must be one of {', '.join(FORMATS)}, got {fmt!r}")
    if route_kind not in ("path", "shortened"):
        raise ExportError(f"--route: must be path or shortened, got {route_kind!r}")
    if autopilot not in AUTOPILOTS:
        raise ExportError(f"--autopilot: must be one of {', '.join(AUTOPILOTS)}, got {autopilot!r}")
    if tolerance is not None and not (math.isfinite(tolerance) and tolerance >= 0):
        raise ExportError(f"--tolerance: must be a finite number >= 0, got {tolerance:g}")
    try:
        return _export(out, fmt, file, tolerance, vehicle, allow_failed, autopilot, route_kind)
    except ExportError:
        raise
    except DAMAGED + (zipfile.BadZipFile,) as exc:
        why = str(exc).splitlines()[0][:160] if str(exc) else ""
        raise ExportError(f"{out}: the folder is damaged or was not written by this version of hpfvva "
                          f"({type(exc).__name__}{': ' + why if why else ''})") from None


def _export(out: Path, fmt: str, file: Path | None, tolerance: float | None, vehicle: str | None,
            allow_failed: bool, autopilot: str, route_kind: str) -> dict[str, Any]:
    from .outputs.files import atomic_write_bytes

    route = read_route(Path(out), vehicle)
    if fmt in GEODETIC and route.origin is None:
        raise ExportError(f"{Path(out) / 'scenario.json'}: [world] origin: missing required key ({fmt} export "
                          "needs the geodetic position of the world point (0, 0, 0): origin = { lat = .., lon = .., "
                          "alt = .. })")
    status, dist = route_status(Path(out), route)
    ended_well = status in REACHED or (status == "timeout" and route.goal is None)
    if not allow_failed and not ended_well:
        what = f"status {status}" if status else "no status: summary.json is missing or unreadable"
        far = f", {dist:.4g} from its goal at the end" if dist is not None and route.goal is not None else ""
        raise ExportError(f"{out}: the {route.source} did not reach its goal ({what}{far}): its route is no mission "
                          "(--allow-failed exports it anyway)", bad_input=False)
    made = None
    if route_kind == "shortened":
        if route.grid is None:
            raise ExportError(f"{out}: --route shortened needs the planner's grid (field.npz): the field is not a "
                              "planner field")
        from .route2d import from_arrays, shortened
        from .shorten import FreeSpace

        g = route.grid
        obs = from_arrays(g, g["lower"], g["upper"]) if route.dims == 2 else None  # ValueError: a damaged file
        made = shortened(route.points[:, : route.dims], FreeSpace(g["obstacle"], g["lower"], float(g["spacing"]),
                                                                   route.dims), obs,
                         "" if route.dims == 3 or obs is not None else "field.npz holds no obstacle polygons")
        short = made.points
        route.keep_clear = obs if made.exact else None
        pts3 = np.zeros((len(short), 3))
        pts3[:, : route.dims] = short
        if route.dims == 2:
            pts3[:, 2] = route.points[0, 2]
        route.points, route.source = pts3, f"shortened {route.source}"
    pts, tol = waypoints(route, tolerance)
    text = render(fmt, route, pts, Path(out).name, autopilot)
    target = Path(file) if file is not None else default_file(Path(out), fmt, route.vehicle, route.fleet > 1)
    if target.is_dir():
        raise ExportError(f"-o {target}: is a folder, not a file")
    for p in target.parents:  # -o FILE/x: mkdir's "File exists" would blame nothing
        if p.exists():
            if not p.is_dir():
                raise ExportError(f"-o {target}: {p} is a file, not a folder")
            break
    try:
        atomic_write_bytes(target, text.encode("utf-8"))
    except OSError as exc:
        raise ExportError(f"-o {target}: cannot write: {exc.strerror or exc}",
                          bad_input=isinstance(exc, (PermissionError, NotADirectoryError, FileNotFoundError))) from None
    return {"file": target, "waypoints": len(pts), "route_points": len(route.points), "tolerance": tol,
            "source": route.source, "vehicle": route.vehicle, "checked": route.grid is not None,
            "route_note": made.why if route_kind == "shortened" and not made.exact else None,
            "route_clearance": made.clearance if route_kind == "shortened" else None}
