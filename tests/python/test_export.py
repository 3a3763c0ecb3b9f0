"""`hpfvva export` (contract v2, "Mission export"): each format read back with a parser of its own, the
waypoints within the tolerance of the route, every segment clear of the real map's blocked cells, and the
geodetic frame checked against closed-form small-distance geodesy."""

from __future__ import annotations

import csv
import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from hpfvva.export import segment_blocked
from hypothesis import given, settings
from hypothesis import strategies as st
from mission_readers import geojson_valid, kml_valid, mavsdk_import_plan, pymavlink_load_wpl
from PIL import Image

MAPS = Path(__file__).resolve().parents[2] / "scenarios" / "maps"
ORIGIN = {"lat": 47.3977, "lon": 8.5456, "alt": 488.0}
TB3_ORIGIN, TB3_RES = np.array([-10.0, -10.0]), 0.05


def _toml(tmp_path: Path, body: str, name: str = "s") -> Path:
    p = tmp_path / f"{name}.toml"
    p.write_text(body)
    return p


def tb3_plan(cli, tmp_path: Path, origin: bool = True, command: str = "plan", dims: int = 2) -> Path:
    o = (f"origin = {{ lat = {ORIGIN['lat']}, lon = {ORIGIN['lon']}, alt = {ORIGIN['alt']} }}\n" if origin else "")
    start, goal = ("[-2.0, -0.5, 1.0]", "[1.5, 0.5]") if dims == 2 else ("[-2.0, -0.5, 1.0]", "[1.5, 0.5, 1.4]")
    z = "" if dims == 2 else 'z_min = 0.0\nz_max = 3.0\n'
    bounds = "" if dims == 2 else "lower = [-2.6, -2.6, 0.0]\nupper = [2.6, 2.6, 3.0]\n"
    fieldz = "altitude = 1.0\n" if dims == 2 else ""
    toml = _toml(tmp_path, f'name = "tb3"\ncommand = "{command}"\n[world]\ndims = {dims}\nresolution = 0.05\n{bounds}'
                           f'{o}[[world.obstacles]]\nshape = "map"\nfile = "{MAPS / "turtlebot3_world.yaml"}"\n{z}'
                           f'[vehicle]\nmodel = "spherical"\nposition = {start}\n'
                           f'[field]\ntype = "harmonic"\ngoal = {goal}\n{fieldz}'
                           '[simulation]\nt_end = 30.0\n')
    out = tmp_path / f"out-{command}-{dims}"
    res = cli(command, str(toml), "-o", str(out), "--no-plots")
    assert res.returncode == 0, res.stderr
    return out


def enu(lat, lon, alt):
    """World x (east), y (north), z (up) of geodetic points, by the small-distance closed form (spherical Earth
    of WGS-84's mean radius): accurate to ~1e-3 relative over the few metres here, independent of pymap3d."""
    R = 6371008.8
    x = np.radians(np.asarray(lon) - ORIGIN["lon"]) * R * math.cos(math.radians(ORIGIN["lat"]))
    y = np.radians(np.asarray(lat) - ORIGIN["lat"]) * R
    return np.column_stack([x, y, np.asarray(alt, float)])


def waypoints_csv(out: Path, name="waypoints.csv") -> np.ndarray:
    with open(out / name) as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["x", "y", "z"]
    return np.array(rows[1:], dtype=float)


def route(out: Path) -> np.ndarray:
    with open(out / "path.csv") as fh:
        rows = list(csv.reader(fh))
    p = np.array(rows[1:], dtype=float)[:, 1:]
    return np.column_stack([p, np.full(len(p), 1.0)]) if p.shape[1] == 2 else p


def dist_to_polyline(points: np.ndarray, line: np.ndarray) -> np.ndarray:
    best = np.full(len(points), np.inf)
    for a, b in zip(line[:-1], line[1:], strict=True):
        seg = b - a
        t = np.clip((points - a) @ seg / max(seg @ seg, 1e-300), 0, 1)
        best = np.minimum(best, np.linalg.norm(points - (a + t[:, None] * seg), axis=1))
    return best


def tb3_blocked() -> np.ndarray:
    v = np.asarray(Image.open(MAPS / "turtlebot3_world.pgm"), dtype=float)
    return (255.0 - v) / 255.0 >= 0.196  # occupied or unknown


def segments_clear_of_map(wp: np.ndarray) -> bool:
    blocked = tb3_blocked()
    rows = blocked.shape[0]
    for a, b in zip(wp[:-1], wp[1:], strict=True):
        n = max(2, math.ceil(np.linalg.norm(b - a) / 0.002))
        pts = a + (b - a) * np.linspace(0, 1, n)[:, None]
        col = np.floor((pts[:, 0] - TB3_ORIGIN[0]) / TB3_RES).astype(int)
        row = rows - 1 - np.floor((pts[:, 1] - TB3_ORIGIN[1]) / TB3_RES).astype(int)
        if blocked[row, col].any():
            return False
    return True


def test_every_format_round_trips_to_the_same_waypoints(cli, tmp_path):
    out = tb3_plan(cli, tmp_path)
    for fmt in ("csv", "qgc", "mavlink", "geojson", "kml"):
        res = cli("export", str(out), "--format", fmt)
        assert res.returncode == 0, res.stderr
    wp = waypoints_csv(out)
    r = route(out)
    assert 2 <= len(wp) < len(r) / 5  # simplified
    assert np.allclose(wp[0], r[0]) and np.allclose(wp[-1], r[-1])
    h = 0.05
    assert dist_to_polyline(r, wp).max() <= h + 1e-9  # within the default tolerance, the grid spacing
    assert segments_clear_of_map(wp)  # and no segment enters an occupied or unknown map cell

    # Each geodetic format as a flight stack reads it. The spherical vehicle can hover: a take-off to 2 m above home
    # first, the 2-D world flown at that height ([export] flight_altitude, by default takeoff_altitude), a landing at
    # the goal last ([export] end = "land").
    lat, lon = geodetic_of(wp)
    takeoff = 2.0

    # QGroundControl .plan, imported by MAVSDK
    plan = json.loads((out / "mission.plan").read_text())
    assert plan["fileType"] == "Plan" and plan["version"] == 1 and plan["mission"]["version"] == 2
    assert plan["mission"]["vehicleType"] == 2 and plan["mission"]["cruiseSpeed"] == 1.0  # the field's speed
    home = plan["mission"]["plannedHomePosition"]
    assert home[:2] == pytest.approx([lat[0], lon[0]]) and home[2] == pytest.approx(ORIGIN["alt"] + wp[0, 2])
    items = mavsdk_import_plan(out / "mission.plan")
    assert [i.command for i in items] == [22] + [16] * (len(wp) - 1) + [21]
    assert all(i.frame == 3 for i in items)  # relative to home
    assert (items[0].x, items[0].y) == (round(lat[0] * 1e7), round(lon[0] * 1e7)) and items[0].z == takeoff
    wlat = np.array([i.x for i in items[1:-1]]) / 1e7
    wlon = np.array([i.y for i in items[1:-1]]) / 1e7
    assert np.abs(wlat - lat[1:]).max() < 2e-7 and np.abs(wlon - lon[1:]).max() < 2e-7
    assert all(i.z == takeoff for i in items[1:-1]) and items[-1].z == 0.0
    back = enu(wlat, wlon, np.zeros(len(wlat)))
    assert np.abs(back[:, :2] - wp[1:, :2]).max() < 5e-3 * max(1.0, np.abs(wp[:, :2]).max())

    # MAVLink QGC WPL 110, loaded by pymavlink: PX4 (the default) has no home item, ArduPilot's line 0 is home
    got = pymavlink_load_wpl(out / "mission.waypoints")
    assert [w.command for w in got] == [22] + [16] * (len(wp) - 1) + [21] and got[0].current == 1
    assert np.allclose([w.x for w in got[1:-1]], lat[1:], atol=1e-9) and all(w.z == takeoff for w in got[1:-1])
    res = cli("export", str(out), "--format", "mavlink", "--autopilot", "ardupilot", "-o", str(out / "ap.waypoints"))
    assert res.returncode == 0, res.stderr
    ap = pymavlink_load_wpl(out / "ap.waypoints")
    assert ap[0].command == 16 and ap[0].frame == 0 and ap[0].z == pytest.approx(ORIGIN["alt"] + wp[0, 2])
    assert [w.command for w in ap[1:]] == [w.command for w in got]

    # GeoJSON, valid by the geojson package; altitudes in the origin's datum, which it states
    gj = geojson_valid((out / "mission.geojson").read_text())
    line = next(f for f in gj["features"] if f["geometry"]["type"] == "LineString")
    assert line["properties"]["altitude_datum"] == "amsl"
    c = np.array(line["geometry"]["coordinates"])
    assert np.allclose(c[:, 0], lon) and np.allclose(c[:, 1], lat)
    home_alt = ORIGIN["alt"] + wp[0, 2]
    assert c[0, 2] == pytest.approx(home_alt) and np.allclose(c[1:, 2], home_alt + takeoff)
    names = {f["properties"]["name"] for f in gj["features"] if f["geometry"]["type"] == "Point"}
    assert names == {"start", "goal"}

    # KML, valid against the OGC KML 2.2 schema (fastkml's validator)
    assert kml_valid(out / "mission.kml")
    ns = {"k": "http://www.opengis.net/kml/2.2"}
    root = ET.parse(out / "mission.kml").getroot()
    coords = root.find(".//k:LineString/k:coordinates", ns).text.split()
    k = np.array([[float(v) for v in t.split(",")] for t in coords])
    assert np.allclose(k[:, 0], lon) and np.allclose(k[:, 1], lat) and np.allclose(k[:, 2], c[:, 2])
    assert root.find(".//k:LineString/k:altitudeMode", ns).text == "absolute"
    assert "mean sea level" in root.find(".//k:Placemark/k:description", ns).text


def geodetic_of(wp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    import pymap3d

    lat, lon, _ = pymap3d.enu2geodetic(wp[:, 0], wp[:, 1], wp[:, 2], ORIGIN["lat"], ORIGIN["lon"], ORIGIN["alt"])
    return np.asarray(lat), np.asarray(lon)


def test_a_run_exports_its_trajectory_and_a_3d_world_keeps_its_altitudes(cli, tmp_path):
    out = tb3_plan(cli, tmp_path, command="run", dims=3)
    assert (out / "scenario.json").is_file() and (out / "field.npz").is_file()
    res = cli("export", str(out), "--format", "csv", "--tolerance", "0.02")
    assert res.returncode == 0, res.stderr
    assert "run points" in res.stdout
    wp = waypoints_csv(out)
    with open(out / "trajectory.csv") as fh:
        rows = list(csv.reader(fh))
    cols = [rows[0].index(c) for c in "xyz"]
    traj = np.array(rows[1:], dtype=float)[:, cols]
    assert dist_to_polyline(traj, wp).max() <= 0.02 + 1e-9
    assert np.ptp(wp[:, 2]) > 0.1  # the climb to the goal's altitude is kept
    assert segments_clear_of_map(wp)


def test_zero_tolerance_keeps_every_distinct_point(cli, tmp_path):
    out = tb3_plan(cli, tmp_path)
    res = cli("export", str(out), "--format", "csv", "--tolerance", "0", "-o", str(tmp_path / "all.csv"))
    assert res.returncode == 0, res.stderr
    assert len(waypoints_csv(tmp_path, "all.csv")) == len(route(out))


@pytest.mark.parametrize(("args", "says"), [
    (["--format", "qgc"], "[world] origin: missing required key"),
    (["--format", "csv", "--tolerance", "-1"], "--tolerance: must be a finite number >= 0"),
    (["--format", "csv", "--vehicle", "nobody"], "--vehicle 'nobody': no such vehicle"),
    (["--format", "gpx"], "Invalid value for '--format'"),
])
def test_bad_export_input_is_one_line_and_exit_2(cli, tmp_path, args, says):
    out = tb3_plan(cli, tmp_path, origin=False)
    before = sorted(p.name for p in out.iterdir())
    res = cli("export", str(out), *args)
    assert res.returncode == 2
    assert says in res.stderr and "Traceback" not in res.stderr
    assert sorted(p.name for p in out.iterdir()) == before


def test_export_of_a_folder_that_is_not_an_output(cli, tmp_path):
    res = cli("export", str(tmp_path / "nothing"), "--format", "csv")
    assert res.returncode == 2 and "no such output folder" in res.stderr
    (tmp_path / "empty").mkdir()
    res = cli("export", str(tmp_path / "empty"), "--format", "csv")
    assert res.returncode == 2 and "no scenario.json" in res.stderr


def test_fleets_need_vehicle(cli, scenarios_dir, tmp_path):
    fleet = next(p for p in sorted(scenarios_dir.rglob("*.toml")) if "[[vehicles]]" in p.read_text()
                 and "harmonic" in p.read_text())
    out = tmp_path / "fleet"
    res = cli("run", str(fleet), "-o", str(out), "--no-plots")
    assert res.returncode in (0, 1), res.stderr
    names = [v["name"] for v in json.loads((out / "scenario.json").read_text())["vehicles"]]
    res = cli("export", str(out), "--format", "csv")
    assert res.returncode == 2 and "--vehicle NAME" in res.stderr
    res = cli("export", str(out), "--format", "csv", "--vehicle", names[-1])
    assert res.returncode == 0, res.stderr
    assert (out / f"waypoints-{names[-1]}.csv").is_file()


# ---- the segment check, against brute force ---------------------------------------------------------------------


@settings(max_examples=150, deadline=None)
@given(seed=st.integers(0, 2**31), dims=st.sampled_from([2, 3]),
       ends=st.lists(st.floats(0.0, 7.0, allow_nan=False), min_size=6, max_size=6),
       density=st.floats(0.02, 0.3))
def test_segment_check_agrees_with_dense_sampling(seed, dims, ends, density):
    rng = np.random.default_rng(seed)
    shape = (8,) * dims
    obstacle = rng.random(shape) < density
    grid = {"obstacle": obstacle.astype(np.uint8), "lower": np.zeros(3), "upper": np.full(3, 7.0),
            "spacing": np.float64(1.0)}
    p, q = np.array(ends[:dims]), np.array(ends[3: 3 + dims])
    hit = segment_blocked(grid, dims, p, q)
    t = np.linspace(0, 1, 4001)
    pts = p + t[:, None] * (q - p)
    nearest = np.clip(np.floor(pts + 0.5).astype(int), 0, 7)
    sampled = bool(obstacle[tuple(nearest.T)].any())
    if sampled:
        assert hit is not None  # the exact walk never misses a blocked cell that sampling finds
    if hit is not None:
        # what it reports is a point of the segment next to (within a cell's half-diagonal of) a blocked node
        assert dist_to_polyline(hit[None, :], np.array([p, q]))[0] < 1e-6
        near = np.argwhere(obstacle)
        assert np.min(np.max(np.abs(near - hit), axis=1)) <= 0.5 + 1e-6


# ---- segments clear on the other real maps ----------------------------------------------------------------------


def _state_at(data, pts: np.ndarray) -> np.ndarray:
    """The map's own state at world points (read_map's array: row 0 at the top, layer 0 at the bottom)."""
    r = data.resolution
    col = np.floor((pts[:, 0] - data.lower[0]) / r).astype(int)
    row = data.state.shape[-2] - 1 - np.floor((pts[:, 1] - data.lower[1]) / r).astype(int)
    if data.state.ndim == 3:
        layer = np.floor((pts[:, 2] - data.lower[2]) / r).astype(int)
        return data.state[layer, row, col]
    return data.state[row, col]


@pytest.mark.parametrize(("file", "dims", "resolution", "start", "goal"), [
    ("nav2_depot.yaml", 2, 0.1, [2.0, 7.5, 0.0], [28.0, 7.5]),
    ("random-32-32-10.map", 2, 0.25, [11.5, 25.5, 0.0], [7.5, 13.5]),
    ("maze-32-32-2.map", 2, 0.25, [1.5, 30.5, 0.0], [31.5, 0.5]),
    ("geb079.bt", 3, 0.16, [-6.36, 0.2, 2.04], [27.8, -0.84, 0.6]),
])
def test_exported_segments_stay_in_free_map_cells(cli, tmp_path, file, dims, resolution, start, goal):
    from hpfvva.scenario.maps import FREE, read_map

    toml = _toml(tmp_path, f'name = "m"\ncommand = "plan"\n[world]\ndims = {dims}\nresolution = {resolution}\n'
                           f'[[world.obstacles]]\nshape = "map"\nfile = "{MAPS / file}"\n'
                           f'[vehicle]\nmodel = "spherical"\nposition = {start}\n'
                           f'[field]\ntype = "harmonic"\ngoal = {goal}\n')
    out = tmp_path / "out"
    res = cli("plan", str(toml), "-o", str(out), "--no-plots")
    assert res.returncode == 0, res.stderr
    assert json.loads((out / "summary.json").read_text())["status"] == "reached"
    res = cli("export", str(out), "--format", "csv")
    assert res.returncode == 0, res.stderr
    wp = waypoints_csv(out)
    r = route(out)
    assert len(wp) < len(r) / 3
    assert dist_to_polyline(r if dims == 3 else r[:, :2], wp if dims == 3 else wp[:, :2]).max() <= resolution + 1e-9
    data = read_map(MAPS / file)
    for a, b in zip(wp[:-1], wp[1:], strict=True):
        n = max(2, math.ceil(np.linalg.norm(b - a) / (data.resolution / 10)))
        pts = a + (b - a) * np.linspace(0, 1, n)[:, None]
        assert np.all(_state_at(data, pts) == FREE), (a, b)


def test_a_route_that_itself_enters_an_obstacle_is_refused_with_where(cli, tmp_path):
    out = tb3_plan(cli, tmp_path)
    # replace the path by a straight line through the pillar at (-1.1, 0): no waypoint list can be clear
    xs = np.linspace(-2.0, 0.0, 81)
    rows = "t,x,y\n" + "".join(f"{i * 0.025:.6f},{x:.6f},0.0\n" for i, x in enumerate(xs))
    (out / "path.csv").write_text(rows)
    res = cli("export", str(out), "--format", "csv")
    assert res.returncode == 1
    assert "route itself enters an obstacle cell" in res.stderr and len(res.stderr.strip().splitlines()) == 1
    assert not (out / "waypoints.csv").exists()


def _with_origin(cli, tmp_path, src: Path, extra: str = "", command: str = "run") -> Path:
    text = src.read_text().replace("[world]\n", f"[world]\norigin = {{ lat = {ORIGIN['lat']}, lon = {ORIGIN['lon']}, "
                                                 f"alt = {ORIGIN['alt']} }}\n", 1) + extra
    p = _toml(tmp_path, text, "withorigin")
    out = tmp_path / "o"
    res = cli(command, str(p), "-o", str(out), "--no-plots", "--no-view")
    assert res.returncode == 0, res.stderr
    return out


def test_a_fixed_wing_mission_takes_off_at_30_m_and_loiters_at_the_goal(cli, tmp_path):
    scen = Path(__file__).resolve().parents[2] / "scenarios" / "fixed-wing-loiter.toml"
    out = _with_origin(cli, tmp_path, scen)
    assert cli("export", str(out), "--format", "qgc").returncode == 0
    plan = json.loads((out / "mission.plan").read_text())
    assert plan["mission"]["vehicleType"] == 1 and plan["mission"]["cruiseSpeed"] == 1.0
    items = mavsdk_import_plan(out / "mission.plan")
    assert items[0].command == 22 and items[0].z == 30.0 and items[0].param1 == 15.0  # the climb angle
    assert items[-1].command == 17 and items[-1].param3 == pytest.approx(0.15)  # half of goal_tolerance 0.3
    assert all(i.z >= 30.0 for i in items[1:])  # a 2-D world flown at the take-off altitude, none below home


def test_a_3d_route_keeps_its_heights_above_home_and_none_below_it(cli, tmp_path):
    out = tb3_plan(cli, tmp_path, command="run", dims=3)
    s = json.loads((out / "scenario.json").read_text())
    assert cli("export", str(out), "--format", "csv").returncode == 0
    wp = waypoints_csv(out)
    assert cli("export", str(out), "--format", "mavlink").returncode == 0
    got = pymavlink_load_wpl(out / "mission.waypoints")
    rel = np.array([w.z for w in got[1:-1]])
    assert np.all(rel >= 0.0) and np.allclose(rel, np.maximum(wp[1:, 2] - wp[0, 2], 0.0), atol=1e-6)
    assert s["export"]["altitude"] == "relative"


def test_amsl_frames_and_the_end_item_follow_the_export_table(cli, tmp_path):
    scen = Path(__file__).resolve().parents[2] / "scenarios" / "fixed-wing-loiter.toml"
    out = _with_origin(cli, tmp_path, scen, '\n[export]\naltitude = "amsl"\nend = "rtl"\ntakeoff_altitude = 50.0\n')
    assert cli("export", str(out), "--format", "mavlink").returncode == 0
    got = pymavlink_load_wpl(out / "mission.waypoints")
    assert all(w.frame == 0 for w in got[:-1]) and got[-1].command == 20
    home = ORIGIN["alt"] + json.loads((out / "scenario.json").read_text())["vehicle"]["position"][2]  # the start
    assert got[0].z == pytest.approx(home + 50.0)


def test_an_amsl_mission_from_an_ellipsoidal_origin_is_refused(cli, tmp_path):
    scen = Path(__file__).resolve().parents[2] / "scenarios" / "fixed-wing-loiter.toml"
    text = scen.read_text().replace("[world]\n", '[world]\norigin = { lat = 47.0, lon = 8.0, alt = 500.0, '
                                                 'datum = "ellipsoid" }\n', 1) + '\n[export]\naltitude = "amsl"\n'
    p = _toml(tmp_path, text, "ell")
    res = cli("run", str(p), "-o", str(tmp_path / "o"), "--no-plots")
    assert res.returncode == 2 and "[export] altitude" in res.stderr and "datum" in res.stderr
