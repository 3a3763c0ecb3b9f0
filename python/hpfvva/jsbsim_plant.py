"""Contract v3, "Plants": JSBSim aircraft (PyPI `jsbsim`, LGPL-2.1) as a plant stepped from outside, through an
autopilot's inner loops written here. Nothing of JSBSim is written again: its aircraft as the package ships them
(c172p, pa28, J3Cub, ...), its atmosphere, its engines and its own trim.

The VVA's fixed-wing models command u = (F_T, F_N, sigma) (eq. 6: the force along the velocity, the force normal to
it in the plane of the bank, and the bank) or (T, epsilon, sigma) (eq. 6-8). The inner loops turn them into the
four surface commands, at every JSBSim step (docs/plants.md, "JSBSim"):

- bank hold on the aileron: delta_a = k_phi (phi_c - phi) - k_p p + k_i_phi int(phi_c - phi), phi_c = -sigma
  (eq. 6's sigma turns psi, measured from x = east counter-clockwise, to the left for sigma > 0; an aircraft's
  positive bank turns it to the right);
- turn coordination on the rudder: delta_r = -k_beta beta - k_r (r - r_c), r_c = g tan(phi) / v (the yaw rate of a
  coordinated turn) and beta the sideslip;
- load-factor hold on the elevator: delta_e = -(k_n e + k_i_n int e) + k_q q, e = n_c - N_z, n_c = F_N / (m g)
  (JSBSim's elevator command is positive nose down; its pitch trim, set by its own trim, stays);
- thrust on the throttle: the throttle that trims level flight at the airspeed (the identified table) as the feed
  forward, plus a PI on the along-track acceleration, a_c = F_T / m - g sin(gamma) (eq. 6's v'), against the
  measured one (the airspeed's difference quotient, filtered to first order over 0.1 s).

The world is a local flat-earth frame at `[world] origin`: x east, y north (metres along the origin's meridian and
parallel, through the WGS-84 radii of curvature there), z the height above the origin's altitude. lambda = (v,
gamma, psi) is the air-relative velocity (the ground velocity less the wind): v the true airspeed, gamma its
climb angle, psi its direction from east counter-clockwise."""

from __future__ import annotations

import contextlib
import functools
import json
import math
import os
import sys
from collections.abc import Iterator
from dataclasses import asdict, dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

FT = 0.3048  # m
LBF = 4.4482216152605  # N
SLUG = 14.593902937  # kg
G = 9.80665
WGS84_A, WGS84_F = 6378137.0, 1.0 / 298.257223563


@dataclass
class InnerLoopGains:
    """The inner loops' gains (normalised surface command per unit of error; docs/plants.md, "JSBSim"). Defaults
    tuned on the c172p at 50 m/s (the step responses of tests/python/test_jsbsim.py)."""

    k_phi: float = 3.0  # aileron per rad of bank error
    k_p: float = 1.0  # aileron per rad/s of roll rate
    k_i_phi: float = 0.1  # aileron per rad s of integrated bank error
    k_beta: float = 1.5  # rudder per rad of sideslip
    k_r: float = 0.5  # rudder per rad/s of yaw rate error
    k_n: float = 0.08  # elevator per g of load-factor error
    k_i_n: float = 0.25  # elevator per g s of integrated load-factor error
    k_q: float = 0.6  # elevator per rad/s of pitch rate
    k_a: float = 0.05  # throttle per m/s^2 of along-track acceleration error
    k_i_a: float = 0.05  # throttle per m/s of integrated acceleration error
    accel_filter: float = 0.1  # s: the measured acceleration's first-order filter


def radii(lat_deg: float) -> tuple[float, float]:
    """The WGS-84 meridional (M) and prime-vertical (N) radii of curvature at a latitude, in metres."""
    e2 = WGS84_F * (2.0 - WGS84_F)
    s = math.sin(math.radians(lat_deg))
    w = math.sqrt(1.0 - e2 * s * s)
    return WGS84_A * (1.0 - e2) / w ** 3, WGS84_A / w


class LocalFrame:
    """x east, y north, z up at a geodetic origin: the same linear map both ways, so a round trip is exact."""

    def __init__(self, lat: float, lon: float, alt: float):
        self.lat, self.lon, self.alt = float(lat), float(lon), float(alt)
        m, n = radii(self.lat)
        self.m_per_deg_lat = math.radians(1.0) * m
        self.m_per_deg_lon = math.radians(1.0) * n * math.cos(math.radians(self.lat))

    def to_geodetic(self, p: np.ndarray) -> tuple[float, float, float]:
        return (self.lat + float(p[1]) / self.m_per_deg_lat, self.lon + float(p[0]) / self.m_per_deg_lon,
                self.alt + float(p[2]))

    def to_local(self, lat: float, lon: float, alt: float) -> np.ndarray:
        return np.array([(lon - self.lon) * self.m_per_deg_lon, (lat - self.lat) * self.m_per_deg_lat,
                         alt - self.alt])


@contextlib.contextmanager
def _quiet() -> Iterator[None]:
    """JSBSim writes its banner and trim reports to the process's stdout (C++ std::cout): sent to /dev/null here,
    so that a run's output is hpfvva's own."""
    sys.stdout.flush()
    saved = os.dup(1)
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 1)
        yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)
        os.close(null)


def _fdm(aircraft: str, dt: float | None = None) -> Any:
    with _quiet():
        return _load(aircraft, dt)


def _load(aircraft: str, dt: float | None) -> Any:
    import jsbsim

    root = None
    path = Path(aircraft)
    if path.is_dir():  # an aircraft folder: its parent is the aircraft path JSBSim searches
        fdm = jsbsim.FGFDMExec(None)
        fdm.set_debug_level(0)
        fdm.set_aircraft_path(str(path.parent))
        name = path.name
    else:
        fdm = jsbsim.FGFDMExec(root)
        fdm.set_debug_level(0)
        name = aircraft
    if not fdm.load_model(name):
        raise ValueError(f"JSBSim could not load the aircraft {aircraft!r}")
    if dt is not None:
        fdm.set_dt(dt)
    return fdm


def trimmed(aircraft: str, airspeed: float, lat: float, lon: float, alt: float, heading_deg: float,
            dt: float | None = None) -> Any | None:
    """A JSBSim instance trimmed in straight and level flight in still air at the true airspeed (m/s), or None
    where JSBSim's trim does not converge (below the stall speed, or beyond the engine). (JSBSim's initial
    conditions and trim reset its atmosphere's wind: the plant switches the wind on after them.)"""
    fdm = _fdm(aircraft, dt)
    fdm["ic/lat-geod-deg"], fdm["ic/long-gc-deg"], fdm["ic/h-sl-ft"] = lat, lon, alt / FT
    fdm["ic/vt-fps"], fdm["ic/psi-true-deg"], fdm["ic/gamma-deg"] = airspeed / FT, heading_deg, 0.0
    with _quiet():
        fdm.run_ic()
        fdm["propulsion/set-running"] = -1
        try:
            fdm["simulation/do_simple_trim"] = 1
        except Exception:  # JSBSim raises TrimFailureException (a RuntimeError subclass in 1.3)
            return None
    ok = abs(fdm["velocities/vt-fps"] * FT - airspeed) < 0.5 and abs(fdm["accelerations/Nz"] - 1.0) < 0.05
    return fdm if ok and 0.0 < fdm["fcs/throttle-cmd-norm"] < 1.0 else None


# ---- identification: the trim sweep ---------------------------------------------------------------------------


def identify(aircraft: str, altitude: float = 300.0, speeds: np.ndarray | None = None) -> dict[str, Any]:
    """The trim sweep (tools/jsbsim_trim_sweep.py ships its result): straight and level flight trimmed by JSBSim at
    each airspeed, 1 m/s apart from 15 to 90 m/s at `altitude` m above sea level; the trimmable range, and at each
    speed the throttle, angle of attack, drag, lift and thrust. The stall speed is the lowest trimmed speed."""
    speeds = np.arange(15.0, 90.5, 1.0) if speeds is None else np.asarray(speeds, dtype=float)
    rows, mass = [], None
    for v in speeds:
        fdm = trimmed(aircraft, float(v), 0.0, 0.0, altitude, 90.0)
        if fdm is None:
            continue
        mass = fdm["inertia/mass-slugs"] * SLUG
        rows.append({"v": float(v), "throttle": float(fdm["fcs/throttle-cmd-norm"]),
                     "alpha": float(fdm["aero/alpha-rad"]), "drag": float(fdm["forces/fwx-aero-lbs"] * LBF),
                     "lift": float(fdm["forces/fwz-aero-lbs"] * LBF),
                     "thrust": float(fdm["propulsion/engine/thrust-lbs"] * LBF)})
    if len(rows) < 3:
        raise ValueError(f"the trim sweep of {aircraft!r} found fewer than 3 trimmable speeds")
    return {"aircraft": aircraft, "altitude": altitude, "mass": mass, "stall_speed": rows[0]["v"],
            "max_speed": rows[-1]["v"], "rows": rows}


@functools.lru_cache(maxsize=16)
def identified(aircraft: str) -> dict[str, Any]:
    """The shipped trim sweep of a named aircraft (python/hpfvva/data/jsbsim/<name>.json), or a fresh one (an
    aircraft folder, or a name without a table), swept once per process. Not to be changed by the caller."""
    res = resources.files("hpfvva") / "data" / "jsbsim" / f"{aircraft}.json"
    if not Path(aircraft).is_dir() and res.is_file():
        return json.loads(res.read_text())
    return identify(aircraft)


def isa_density(altitude: float) -> float:
    """kg/m^3: the ISA troposphere's density at a geopotential altitude (m)."""
    return 1.225 * (1.0 - 2.25577e-5 * altitude) ** 4.25588


def default_params(table: dict[str, Any], speed: float, margin: float = 1.2,
                   model: str = "fixed_wing") -> dict[str, float]:
    """[vehicle] params an aircraft gives (contract v3): its mass, v_min = the stall speed times `margin`, and the
    loiter radius of a 30 degree banked turn at the field's speed. For fixed_wing_aero also eq. (7)-(8)'s drag and
    lift areas C_D, C_L (force over dynamic pressure, the wing area folded in) at the field's speed in level flight,
    with rho the ISA density at the sweep's altitude."""
    out = {"mass": float(table["mass"]), "g": G, "v_min": margin * float(table["stall_speed"]),
           "loiter_radius": speed * speed / (G * math.tan(math.radians(30.0)))}
    if model == "fixed_wing_aero":
        rho = isa_density(float(table["altitude"]))
        q = 0.5 * rho * speed * speed
        out.update(rho=rho, C_D=trim_drag(table, speed) / q, C_L=trim_lift(table, speed) / q)
    return out


def level_controls(model: Any, lam: np.ndarray) -> np.ndarray:
    """The controls that hold lambda = (v, 0, psi) of a fixed-wing model (eq. (6) or (6)-(8)) in straight and level
    flight, F(lambda, u) = 0 with the bank at 0: Newton's method on the model's own F and J_u (least squares over the
    first two controls)."""
    lam = np.array([float(lam[0]), 0.0, float(lam[2])])
    u = np.array([1.0, 1.0, 0.0])
    for _ in range(50):
        f = np.asarray(model.local_dynamics(lam, u), dtype=float)
        if np.max(np.abs(f)) < 1e-12:
            break
        j = np.asarray(model.actuation_jacobian(lam, u), dtype=float)[:, :2]
        u[:2] -= np.linalg.lstsq(j, f, rcond=None)[0]
    if model.name == "fixed_wing_aero" and u[0] < 0:  # (T, epsilon) and (-T, epsilon + pi) give the same force
        u[0], u[1] = -u[0], math.remainder(u[1] + math.pi, 2 * math.pi)
    return u


def aircraft_known(aircraft: str, base: Path | None = None) -> str | None:
    """None if JSBSim can load `aircraft` (a name its package ships, or a folder holding <folder name>.xml);
    otherwise why not, in one line."""
    import difflib

    import jsbsim

    path = Path(aircraft) if Path(aircraft).is_absolute() or base is None else base / aircraft
    if "/" in aircraft or aircraft.startswith("."):
        if not path.is_dir():
            return f"{aircraft!r} is not a folder"
        if not (path / f"{path.name}.xml").is_file():
            return f"the folder {aircraft!r} holds no {path.name}.xml (JSBSim's aircraft layout)"
        return None
    shipped = sorted(d.name for d in (Path(jsbsim.get_default_root_dir()) / "aircraft").iterdir() if d.is_dir())
    if aircraft in shipped:
        return None
    close = difflib.get_close_matches(aircraft, shipped, n=3)
    return (f"{aircraft!r} is not an aircraft the jsbsim package ships" +
            (f" (did you mean {', '.join(close)}?)" if close else ""))


def trim_throttle(table: dict[str, Any], v: float) -> float:
    rows = table["rows"]
    return float(np.interp(v, [r["v"] for r in rows], [r["throttle"] for r in rows]))


def trim_drag(table: dict[str, Any], v: float) -> float:
    rows = table["rows"]
    return float(np.interp(v, [r["v"] for r in rows], [r["drag"] for r in rows]))


def trim_lift(table: dict[str, Any], v: float) -> float:
    rows = table["rows"]
    return float(np.interp(v, [r["v"] for r in rows], [r["lift"] for r in rows]))


# ---- the plant -----------------------------------------------------------------------------------------------


class JSBSimPlant:
    """One JSBSim aircraft behind the inner loops; an hpfvva.plants.ExternalPlant (measure, step, actual).

    model: "fixed_wing" (u = F_T, F_N, sigma) or "fixed_wing_aero" (u = T, epsilon, sigma, with its params C_D,
    C_L, rho for eq. (7)-(8)); lam0 = (v, gamma, psi) at the start (gamma must be 0: the start is JSBSim's level
    trim); wind(p, t) -> the air's velocity (world frame) or None."""

    def __init__(self, aircraft: str, frame: LocalFrame, position: np.ndarray, lam0: np.ndarray, rate: float,
                 model: str = "fixed_wing", params: dict[str, float] | None = None, wind: Any = None,
                 gains: InnerLoopGains | None = None, table: dict[str, Any] | None = None):
        self.aircraft, self.frame, self.model = aircraft, frame, model
        self.params = dict(params or {})
        self.wind = wind
        self.gains = gains or InnerLoopGains()
        self.table = table or identified(aircraft)
        steps = max(1, math.ceil(120.0 / rate - 1e-9))  # JSBSim at 120 Hz or faster, a whole number per command
        self.jsb_dt = 1.0 / (rate * steps)
        v0, gamma0, psi0 = (float(x) for x in lam0)
        if abs(gamma0) > 1e-9:
            raise ValueError("a JSBSim start is JSBSim's trimmed level flight: [vehicle] state gamma must be 0")
        lat, lon, alt = frame.to_geodetic(np.asarray(position, dtype=float))
        # trimmed in still air; the wind of [wind] is on from the first step (docs/plants.md, "The start")
        self.fdm = trimmed(aircraft, v0, lat, lon, alt, 90.0 - math.degrees(psi0), self.jsb_dt)
        if self.fdm is None:
            raise ValueError(f"JSBSim's {aircraft} does not trim in level flight at {v0:g} m/s "
                             f"(trimmable {self.table['stall_speed']:g} to {self.table['max_speed']:g} m/s)")
        self.mass = float(self.fdm["inertia/mass-slugs"] * SLUG)
        self.t = 0.0
        self._int_phi = self._int_n = 0.0
        self._int_a = 0.0
        self._v_last: float | None = None
        self._a_meas = 0.0
        self.saturated_seconds = 0.0  # time any surface or the throttle was at its limit
        self.bank_range = [0.0, 0.0]
        self.load_range = [1.0, 1.0]
        self._set_wind()

    # -- frames
    def _wind_enu(self) -> np.ndarray:
        if self.wind is None:
            return np.zeros(3)
        return np.asarray(self.wind(self.position(), self.t), dtype=float)

    def _set_wind(self) -> None:
        w = self._wind_enu()
        self.fdm["atmosphere/wind-north-fps"] = w[1] / FT
        self.fdm["atmosphere/wind-east-fps"] = w[0] / FT
        self.fdm["atmosphere/wind-down-fps"] = -w[2] / FT

    def position(self) -> np.ndarray:
        f = self.fdm
        return self.frame.to_local(f["position/lat-geod-deg"], f["position/long-gc-deg"], f["position/h-sl-meters"])

    def ground_velocity(self) -> np.ndarray:
        f = self.fdm
        return np.array([f["velocities/v-east-fps"], f["velocities/v-north-fps"], -f["velocities/v-down-fps"]]) * FT

    def measure(self) -> tuple[np.ndarray, np.ndarray]:
        air = self.ground_velocity() - self._wind_enu()
        v = float(np.linalg.norm(air))
        gamma = math.asin(max(-1.0, min(1.0, air[2] / v))) if v > 0 else 0.0
        psi = math.atan2(air[1], air[0])
        return self.position(), np.array([v, gamma, psi])

    def actual(self) -> dict[str, float]:
        f = self.fdm
        return {"bank": -math.radians(f["attitude/phi-deg"]), "load_factor": float(f["accelerations/Nz"]),
                "throttle": float(f["fcs/throttle-pos-norm"]), "aileron": float(f["fcs/aileron-cmd-norm"]),
                "elevator": float(f["fcs/elevator-cmd-norm"]), "rudder": float(f["fcs/rudder-cmd-norm"])}

    # -- the commands eq. (6) asks for, in the inner loops' terms
    def targets(self, u: np.ndarray, v: float, gamma: float) -> tuple[float, float, float]:
        """(along-track acceleration, load factor, bank in the aircraft's sense) asked for by u."""
        m = float(self.params.get("mass", self.mass))
        if self.model == "fixed_wing_aero":
            q = 0.5 * float(self.params.get("rho", 1.0)) * v * v
            ft = u[0] * math.cos(u[1]) - float(self.params.get("C_D", 0.02)) * q
            fn = u[0] * math.sin(u[1]) + float(self.params.get("C_L", 0.1)) * q
        else:
            ft, fn = float(u[0]), float(u[1])
        g = float(self.params.get("g", G))
        return ft / m - g * math.sin(gamma), fn / (m * g), -float(u[2])

    def step(self, u: np.ndarray, dt: float) -> None:
        u = np.asarray(u, dtype=float)
        n = max(1, round(dt / self.jsb_dt))
        k, f = self.gains, self.fdm
        for _ in range(n):
            _, lam = self.measure()
            v, gamma = float(lam[0]), float(lam[1])
            a_c, n_c, phi_c = self.targets(u, v, gamma)
            if self._v_last is not None:
                raw = (v - self._v_last) / self.jsb_dt
                self._a_meas += (raw - self._a_meas) * self.jsb_dt / (k.accel_filter + self.jsb_dt)
            self._v_last = v
            phi = math.radians(f["attitude/phi-deg"])
            p, q, r = f["velocities/p-rad_sec"], f["velocities/q-rad_sec"], f["velocities/r-rad_sec"]
            e_phi = phi_c - phi
            e_n = n_c - f["accelerations/Nz"]
            e_a = a_c - self._a_meas
            aileron = k.k_phi * e_phi - k.k_p * p + k.k_i_phi * self._int_phi
            r_c = G * math.tan(phi) / max(v, 1.0) * math.cos(math.radians(f["attitude/theta-deg"]))
            rudder = -k.k_beta * f["aero/beta-rad"] - k.k_r * (r - r_c)
            elevator = -(k.k_n * e_n + k.k_i_n * self._int_n) + k.k_q * q
            throttle = trim_throttle(self.table, v) + k.k_a * e_a + k.k_i_a * self._int_a
            cmds = {"fcs/aileron-cmd-norm": (aileron, -1.0, 1.0), "fcs/rudder-cmd-norm": (rudder, -1.0, 1.0),
                    "fcs/elevator-cmd-norm": (elevator, -1.0, 1.0), "fcs/throttle-cmd-norm": (throttle, 0.0, 1.0)}
            at_limit = False
            for name, (value, lo, hi) in cmds.items():
                clipped = min(hi, max(lo, value))
                at_limit = at_limit or clipped != value
                f[name] = clipped
            # the integrators stop while their own command is at its limit (anti-windup)
            if -1.0 < aileron < 1.0:
                self._int_phi += e_phi * self.jsb_dt
            if -1.0 < elevator < 1.0:
                self._int_n += e_n * self.jsb_dt
            if 0.0 < throttle < 1.0:
                self._int_a += e_a * self.jsb_dt
            if at_limit:
                self.saturated_seconds += self.jsb_dt
            self._set_wind()
            if not f.run():
                raise RuntimeError(f"JSBSim stopped at t = {self.t:g} s")
            self.t += self.jsb_dt
            bank = -math.radians(f["attitude/phi-deg"])
            self.bank_range = [min(self.bank_range[0], bank), max(self.bank_range[1], bank)]
            nz = float(f["accelerations/Nz"])
            self.load_range = [min(self.load_range[0], nz), max(self.load_range[1], nz)]

    def summary(self) -> dict[str, Any]:
        return {"aircraft": self.aircraft, "max_bank": max(abs(self.bank_range[0]), abs(self.bank_range[1])),
                "load_factor_range": list(self.load_range), "seconds_at_surface_limit": self.saturated_seconds}


def gains_dict(g: InnerLoopGains) -> dict[str, float]:
    return asdict(g)
