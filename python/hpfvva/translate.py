"""Scenario -> the core's settings structs: the one place where scenario values meet the core.

Defaults: a key left out of a scenario keeps the value of the C++ struct's constructor (read here, never
restated); the few defaults the core does not hold live in the scenario models. Errors the core raises carry
the setting they concern (`_core.SettingError.setting`); SETTING_KEYS maps each to the scenario key that set it.
"""

from __future__ import annotations

import contextlib
import copy
import difflib
import math
import os
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import _core
from .scenario import PLANNER_FIELDS, Flight, Scenario, World, error
from .scenario import maps as _maps
from .scenario.load import map_extent
from .scenario.model import REGISTRY, extra

_maps.octomap_reader = _core.geometry.read_octomap  # OctoMap files, read by the core's liboctomap (a file reader)

geometry, planner, control = _core.geometry, _core.planner, _core.control

_SETTING_TABLES = ("world", "vehicle", "field", "controller", "simulation", "solver", "wind")


def _setting_keys() -> dict[str, tuple[str, str]]:
    """core setting -> (which table of the flight, scenario key), read from the models: a key sets the core
    setting of its own name, or the one its metadata names (`x-core`); a named one wins over a plain name."""
    named: dict[str, tuple[str, str]] = {}
    plain: dict[str, tuple[str, str]] = {}
    for cls, top in REGISTRY.owner.items():
        own = cls is REGISTRY.tables.get(top) or top == "field" and "type" in cls.model_fields  # not a sub-table's
        if top not in _SETTING_TABLES or not own:
            continue
        for name in cls.model_fields:
            core = extra(cls, name).get("x-core")
            if core:
                named.setdefault(core, (top, name))
            else:
                plain.setdefault(name, (top, name))
    return {**plain, **named}


SETTING_KEYS: dict[str, tuple[str, str]] = _setting_keys()


def defaults() -> dict[str, dict[str, Any]]:
    """The defaults the core's settings structs hold, by scenario table (for docs and the JSON Schema)."""
    c, s, p = control.ControllerSettings(), control.SimulationSettings(), planner.PlannerSettings()
    sensor, gusts = planner.SensorSettings(), control.DrydenSettings()
    return {"Controller": {"k_u": c.k_u, "k_lambda": c.k_lambda, "feed_forward": c.feed_forward,
                           "wind_compensation": c.wind_compensation, "turn_speed": c.turn_speed},
            "Wind": {"length_scale": gusts.length_scale, "seed": gusts.seed},
            "Solver": {"tolerance": p.tolerance},
            "Simulation": {"t_end": s.t_end, "output_dt": s.output_dt, "rtol": s.rtol, "atol": s.atol,
                           "jacobian": "exact" if s.exact_jacobian else "difference"},
            "Noise": {"rate": s.noise_rate, "seed": s.noise_seed},
            "World": {"boundary": "open" if p.open_boundary else "obstacle"},
            "HarmonicField": {"formulation": p.formulation.name},
            "DirectionalField": {"sigma_forward": p.sigma_forward, "sigma_backward": p.sigma_backward},
            "DriftField": {"drift_gain": p.drift_gain, "formulation": p.formulation.name},
            "Sensing": {"range": sensor.range, "fov": sensor.fov}}


@contextlib.contextmanager
def keyed(sc: Scenario, flight: Flight | None = None) -> Iterator[None]:
    """Core SettingErrors inside become ScenarioErrors naming the scenario's table and key."""
    try:
        yield
    except _core.SettingError as exc:
        setting = getattr(exc, "setting", "")
        head, _, rest = setting.partition(".")
        where, key = SETTING_KEYS.get(setting, SETTING_KEYS.get(head, ("vehicle", setting)))
        if head == "params":
            where, key = "vehicle", setting
        key = key or setting
        table = {"world": "world", "simulation": "simulation", "solver": "solver", "wind": "wind"}.get(where)
        if table is None:
            f = flight or sc.flights[0]
            table = {"vehicle": f.table, "field": f.field_table, "controller": f.controller_table}[where]
        raise error(sc.path, table, key, str(exc)) from None


def _pad3(v: np.ndarray | list[float]) -> list[float]:
    out = [0.0, 0.0, 0.0]
    out[: len(v)] = [float(x) for x in v]
    return out


# ---- geometry --------------------------------------------------------------------------------------------


def grid(sc: Scenario) -> Any:
    w = sc.world
    with keyed(sc):
        return geometry.Grid.from_box(w.dims, _pad3(w.lower), _pad3(w.upper), w.resolution)


def shapes(world: World, items: list | None = None) -> list:
    """Obstacle shapes (or the shapes of regions) as core shapes, the geometry as given."""
    d = world.dims
    out = []
    for ob in world.obstacles if items is None else items:
        if ob.shape == "box":
            out.append(geometry.BoxShape(d, _pad3(ob.min), _pad3(ob.max)))
        elif ob.shape == "sphere":
            out.append(geometry.SphereShape(d, _pad3(ob.center), ob.radius))
        elif ob.shape == "cylinder":
            out.append(geometry.CylinderShape(ob.center[0], ob.center[1], ob.radius, ob.z_min, ob.z_max))
        else:  # image (it spans the world's x-y box) or map (its own extent)
            lo, hi = map_extent(ob, world)
            yaw = ob.data.yaw if ob.shape == "map" else 0.0  # a ROS map turned about its origin (lo's x, y)
            out.append(geometry.ImageShape(d, ob.occupied.astype(np.uint8), lo[0], hi[0], lo[1], hi[1], lo[2], hi[2],
                                           yaw=yaw))
    return out


def obstacles(sc: Scenario) -> list:
    return shapes(sc.world) if sc.world is not None else []


def _fmt(v: np.ndarray) -> str:
    return "[" + ", ".join(f"{x:g}" for x in v) + "]"


MAX_NOISE_SEGMENTS = 2e7  # the gusts' bound on their samples (cpp/src/control/wind.cpp), for the control noise too
SEED_STRIDE = 7919  # vehicle i's control noise and gusts: seed + SEED_STRIDE x i (independent streams)


def _seed(seed: int, index: int) -> int:
    return (int(seed) + SEED_STRIDE * index) & (2**64 - 1)


@dataclass(repr=False)
class PreparedVehicle:
    """One vehicle's settings for the core, every input checked: its model, initial state, controller, simulation
    (its own wind and noise streams), and either the planner's settings (planner fields) or the analytic
    reference field."""

    flight: Flight
    model: Any  # _core.control.VehicleModel
    lam0: np.ndarray
    u0: np.ndarray
    controller: Any  # _core.control.ControllerSettings
    simulation: Any  # _core.control.SimulationSettings (its wind: the known wind, with this vehicle's gusts)
    planner: Any = None  # _core.planner.PlannerSettings, for a planner field
    analytic: Any = None  # _core.control.ReferenceField, for an attractor, line, orbit or spiral field

    @property
    def name(self) -> str:
        return self.flight.name

    @property
    def u_min(self) -> np.ndarray:
        return np.asarray(self.controller.u_min)

    @property
    def u_max(self) -> np.ndarray:
        return np.asarray(self.controller.u_max)

    def __repr__(self) -> str:
        return f"PreparedVehicle({self.flight.name}, {self.model.name}, {self.flight.field.type})"


@dataclass(repr=False)
class Prepared:
    """A scenario translated once into everything the core needs (the translation stage's one product): planning,
    simulation and outputs read this and the results, never the scenario's raw values again."""

    scenario: Scenario
    vehicles: list[PreparedVehicle]
    obstacles: list  # core shapes of [world] obstacles
    grid: Any = None  # _core.geometry.Grid of [world]
    known_wind: Any = None  # the one known wind (mean and spatial, no gusts), or None
    sensor: Any = None  # _core.planner.SensorSettings with [sensing]
    warnings: list[str] = field(default_factory=list)

    def __repr__(self) -> str:
        return f"Prepared({self.scenario.title!r}, {len(self.vehicles)} vehicle(s))"


def check(sc: Scenario) -> None:
    """The checks that need the core: the grid, starts and goals inside the world and outside every obstacle,
    the models and their names, the memory a plan would take."""
    prepare(sc, planners=False)


def _inside(world: Any, point: np.ndarray) -> str:
    """Why a point is refused as inside an obstacle: a map's unknown cell is named as unknown (contract v3)."""
    from .scenario.maps import UNKNOWN

    p = np.asarray(point, dtype=float)
    for i, ob in enumerate(world.obstacles):
        data = getattr(ob, "data", None) if ob.shape == "map" else None
        if data is None or ob.unknown != "obstacle":
            continue
        if data.dims == 3:
            layers, rows, cols = data.state.shape
            cell = [int(np.floor((p[k] - data.lower[k]) / data.resolution)) for k in range(3)]
            if not all(0 <= c < n for c, n in zip(cell, (cols, rows, layers), strict=True)):
                continue
            state = data.state[cell[2], rows - 1 - cell[1], cell[0]]
        else:
            rows, cols = data.state.shape
            q = data.to_map(p[:2])
            c = int(np.floor((q[0] - data.lower[0]) / data.resolution))
            r = rows - 1 - int(np.floor((q[1] - data.lower[1]) / data.resolution))
            if not (0 <= c < cols and 0 <= r < rows):
                continue
            state = data.state[r, c]
        if state == UNKNOWN:
            return (f"lies in an unknown cell of the map {ob.path} ([world.obstacles.{i}] unknown = \"obstacle\" "
                    f"makes unknown space an obstacle; unknown = \"free\" would fly there): {_fmt(point)}")
    return f"lies inside an obstacle: {_fmt(point)}"


def _check_world(sc: Scenario) -> tuple[Any, list]:
    world = sc.world
    check_grid_size(sc)
    g = grid(sc)
    obs = shapes(world)
    box = f"{_fmt(world.lower)} .. {_fmt(world.upper)}"
    d = world.dims
    for f in sc.flights:
        pos = f.position[:d]
        if np.any(pos < world.lower) or np.any(pos > world.upper):
            raise error(sc.path, f.table, "position", f"lies outside the world {box}: {_fmt(f.position)}")
        if obs and geometry.signed_distances(obs, pos[None, :])[0] <= 0.0:
            raise error(sc.path, f.table, "position", _inside(world, f.position))
        goal = getattr(f.field, "goal", None)
        if goal is not None:
            if np.any(goal < world.lower) or np.any(goal > world.upper):
                raise error(sc.path, f.field_table, "goal", f"lies outside the world {box}: {_fmt(goal)}")
            if obs and geometry.signed_distances(obs, goal[None, :])[0] <= 0.0:
                raise error(sc.path, f.field_table, "goal", _inside(world, goal))
    if any(f.field.type in PLANNER_FIELDS for f in sc.flights):
        check_grid_memory(sc, g)
    return g, obs


def prepare(sc: Scenario, planners: bool = True) -> Prepared:
    """The translation stage: the scenario checked against the core and turned into its settings, once. The known
    wind is built once; each vehicle's gusts and noise are seeded from it (seed + SEED_STRIDE x index).
    planners=False: the checks only (the planner's per-node arrays are not built)."""
    g, obs = _check_world(sc) if sc.world is not None else (None, [])
    check_plant(sc)
    models = [model(sc, f) for f in sc.flights]
    starts = [initial_state(sc, f, m) for f, m in zip(sc.flights, models, strict=True)]
    controllers = [controller_settings(sc, f, m) for f, m in zip(sc.flights, models, strict=True)]
    check_output_memory(sc, models)
    known = known_wind(sc)
    vehicles = []
    for f, m, (lam0, u0), cs in zip(sc.flights, models, starts, controllers, strict=True):
        ss = simulation_settings(sc, m, f, known)
        pv = PreparedVehicle(f, m, lam0, u0, cs, ss)
        if f.field.type in PLANNER_FIELDS:
            if planners:
                pv.planner = planner_settings(sc, f, g, known)
        else:
            pv.analytic = analytic_reference(f)
        vehicles.append(pv)
    sensor = None
    if sc.sensing is not None:
        sensor = planner.SensorSettings()
        if sc.sensing.range is not None:
            sensor.range = sc.sensing.range
        if sc.sensing.fov is not None:
            sensor.fov = sc.sensing.fov
    return Prepared(sc, vehicles, obs, g, known, sensor,
                    wind_warnings(sc, known, models) + plant_warnings(sc) + map_warnings(sc))


def _meminfo(field: str, path: str = "/proc/meminfo") -> float | None:
    try:
        with open(path) as fh:
            for line in fh:
                if line.startswith(field + ":"):
                    return float(line.split()[1]) * 1024.0
    except OSError:
        pass
    return None


def _read_number(path: Path) -> float | None:
    try:
        text = path.read_text().strip()
    except OSError:
        return None
    return None if text in ("", "max") else float(text)


def available_memory() -> float:
    """Bytes a new allocation may take: the smaller of MemAvailable, what the address-space limit (RLIMIT_AS)
    leaves and what the cgroup's memory.max leaves; +inf when none is known."""
    import resource

    have = [_meminfo("MemAvailable")]
    soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    if soft != resource.RLIM_INFINITY:
        have.append(soft - (_meminfo("VmSize", "/proc/self/status") or 0.0))
    try:
        rel = next(line.split(":", 2)[2].strip() for line in Path("/proc/self/cgroup").read_text().splitlines()
                   if line.startswith("0::"))
        group = Path("/sys/fs/cgroup") / rel.lstrip("/")
        limit, used = _read_number(group / "memory.max"), _read_number(group / "memory.current")
        if limit is not None:
            have.append(limit - (used or 0.0))
    except (OSError, StopIteration, IndexError, ValueError):
        pass
    known = [h for h in have if h is not None]
    return max(0.0, min(known)) if known else math.inf


def memory_limit() -> float:
    """What one plan or run may take: HPFVVA_MEMORY_LIMIT (bytes), or 80% of available_memory()."""
    return float(os.environ.get("HPFVVA_MEMORY_LIMIT", "0") or 0) or 0.8 * available_memory()


def _too_much(sc: Scenario, table: str, key: str, what: str, need: float) -> None:
    limit = memory_limit()
    if need > limit:
        raise error(sc.path, table, key, f"{what} would need about {need / 2**30:.3g} GiB, more than the "
                                         f"{limit / 2**30:.3g} GiB available")


def check_plant(sc: Scenario) -> None:
    """Contract v3, "Plants": the pairings of plant and model, and what this version does not fly."""
    p = sc.plant
    for f in sc.flights:
        if p.type == "rotorpy" and f.vehicle.model != "multirotor":
            why = _multirotor_form(sc, f)
            if why:
                raise error(sc.path, "plant", "type", f"\"rotorpy\" flies [vehicle] model = \"multirotor\" or a "
                            f"model file of its form, not {f.vehicle.model!r} ({f.table} model: {why})")
        if p.type == "jsbsim":
            if f.vehicle.model not in ("fixed_wing", "fixed_wing_aero"):
                raise error(sc.path, "plant", "type", f"\"jsbsim\" flies [vehicle] model = \"fixed_wing\" or "
                            f"\"fixed_wing_aero\", not {f.vehicle.model!r} ({f.table} model)")
            if sc.world.origin is None:
                raise error(sc.path, "world", "origin", "is required with [plant] type = \"jsbsim\" (the local "
                            "flat-earth frame's anchor: { lat, lon, alt })")
            if abs(float(f.vehicle.state.get("gamma", 0.0))) > 0.0:
                raise error(sc.path, f.table, "state.gamma", "must be 0 with [plant] type = \"jsbsim\" (the start is "
                            "JSBSim's trimmed level flight)")
    if p.type == "jsbsim":
        from .jsbsim_plant import aircraft_known

        why = aircraft_known(p.aircraft, sc.path.parent if sc.path else None)
        if why:
            raise error(sc.path, "plant", "aircraft", why)
    for key in ("attitude_time_constant", "motor_time_constant"):
        if getattr(p, key) == 0.0:
            continue
        if p.type != "model":
            raise error(sc.path, "plant", key, f"is a lag of the model plant; [plant] type is {p.type!r}")
        for f in sc.flights:
            if f.vehicle.model != "multirotor" and _multirotor_form(sc, f):
                raise error(sc.path, "plant", key, f"lags a multirotor's attitude and thrust, not {f.vehicle.model!r} "
                            f"({f.table} model: {_multirotor_form(sc, f)})")


def _multirotor_form(sc: Scenario, f: Flight) -> str:
    """Why the model of flight f is not of the multirotor's form RotorPy's command reads ('' when it is): a model
    file whose first states are (vx, vy, vz), whose controls are (thrust, roll, pitch[, yaw_rate]), with the wind as
    airspeed drag and a tilt cone on roll and pitch (docs/user-models.md)."""
    from . import user_models

    if not user_models.is_user_model(f.vehicle.model):
        return "not a multirotor"
    file, name = user_models.split(f.vehicle.model, Path(sc.path).parent if sc.path else None)
    try:
        um = user_models.read(file, name)
    except user_models.ModelFileError as exc:
        raise error(sc.path, f.table, "model", str(exc)) from None
    yaw = um.controls[3:] == ["yaw_rate"] and um.states[3:] == ["yaw"]
    if um.states[:3] != ["vx", "vy", "vz"] or um.controls[:3] != ["thrust", "roll", "pitch"] or (
            len(um.controls) > 3 and not yaw) or (len(um.states) > 3 and not yaw):
        return "its states must be vx, vy, vz[, yaw] and its controls thrust, roll, pitch[, yaw_rate]"
    if um.airspeed_drag is None or um.tilt_cone is None or um.tilt_cone[:2] != ("roll", "pitch"):
        return "it must state its airspeed_drag and a tilt_cone on roll and pitch"
    return ""


def map_warnings(sc: Scenario) -> list[str]:
    """What the map readers had to say of valid maps (a free_thresh that makes map_saver's unknown grey free)."""
    out: list[str] = []
    for ob in (sc.world.obstacles if sc.world is not None else []):
        data = getattr(ob, "_data", None)
        for note in (getattr(data, "notes", None) or []):
            if note not in out:
                out.append(note)
    return out


def plant_warnings(sc: Scenario) -> list[str]:
    """A measured lambda' closes eq. (14)'s loop through the plant's attitude: its rate at hover, K_u g^2 (J_u J_u^T =
    g^2 I), must stay well below the attitude loop's bandwidth. Measured on RotorPy's hummingbird (bandwidth 23
    rad/s) in the two-routes wind: K_u = 1 (96/s) saturates thrust and tilt and times out; K_u = 0.1 (9.6/s)
    converges (docs/plants.md)."""
    p = sc.plant
    if p.type == "rotorpy":
        from .rotorpy_plant import attitude_bandwidth

        bw, who = attitude_bandwidth(p.vehicle), f"RotorPy's {p.vehicle}"
    elif p.type == "model" and p.attitude_time_constant > 0:
        bw, who = 1.0 / p.attitude_time_constant, "the model plant's attitude lag"
    else:
        return []
    out = []
    defaults = control.ControllerSettings()
    for f in sc.flights:
        # The velocity loop (K_lambda) and the field's slope near the goal (speed / slow_radius, a position gain)
        # against the attitude loop: measured on RotorPy's Crazyflie in the quickstart room (bench/
        # multirotor_vs_se3.py): a slope of 6/s (3 m/s, slow_radius 0.5) left the vehicle circling, 2/s and 4/s
        # arrived.
        k_l = f.controller.k_lambda if f.controller.k_lambda is not None else defaults.k_lambda
        slow = getattr(f.field, "slow_radius", None)
        slope = abs(f.field.speed) / slow if slow else 0.0
        if max(k_l, slope) > 0.25 * bw:
            what = (f"K_lambda = {k_l:g}/s" if k_l >= slope
                    else f"the field's slope near the goal (speed / slow_radius) {slope:.3g}/s")
            out.append(f"[{f.controller_table if k_l >= slope else f.field_table}] {what} is above a quarter of the "
                       f"attitude bandwidth of {who} ({bw:.3g} rad/s): the vehicle may circle the goal or leave; "
                       f"keep it below {0.25 * bw:.3g}/s (a larger slow_radius or a smaller K_lambda)")
        k_u = f.controller.k_u if f.controller.k_u is not None else defaults.k_u
        g = float(f.vehicle.params.get("g", 9.81))
        # The sampled controller integrates u' = Q by forward Euler over the command period: near hover Q's loop
        # runs at K_u g^2, and the step is stable only while K_u g^2 / rate < 2 (monotone below 1).
        if p.rate and k_u * g * g / p.rate > 1.0:
            out.append(f"[{f.controller_table}] K_u g^2 = {k_u * g * g:.3g}/s at [plant] rate = {p.rate:g} Hz: the "
                       f"sampled controller's Euler step of u' = Q overshoots above K_u g^2 / rate = 1 and diverges "
                       f"above 2 (here {k_u * g * g / p.rate:.3g}); K_u <= {p.rate / (g * g):.2g} or a higher rate")
        if f.controller.lambda_rate != "measured":
            continue
        if k_u * g * g > 0.5 * bw:
            out.append(f"[{f.controller_table}] lambda_rate = \"measured\" with K_u g^2 = {k_u * g * g:.3g}/s, above "
                       f"half the attitude bandwidth of {who} ({bw:.3g} rad/s): the loop "
                       f"through the plant's attitude may not settle; K_u <= {0.5 * bw / (g * g):.2g} keeps it below")
    return out


def check_grid_size(sc: Scenario) -> None:
    """A grid too fine or too large for memory is refused before any of it is allocated (in floats: an extent
    of 1e308 or a spacing of 1e-300 does not overflow here)."""
    w = sc.world
    cells = [(float(w.upper[k]) - float(w.lower[k])) / w.resolution for k in range(w.dims)]  # inf, no warning
    nodes = math.prod(c + 1 for c in cells) if all(math.isfinite(c) for c in cells) else math.inf
    if not nodes < 2**40:
        raise error(sc.path, "world", "resolution", f"a grid of {' x '.join(f'{c + 1:.3g}' for c in cells)} nodes "
                                                    "is beyond any memory; coarsen the resolution")


def solver_method(sc: Scenario) -> Any:
    """[solver] method as the core's SolverMethod."""
    return planner.SolverMethod.__members__[{"auto": "automatic"}.get(sc.solver.method, sc.solver.method)]


def check_grid_memory(sc: Scenario, g: Any) -> float:
    """Refuse, before allocating anything, a grid whose planning would not fit in memory."""
    shape = list(g.shape) + [1] * (3 - g.dims)
    printed = any(getattr(f.field, "formulation", None) == "direct" for f in sc.flights)  # eq. (1) as printed
    # The solver plan() will use, for at most every node an unknown (a problem with fewer unknowns is small
    # enough for the direct estimate not to matter).
    multigrid = planner.chooses_multigrid(solver_method(sc), planner.Formulation.direct if printed
                                          else planner.Formulation.scaled, g.dims, math.prod(shape),
                                          sc.sensing is not None)
    need = geometry.estimate_plan_memory(g.dims, shape, multigrid)
    _too_much(sc, "world", "resolution", f"a grid of {' x '.join(str(n) for n in g.shape)} nodes", need)
    return need


def check_output_memory(sc: Scenario, models: list[Any]) -> None:
    """t_end / output_dt rows of every vehicle's trajectory, held in memory before they are written."""
    ss = control.SimulationSettings()
    t_end = sc.simulation.t_end or ss.t_end
    dt = min(sc.simulation.output_dt or ss.output_dt, t_end)
    rows = t_end / dt + 2
    # per row: t, P, lambda, u, P_r_dot and four diagnostics, in the core, its result and the Python copies
    width = sum(3 + len(m.state_names) + len(m.control_names) + 3 + 5 for m in models)
    _too_much(sc, "simulation", "output_dt", f"t_end / output_dt = {rows:.3g} output rows", 4 * 8.0 * rows * width)


# ---- the planner ------------------------------------------------------------------------------------------


def fitness(world: World, spec: Any, g: Any) -> tuple[np.ndarray, list]:
    """beta at every node of grid g (eq. 4), and the beta = 0 parts as shapes that the path may never enter."""
    axes = [world.lower[k] + world.resolution * np.arange(n) for k, n in enumerate(g.shape)]
    pts = np.stack([a.ravel() for a in np.meshgrid(*axes, indexing="ij")], axis=1)
    beta = np.full(len(pts), spec.default_fitness)
    forbidden = []
    img = spec.fitness_image
    if img is not None:
        rows, cols = img.shape
        c = np.clip(np.floor((pts[:, 0] - world.lower[0]) / (world.upper[0] - world.lower[0]) * cols), 0, cols - 1)
        r = np.clip(np.floor((world.upper[1] - pts[:, 1]) / (world.upper[1] - world.lower[1]) * rows), 0, rows - 1)
        beta = img[r.astype(int), c.astype(int)].astype(float)
        if np.any(img == 0.0):
            forbidden.append(geometry.ImageShape(world.dims, (img == 0.0).astype(np.uint8), world.lower[0],
                                                 world.upper[0], world.lower[1], world.upper[1],
                                                 world.lower[2] if world.dims == 3 else 0.0,
                                                 world.upper[2] if world.dims == 3 else 0.0))
    regions = spec.fitness_regions
    for shp, reg in zip(shapes(world, regions), regions, strict=True):
        inside = geometry.signed_distances([shp], np.ascontiguousarray(pts)) <= g.tie  # the core's tie rule
        beta[inside] = reg.value
        if reg.value == 0.0:
            forbidden.append(shp)
    return beta, forbidden


def planner_settings(sc: Scenario, flight: Flight, g: Any = None, known: Any = None) -> Any:
    """The planner's settings for one vehicle of the scenario (its field must be a planner field); g: the world's
    grid, known: the known wind (a drift field's), when already built."""
    spec, world = flight.field, sc.world
    st = planner.PlannerSettings()
    st.grid = g if g is not None else grid(sc)
    if world.boundary is not None:
        st.open_boundary = world.boundary == "open"
    st.obstacles = shapes(world)
    st.start = _pad3(flight.position[: world.dims])
    st.goal = _pad3(spec.goal)
    if spec.goal_radius is not None:
        st.goal_radius = spec.goal_radius
    if world.margin is not None:
        st.margin = world.margin
    if spec.type in ("harmonic", "drift") and spec.formulation is not None:
        st.formulation = planner.Formulation.__members__[spec.formulation]
    if spec.type == "drift":
        st.drift = True
        if spec.drift_gain is not None:
            st.drift_gain = spec.drift_gain
        st.drift_speed = spec.speed
        st.drift_wind = node_winds(sc, flight, st.grid, known).ravel()
    st.method = solver_method(sc)
    if sc.solver.tolerance is not None:
        st.tolerance = sc.solver.tolerance
    st.certify = sc.solver.certify is not False
    st.certify_always = sc.solver.certify == "always"
    if spec.type == "directional":
        st.regions = [planner.DirectionalRegion(shp, _pad3(r.direction / np.linalg.norm(r.direction)))
                      for shp, r in zip(shapes(world, spec.regions), spec.regions, strict=True)]
        if spec.sigma_forward is not None:
            st.sigma_forward = spec.sigma_forward
        if spec.sigma_backward is not None:
            st.sigma_backward = spec.sigma_backward
    if spec.type == "weighted":
        beta, forbidden = fitness(world, spec, st.grid)
        st.fitness = beta
        st.forbidden = forbidden
        if spec.start_radius is not None:
            st.start_radius = spec.start_radius
    return st


def replanner_settings(prepared: Prepared, pv: PreparedVehicle) -> Any:
    """The settings of the Replanner that flies vehicle pv's field: its planner settings, and with [sensing] the
    world without its obstacles (every obstacle the vehicle knows comes from its map) replanned on what it sees
    (the core then chooses the solver for sensed replans)."""
    st = pv.planner
    if prepared.scenario.sensing is not None:
        st = copy.copy(st)
        st.obstacles = []  # unknown space is free (or blocked) per [sensing] unknown; what is seen comes per node
        st.sensed = True
    return st


def harmonic_reference(flight: Flight, field: Any, goal_radius: float, known: Any = None) -> Any:
    """The reference velocity of eq. (1), (3) or (4): speed * ramp * (-grad V / |grad V|); a drift field's at the
    airspeed `speed` through the known wind (the wind triangle; known: the prepared known wind)."""
    spec = flight.field
    altitude = spec.altitude if spec.altitude is not None else float(flight.position[2])
    ref = control.HarmonicReference(field, _pad3(spec.goal), goal_radius, spec.speed, spec.slow_radius, altitude,
                                    spec.altitude_gain)
    if spec.max_acceleration:
        ref.limit_acceleration(spec.max_acceleration)
    if spec.type == "drift":
        if known is None:
            raise ValueError("harmonic_reference: a drift field's reference needs the known wind")
        ref.fly_airspeed(known)
    return ref


# ---- the wind ----------------------------------------------------------------------------------------------


def known_wind(sc: Scenario) -> Any:
    """The mean and spatial wind of [wind] as a core WindField, without gusts (what the controller and the drift
    planner know); None without [wind]."""
    w = sc.wind
    if w is None:
        return None
    with keyed(sc):
        field = control.WindField(_pad3(w.mean) if w.mean is not None else [0.0, 0.0, 0.0])
        if w.data is not None:
            d = w.data
            field.set_spatial(d.dims, _pad3(d.lower), _pad3(list(d.spacing) + [1.0] * (3 - d.dims)), *d.w)
    return field


def wind_field(sc: Scenario, flight: Flight, t_end: float, known: Any = None) -> Any:
    """The whole wind vehicle `flight` flies in: the known wind (known_wind, built once by prepare) plus the Dryden
    gusts, seeded per vehicle (seed + SEED_STRIDE x index, as the control noise), their time scale L / V from the
    vehicle's field speed."""
    w = sc.wind
    known = known if known is not None else known_wind(sc)
    if known is None or w.turbulence is None:
        return known
    st = control.DrydenSettings()
    st.intensity = w.intensity
    if w.length_scale is not None:
        st.length_scale = w.length_scale
    st.airspeed = abs(flight.field.speed) if flight.field.speed != 0 else 1.0
    st.seed = _seed(int(w.seed) if w.seed is not None else st.seed, flight.index)
    st.t_end = t_end
    with keyed(sc, flight):
        return known.with_turbulence(st)


def node_winds(sc: Scenario, flight: Flight, g: Any, known: Any = None) -> np.ndarray:
    """The known wind at every node of grid g (N x 3; a 2-D world's nodes at the vehicle's altitude)."""
    world = sc.world
    axes = [world.lower[k] + world.resolution * np.arange(n) for k, n in enumerate(g.shape)]
    pts = np.stack([a.ravel() for a in np.meshgrid(*axes, indexing="ij")], axis=1)
    if world.dims == 2:
        spec = flight.field
        altitude = spec.altitude if spec.altitude is not None else float(flight.position[2])
        pts = np.column_stack([pts, np.full(len(pts), altitude)])
    known = known if known is not None else known_wind(sc)
    return known.knowns(np.ascontiguousarray(pts))


def wind_warnings(sc: Scenario, wind: Any, models: list | None = None) -> list[str]:
    """Contract v2: a known wind as fast as a vehicle's field speed is not bad input, but it is said: against it
    the vehicle cannot make way, and the goal may be unreachable upwind (wind: the known wind, or None). Not for a
    model whose field speed is a ground speed (airspeed drag: a multirotor tilts into the wind)."""
    if wind is None:
        return []
    top = wind.max_known_speed()
    out = []
    for i, f in enumerate(sc.flights):
        if models is not None and models[i].airspeed_drag:
            continue
        if top >= abs(f.field.speed):
            who = f"vehicle {f.name}" if sc.multi else "the vehicle"
            out.append(f"{sc.path}: [wind]: the known wind reaches {top:.4g}, at least {who}'s field speed "
                       f"{abs(f.field.speed):g}: flying against it the vehicle cannot make way, and the goal may be "
                       "unreachable upwind")
    return out


def analytic_reference(flight: Flight) -> Any:
    """The attractor, line, orbit and spiral fields."""
    spec = flight.field
    if spec.type == "attractor":
        return control.AttractorField(spec.target, spec.speed, spec.slow_radius)
    if spec.type == "line":
        return control.LineField(spec.point, spec.direction, spec.speed, spec.approach_angle, spec.gain)
    if spec.type == "orbit":
        return control.OrbitField(spec.center[0], spec.center[1], spec.radius, spec.altitude, spec.speed,
                                  spec.clockwise, spec.approach_angle, spec.gain, spec.altitude_gain)
    return control.SpiralField(spec.center[0], spec.center[1], spec.altitude, spec.spacing, spec.speed,
                               spec.altitude_gain)


def loiter(sc: Scenario, flight: Flight, m: Any, reference: Any) -> Any:
    """Contract v2, "Outcomes": a vehicle that cannot hover (a stall speed params.v_min > 0) flying to a goal
    loiters there, on a circle of params.loiter_radius (default half of goal_tolerance) at its stall speed; the
    reference is wrapped so (other fields and vehicles that can hover: unchanged)."""
    spec = flight.field
    if m.stall_speed <= 0 or spec.type not in (*PLANNER_FIELDS, "attractor"):
        return reference
    radius = m.loiter_radius if m.loiter_radius > 0 else 0.5 * sc.simulation.goal_tolerance
    if spec.type == "attractor":
        goal, planar = list(spec.target), False
    else:
        planar = len(spec.goal) == 2
        altitude = spec.altitude if spec.altitude is not None else float(flight.position[2])
        goal = [*spec.goal[:2], altitude] if planar else list(spec.goal)
    feed_forward = flight.controller.loiter_feed_forward is not False
    with keyed(sc, flight):
        return control.LoiterField(reference, goal, radius, m.stall_speed, 2.0 * radius, planar, feed_forward)


# ---- the vehicle and the controller ---------------------------------------------------------------------


def _close(name: str, known: list[str]) -> str:
    m = difflib.get_close_matches(name, known, n=1, cutoff=0.5)
    return f" (did you mean '{m[0]}'?)" if m else f" (known: {', '.join(known)})"


def model(sc: Scenario, flight: Flight) -> Any:
    veh = flight.vehicle
    from . import user_models

    if user_models.is_user_model(veh.model):  # contract v3, "Models a user writes"
        file, name = user_models.split(veh.model, Path(sc.path).parent if sc.path else None)
        try:
            params = dict(veh.params)
            if sc.plant.type == "rotorpy":  # the vehicle's own mass and thrust, unless the scenario says
                from .rotorpy_plant import max_thrust, rotorpy_params

                has = user_models.read(file, name).params
                if "thrust_max" in has:
                    params.setdefault("thrust_max", max_thrust(sc.plant.vehicle))
                if "mass" in has:
                    params.setdefault("mass", float(rotorpy_params(sc.plant.vehicle)["mass"]))
            with keyed(sc, flight):
                return user_models.make(file, name, params)
        except user_models.ModelFileError as exc:
            msg = str(exc)
            if msg.startswith("params."):
                key, _, why = msg.partition(": ")
                raise error(sc.path, flight.table, key, why) from None
            raise error(sc.path, flight.table, "model", msg) from None
    known = [d.name for d in control.list_models()]
    if veh.model not in known:
        raise error(sc.path, flight.table, "model", f"unknown model {veh.model!r}{_close(veh.model, known)}")
    scalars = {k: v for k, v in veh.params.items() if not isinstance(v, (np.ndarray, str))}
    actuation = np.zeros((0, 0))
    for k, v in veh.params.items():
        if isinstance(v, str):  # "control": only a multirotor's yaw
            if not (veh.model == "multirotor" and k == "yaw"):
                raise error(sc.path, flight.table, f"params.{k}", "must be a number, got 'control'")
            scalars["yaw_control"] = 1.0
            continue
        if isinstance(v, np.ndarray) and veh.model == "multirotor" and k == "drag":
            if v.shape != (3,):
                raise error(sc.path, flight.table, "params.drag", f"must be [dx, dy, dz], got shape {v.shape}")
            scalars.update(drag_x=float(v[0]), drag_y=float(v[1]), drag_z=float(v[2]))
            continue
        if veh.model == "multirotor" and k in ("drag_x", "drag_y", "drag_z", "yaw_control"):
            raise error(sc.path, flight.table, f"params.{k}", "unknown parameter of model multirotor (give "
                        "drag = [dx, dy, dz] and yaw = \"control\")")
        if isinstance(v, np.ndarray):
            if k != "actuation":
                raise error(sc.path, flight.table, f"params.{k}", "must be a number")
            if v.ndim != 2 or v.size == 0:
                raise error(sc.path, flight.table, "params.actuation",
                            f"must be a 3 x m matrix with m >= 1, got shape {v.shape}")
            actuation = v
    if sc.plant.type == "rotorpy" and veh.model == "multirotor":  # the vehicle's own, unless the scenario says
        from .rotorpy_plant import max_thrust, rotorpy_params

        scalars.setdefault("thrust_max", max_thrust(sc.plant.vehicle))
        scalars.setdefault("mass", float(rotorpy_params(sc.plant.vehicle)["mass"]))
    if sc.plant.type == "jsbsim" and veh.model in ("fixed_wing", "fixed_wing_aero"):  # the aircraft's own
        from .jsbsim_plant import default_params, identified

        table = identified(jsbsim_aircraft(sc))
        for k, v in default_params(table, float(flight.field.speed), model=veh.model).items():
            scalars.setdefault(k, v)
    with keyed(sc, flight):
        return control.make_model(veh.model, scalars, actuation)


def jsbsim_aircraft(sc: Scenario) -> str:
    """[plant] aircraft: a name the jsbsim package ships, or a folder (relative to the scenario file)."""
    a = sc.plant.aircraft
    if sc.path is not None and ("/" in a or a.startswith(".")):
        return str((Path(sc.path).parent / a).resolve())
    return a


def scenario_params(model_name: str, params: list) -> list[tuple[str, str, str]]:
    """A model's parameters as a scenario names them (name, default, meaning): the inverse of model()'s unfolding of
    a multirotor's `drag = [dx, dy, dz]` into drag_x, drag_y, drag_z and of `yaw = "control"` into yaw_control."""
    out = [(p.name, f"{p.default:g}", p.meaning) for p in params]
    if model_name != "multirotor":
        return out
    by = {p.name: p for p in params}
    drag = ", ".join(f"{by[k].default:g}" for k in ("drag_x", "drag_y", "drag_z"))
    out = [x for x in out if x[0] not in ("drag_x", "drag_y", "drag_z", "yaw_control")]
    at = next(i for i, x in enumerate(out) if x[0] == "g") + 1
    out.insert(at, ("drag", f"[{drag}]", "linear drag per axis (1/s), against the airspeed"))
    return [(n, d, m + ', or "control": yaw a state and yaw_rate a fourth control' if n == "yaw" else m)
            for n, d, m in out]


def _named(sc: Scenario, table: str, key: str, values: dict[str, float], names: list[str], default: float,
           what: str) -> np.ndarray:
    out = np.full(len(names), default, dtype=float)
    for name, v in values.items():
        if name not in names:
            raise error(sc.path, table, f"{key}.{name}", f"unknown {what} of this model{_close(name, names)}")
        out[names.index(name)] = v
    return out


def initial_state(sc: Scenario, flight: Flight, m: Any) -> tuple[np.ndarray, np.ndarray]:
    """lambda(0) and u(0) by name (missing names are 0), checked against the model's singular set."""
    veh = flight.vehicle
    lam0 = _named(sc, flight.table, "state", veh.state, list(m.state_names), 0.0, "state")
    names = list(m.control_names)
    u0 = _named(sc, flight.table, "control", veh.control, names, 0.0, "control")
    hover = np.asarray(m.hover_control, dtype=float)  # a multirotor starts at hover unless told (others: 0)
    for i, name in enumerate(names):
        if name not in veh.control:
            u0[i] = hover[i]
    if sc.plant.type == "jsbsim":  # contract v3: a trimmed level flight at the field's speed unless told
        from .jsbsim_plant import identified, level_controls

        if "v" not in veh.state:
            lam0[0] = float(flight.field.speed)
        table = identified(jsbsim_aircraft(sc))
        if not table["stall_speed"] <= lam0[0] <= table["max_speed"]:
            raise error(sc.path, *((flight.table, "state.v") if "v" in veh.state else (flight.field_table, "speed")),
                        f"JSBSim's {sc.plant.aircraft} trims in level flight from {table['stall_speed']:g} to "
                        f"{table['max_speed']:g} m/s, not at {lam0[0]:g}")
        level = level_controls(m, lam0)
        for i, name in enumerate(names):
            if name not in veh.control:
                u0[i] = level[i]
    states = list(m.state_names)
    for ok, name, k in zip(m.regularity(lam0), m.regularity_names, m.regularity_states, strict=True):
        if not ok > 0:
            raise error(sc.path, flight.table, f"state.{states[k]}",
                        f"the start must satisfy {name} (the model is singular there)")
    return lam0, u0


def controller_settings(sc: Scenario, flight: Flight, m: Any) -> Any:
    c, ct = flight.controller, flight.controller_table
    names = list(m.control_names)
    cs = control.ControllerSettings()
    if c.k_u is not None:
        cs.k_u = c.k_u
    if c.k_lambda is not None:
        cs.k_lambda = c.k_lambda
    if c.barrier_gain is not None:
        cs.barrier_gain = c.barrier_gain
    if c.feed_forward is not None:
        cs.feed_forward = c.feed_forward
    if c.wind_compensation is not None:
        cs.wind_compensation = c.wind_compensation
    # None: the core's default for the model (turning from rest for a vehicle that can rest, docs/controller.md)
    cs.turn_speed = c.turn_speed if c.turn_speed is not None else control.default_turn_speed(m, cs.k_lambda)
    lo, hi = m.default_bounds  # the model's own (a multirotor's thrust range), where the scenario gives none
    u_min = _named(sc, ct, "u_min", c.u_min, names, -math.inf, "control")
    u_max = _named(sc, ct, "u_max", c.u_max, names, math.inf, "control")
    for i, name in enumerate(names):
        if name not in c.u_min:
            u_min[i] = lo[i]
        if name not in c.u_max:
            u_max[i] = hi[i]
    _, u0 = initial_state(sc, flight, m)
    cone = m.tilt_cone
    if cone is not None:
        r, p, tilt = cone
        if math.cos(u0[r]) * math.cos(u0[p]) < math.cos(tilt):
            raise error(sc.path, flight.table, "control.roll",
                        f"the initial roll and pitch tilt the vehicle by more than params.tilt_max = {tilt:g} rad")
    if c.lambda_rate is not None:
        cs.measured_lambda_rate = c.lambda_rate == "measured"
    cs.lead_time = c.lead_time
    if c.u_scale:
        scale = _named(sc, ct, "u_scale", c.u_scale, names, 1.0, "control")
        for i, name in enumerate(names):
            if not (scale[i] > 0.0 and math.isfinite(scale[i])):
                raise error(sc.path, ct, f"u_scale.{name}", f"must be a positive number, got {scale[i]:g}")
        cs.u_scale = scale
    if c.lambda_scale:
        states = list(m.state_names)
        scale = _named(sc, ct, "lambda_scale", c.lambda_scale, states, 1.0, "state")
        for i, name in enumerate(states):
            if not (scale[i] > 0.0 and math.isfinite(scale[i])):
                raise error(sc.path, ct, f"lambda_scale.{name}", f"must be a positive number, got {scale[i]:g}")
        cs.lambda_scale = scale
    for i, name in enumerate(names):
        if u_min[i] > u_max[i]:
            raise error(sc.path, ct, f"u_min.{name}", f"exceeds u_max.{name} ({u_min[i]:g} > {u_max[i]:g})")
        if not u_min[i] <= u0[i] <= u_max[i]:
            raise error(sc.path, flight.table, f"control.{name}",
                        f"initial value {u0[i]:g} lies outside its bounds [{u_min[i]:g}, {u_max[i]:g}]")
    cs.u_min = u_min
    cs.u_max = u_max
    return cs


def simulation_settings(sc: Scenario, m: Any, flight: Flight | None = None, known: Any = None) -> Any:
    sim = sc.simulation
    ss = control.SimulationSettings()
    for key in ("t_end", "output_dt", "rtol", "atol"):
        if getattr(sim, key) is not None:
            setattr(ss, key, getattr(sim, key))
    if sc.wind is not None:
        ss.wind = wind_field(sc, flight or sc.flights[0], ss.t_end, known)
    ss.output_dt = min(ss.output_dt, ss.t_end)
    if sim.jacobian is not None:
        ss.exact_jacobian = sim.jacobian == "exact"
    ss.max_steps = int(sim.max_steps)
    if sim.stop_on_arrival and not sc.multi:  # several vehicles: the loop ends when every one has arrived
        ss.arrival_distance = sim.goal_tolerance
    # Contract v3, "Outcomes, round three": the run ends left_world outside the world's box (the planner's grid;
    # x and y only in a 2-D world) and diverged above max_speed_factor x the largest reference speed.
    if sc.world is not None:
        lo, hi = [-math.inf] * 3, [math.inf] * 3
        lo[: sc.world.dims] = [float(x) for x in sc.world.lower]
        hi[: sc.world.dims] = [float(x) for x in sc.world.upper]
        ss.world_lower, ss.world_upper = lo, hi
    f = flight or sc.flights[0]
    top = max(abs(float(f.field.speed)), float(m.stall_speed))
    if top > 0:
        wind = float(ss.wind.max_known_speed()) if sc.wind is not None else 0.0
        ss.max_speed = sim.max_speed_factor * (top + wind)
    if sim.noise is not None:
        ss.noise_std = _named(sc, "simulation.noise", "std", sim.noise.std, list(m.control_names), 0.0, "control")
        if sim.noise.seed is not None:
            ss.noise_seed = int(sim.noise.seed) & (2**64 - 1)
        ss.noise_seed = _seed(ss.noise_seed, flight.index if flight is not None else 0)  # a stream per vehicle
        if sim.noise.rate is not None:
            ss.noise_rate = sim.noise.rate
        segments = ss.t_end * ss.noise_rate  # the noise is held over 1 / rate: the run integrates segment by segment
        if any(abs(float(x)) > 0 for x in ss.noise_std) and not segments <= MAX_NOISE_SEGMENTS:
            key = "rate" if sim.noise.rate is not None else "std"
            raise error(sc.path, "simulation.noise", key,
                        f"t_end x rate = {ss.t_end:g} s x {ss.noise_rate:g} Hz asks for {segments:.3g} noise segments, "
                        f"more than the {MAX_NOISE_SEGMENTS:.0e} a run can integrate (as the gusts' samples)")
    _check_least_steps(sc, ss)
    return ss


def _check_least_steps(sc: Scenario, ss: Any) -> None:
    """Refuse, before it starts, a run whose least number of CVODE steps exceeds [simulation] max_steps: with
    obstacles a step is at most output_dt long (cpp/src/control/stepper.cpp), and each noise segment is a step."""
    least, why = 0.0, ""
    if sc.world is not None and sc.world.obstacles and ss.output_dt > 0:
        least, why = ss.t_end / ss.output_dt, f"t_end / output_dt = {ss.t_end:g} s / {ss.output_dt:g} s, and near " \
                                                 "obstacles a step is at most output_dt long"
    if len(ss.noise_std) and any(abs(float(x)) > 0 for x in ss.noise_std) and ss.t_end * ss.noise_rate > least:
        least, why = ss.t_end * ss.noise_rate, f"t_end x noise rate = {ss.t_end:g} s x {ss.noise_rate:g} Hz, and " \
                                               "every noise segment is a step"
    if least > ss.max_steps:
        raise error(sc.path, "simulation", "max_steps", f"the run needs at least {least:.3g} CVODE steps, more than "
                    f"its budget of {ss.max_steps:,}: {why}")
