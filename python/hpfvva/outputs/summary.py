"""summary.json of a plan and of a run (contract v1): plain dicts from the results' plain data. Nothing here
calls the core or the translation stage: what they computed is in the results (simulation.Run, planning.Plan)."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..planning import NodeKind


def _min_finite(a: np.ndarray) -> float | None:
    a = a[np.isfinite(a)]
    return float(a.min()) if a.size else None


def peak_memory_mib() -> float:
    """The process's peak resident memory so far (getrusage: ru_maxrss, KiB on Linux), in MiB."""
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _route_keys(p: Any, reached: bool) -> dict[str, Any]:
    """route_geometric: the route is the geometric one (at least the margin from every obstacle as given);
    route_clearance: its least distance from an obstacle as given (2-D; None in 3-D); route_note: why it is the
    grid's shortening instead."""
    if not reached:
        return {"route_geometric": None, "route_clearance": None}
    rr = p.route_report
    clear = rr.clearance if rr.clearance is not None and np.isfinite(rr.clearance) else None
    return {"route_geometric": rr.exact, "route_clearance": clear, **({} if rr.exact else {"route_note": rr.why})}


def plan_summary(p: Any) -> dict[str, Any]:
    r = p.result
    world = p.scenario.world
    spec = p.field.spec
    final = p.path[-1]
    has_obstacles = bool(world.obstacles) or bool(p.forbidden)
    d = r.directional
    nk = r.nodes
    return {
        "name": p.scenario.title,
        "status": r.status,
        "message": r.message or None,
        "path_status": r.path.status,
        "path_length": r.path.length,
        "route_length": p.route_length if r.status == "reached" else None,
        **_route_keys(p, r.status == "reached"),
        "final_distance": float(np.linalg.norm(final - spec.goal)),
        "min_clearance": r.path.min_clearance if has_obstacles else None,
        "min_boundary_clearance": r.path.min_boundary_clearance,
        "cells": nk.cells,
        "free_cells": nk.free_cells,
        "reachable_cells": nk.reachable_cells,
        "goal_cells": nk.goal_cells,
        "flat_cells": nk.flat_cells,
        "solve_seconds": r.timings.solve,
        "formulation": p.settings.formulation.name,
        "grid": {"dims": world.dims, "shape": list(p.field.kind.shape), "spacing": world.resolution,
                 "boundary": "open" if p.settings.open_boundary else "obstacle", "margin": r.margin},
        "start": p.path[0].tolist(),
        "goal": spec.goal.tolist(),
        "goal_radius": r.goal_radius,
        "solver": {"method": r.solver.method,
                   "iterations": r.solver.iterations if r.solver.method == "multigrid" else None,
                   "relative_residual": r.solver.relative_residual if r.solver.method == "multigrid" else None,
                   "tolerance": p.settings.tolerance if r.solver.method == "multigrid" else None,
                   "ranks": r.solver.ranks, "classification_ranks": r.solver.classification_ranks,
                   "peak_memory_mib": peak_memory_mib(),
                   "unknowns": nk.unknowns, "factor_nonzeros": r.solver.factor_nonzeros,
                   "ordering": r.solver.ordering, "levels": r.solver.levels, "deep_unknowns": r.solver.deep_unknowns,
                   "deep_multigrid_levels": r.solver.deep_multigrid_levels,
                   "certified": r.solver.certified if r.solver.method == "multigrid" else None,
                   "certificate_iterations":
                       r.solver.certificate_iterations if r.solver.method == "multigrid" else None,
                   "min_log_attraction": _min_finite(p.field.log_attraction[p.field.kind == NodeKind.free])},
        "directional": None if d.status == "none" else {
            "status": d.status, "iterations": d.iterations, "region_nodes": d.nodes,
            "backward_nodes": d.backward, "changed_nodes": d.changed, "cycle_period": d.period or None,
            "final_change": d.change,
            "changed_box": None if d.status == "settled" or not d.changed else
            [list(d.changed_lower)[: p.field.dims], list(d.changed_upper)[: p.field.dims]],
            "sigma_forward": p.settings.sigma_forward,
            "sigma_backward": p.settings.sigma_backward},
        "drift": None if spec.type != "drift" else {
            "drift_gain": p.settings.drift_gain, "status": r.drift.status, "iterations": r.drift.iterations,
            "final_change": r.drift.change, "sigma_min": r.drift.sigma_min, "sigma_max": r.drift.sigma_max},
        "weighted": None if spec.type != "weighted" else {
            "start_radius": r.start_radius,
            "default_fitness": spec.default_fitness,
            "excluded_cells": int(np.sum(p.field.kind == NodeKind.excluded)),
            "fitness_image": spec.fitness_image is not None,
            "fitness_regions": len(spec.fitness_regions)},
        "timings": {"assemble": r.timings.assemble, "factor": r.timings.factor, "triangular": r.timings.triangular,
                    "path": r.timings.path},
        "integrator": {"method": "ARKODE ERK Dormand-Prince 5(4)", "steps": r.path.steps,
                       "rhs_evals": r.path.rhs_evals, "points": int(p.path.shape[0])},
        "warnings": list(p.warnings),
    }


def heading_lag(run: Any) -> np.ndarray:
    """Per row, the angle in degrees between the vehicle's velocity G(lambda) and the reference it receives
    (NaN where either vanishes)."""
    g = run.velocity
    pr = run.reference_velocity
    norm = np.linalg.norm(g, axis=1) * np.linalg.norm(pr, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        cos = np.where(norm > 0, np.sum(g * pr, axis=1) / np.where(norm > 0, norm, 1.0), np.nan)
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def tracking(run: Any) -> dict[str, Any]:
    """How closely the vehicle followed its field over the run: E_lambda of eq. (20) and the heading lag (the
    angle between G and the reference), over the whole run and over its second half (the steady part)."""
    e_lam = np.asarray(run.result.e_lambda)
    lag = heading_lag(run)
    t = run.t
    late = t >= t[0] + 0.5 * (t[-1] - t[0])

    def stat(f: Any, x: np.ndarray) -> float | None:
        x = x[np.isfinite(x)]
        return float(f(x)) if x.size else None

    loiter = run.setup.reference.kind.startswith("loiter")
    return {"E_lambda_max": stat(np.max, e_lam), "E_lambda_mean_second_half": stat(np.mean, e_lam[late]),
            "lag_deg_max": stat(np.max, lag), "lag_deg_mean_second_half": stat(np.mean, lag[late]),
            "lag_deg_final": stat(lambda x: x[-1], lag[-1:]),
            "stall_speed": float(run.setup.model.stall_speed) or None,
            "loiter_radius": float(run.setup.reference.radius) if loiter else None,
            "loiter_feed_forward": bool(run.setup.reference.feed_forward) if loiter else None}


def wind_summary(run: Any) -> dict[str, Any] | None:
    """The air the run flew in: the keys given, and what the vehicle met (from the trajectory's wind columns)."""
    w = run.scenario.wind
    if w is None:
        return None
    met = run.wind
    field = run.setup.simulation.wind
    speed = np.linalg.norm(met, axis=1)
    gust = met - run.known_wind_met if field.has_turbulence else None
    return {"mean": w.mean.tolist() if w.mean is not None else [0.0, 0.0, 0.0],
            "file": str(w.data and w._path) if w.data is not None else None,
            "turbulence": w.turbulence, "intensity": w.intensity,
            "length_scale": field.turbulence.length_scale if field.has_turbulence else None,
            "seed": int(field.turbulence.seed) if field.has_turbulence else None,
            "sample_period": field.sample_period if field.has_turbulence else None,
            "max_known_speed": float(field.max_known_speed()),
            "speed_met_max": float(speed.max()), "speed_met_mean": float(speed.mean()),
            "gust_rms": [float(x) for x in np.sqrt(np.mean(gust ** 2, axis=0))] if gust is not None else None}


def integrator_method(run: Any) -> str:
    """How the run was integrated: CVODE on the controller and its own model, or a plant stepped from outside."""
    plant = run.scenario.plant
    if plant.type == "rotorpy":
        return (f"RotorPy {plant.vehicle} stepped by its own scipy solve_ivp each command period; the controller's u "
                f"by forward Euler at {plant.rate:g} Hz (steps: commands sent)")
    if plant.type == "jsbsim":
        return (f"JSBSim {plant.aircraft} at its own fixed step (120 Hz or the next multiple of the rate) behind "
                f"hpfvva's inner loops; the controller's u by forward Euler at {plant.rate:g} Hz (steps: commands "
                f"sent)")
    if plant.attitude_time_constant > 0 or plant.motor_time_constant > 0:
        return (f"the multirotor model with lags stepped by scipy DOP853 each command period; the controller's u by "
                f"forward Euler at {plant.rate:g} Hz (steps: commands sent)")
    return "CVODE BDF, Newton, dense direct solver"


def plant_summary(run: Any) -> dict[str, Any]:
    """Contract v3, summary.json `plant`: type, rate (null for the model plant), the time any control was at a bound
    of the barrier (the thrust range, the tilt cone, the box of [controller]) and, for a multirotor, the largest
    commanded and actual tilt (the model plant's actual attitude is its command)."""
    plant = run.scenario.plant
    stepped = plant.type != "model" or plant.attitude_time_constant > 0 or plant.motor_time_constant > 0
    out: dict[str, Any] = {"type": plant.type, "rate": float(plant.rate) if stepped else None}
    u, t = np.asarray(run.control), np.asarray(run.t)
    c = run.setup.controller
    lo, hi = np.asarray(c.u_min, dtype=float), np.asarray(c.u_max, dtype=float)
    tol = 1e-9 * (1.0 + np.abs(u))
    at = np.any((np.isfinite(lo) & (u <= lo + tol)) | (np.isfinite(hi) & (u >= hi - tol)), axis=1)
    cone = run.setup.model.tilt_cone
    if cone is not None:
        r, p, tilt_max = cone
        tilt = _tilt(u[:, r], u[:, p])
        at |= tilt >= tilt_max - 1e-9
        out["max_tilt_cmd"] = float(tilt.max())
        actual = run.result.actual
        out["max_tilt"] = float(_tilt(actual["roll"], actual["pitch"]).max()) if "roll" in actual else \
            out["max_tilt_cmd"]
    out["seconds_at_bound"] = float(np.sum(np.diff(t)[at[:-1]])) if len(t) > 1 else 0.0
    actual = run.result.actual
    if plant.type == "jsbsim" and "bank" in actual:
        # contract v3: the aircraft, its largest bank and its load-factor range (JSBSim's, at the output rows), and
        # the time any surface command or the throttle was at its limit
        out["aircraft"] = plant.aircraft
        out["max_bank"] = float(np.max(np.abs(actual["bank"])))
        out["load_factor_range"] = [float(np.min(actual["load_factor"])), float(np.max(actual["load_factor"]))]
        limit = np.zeros(len(t), dtype=bool)
        for name in ("aileron", "elevator", "rudder"):
            limit |= np.abs(np.asarray(actual[name])) >= 1.0 - 1e-12
        thr = np.asarray(actual["throttle"])
        limit |= (thr <= 1e-12) | (thr >= 1.0 - 1e-12)
        out["seconds_at_surface_limit"] = float(np.sum(np.diff(t)[limit[:-1]])) if len(t) > 1 else 0.0
    return out


def _tilt(roll: np.ndarray, pitch: np.ndarray) -> np.ndarray:
    """The angle between body z and world z (Z-Y-X attitude)."""
    return np.arccos(np.clip(np.cos(np.asarray(roll)) * np.cos(np.asarray(pitch)), -1.0, 1.0))


def gain_rule(b: Any, setup: Any) -> str:
    """How K of eq. (17) was chosen, in words (contract v3)."""
    if not b.gain_given and b.gain == 0 and not b.condition_held:  # a sampled plant claims no K
        return ("none: a sampled controller holds a bound it reaches and releases it when Q points inward; eq. (45) "
                "is for the continuous barrier")
    if b.gain_given:
        return "given: [controller] barrier_gain, compared with the largest |Q| of a bounded control met in this run"
    margin = f"{b.gain / b.max_abs_q_bounded:.3g} x " if b.max_abs_q_bounded > 0 else ""
    return (f"chosen after the run: {margin}the largest |Q| of a bounded control met in this run (the barrier is "
            "integrated in its limit, hold and release at the bounds, which every K >= that |Q| gives)")


def run_summary(run: Any, has_obstacles: bool) -> dict[str, Any]:
    r = run.result
    loiter = run.setup.reference.kind.startswith("loiter")
    setup = run.setup
    m = setup.model
    u = run.control
    bounded = np.isfinite(setup.u_min) | np.isfinite(setup.u_max)
    spec = setup.vehicle.field
    field_info: dict[str, Any] = {"type": spec.type, "speed": spec.speed}
    if setup.plan is not None:
        ps = setup.plan.summary()
        field_info.update({key: ps[key] for key in ("status", "path_length", "cells", "free_cells", "flat_cells",
                                                    "solve_seconds", "formulation", "grid", "solver",
                                                    "directional", "drift")})
        field_info["plan_status"] = field_info.pop("status")
        field_info["kinematic_deviation"] = run.kinematic_deviation  # Proposition 3 (None when sensing)
    e_lam = np.asarray(r.e_lambda)
    e_p = np.asarray(r.e_p)
    c = setup.controller
    st = r.integrator
    out = {
        "name": run.scenario.title,
        "status": run.status,
        "message": run.message,
        # contract v3: to the goal point or the path for every model; a loiter's circle has its own key
        "final_distance": float(r.arrival_distance[-1]),
        "loiter_distance": float(r.distance[-1]) if loiter else None,
        "min_clearance": float(r.min_clearance) if has_obstacles else None,
        "max_abs_control": {name: float(np.max(np.abs(u[:, i]))) for i, name in enumerate(m.control_names)},
        "t_final": float(r.t_final),
        "arrival_time": run.arrival_time,
        "reverse_seconds": run.reverse_seconds,
        "control_effort": run.control_effort,
        "at_rest_short": run.at_rest_short,
        "final_position": run.position[-1].tolist(),
        "final_speed": float(np.linalg.norm(run.velocity[-1])),
        "model": m.name,
        "controller": {"k_u": c.k_u, "k_lambda": c.k_lambda, "feed_forward": bool(c.feed_forward),
                       "turn_speed": float(c.turn_speed),
                       "wind_compensation": bool(c.wind_compensation) if run.scenario.wind is not None else None},
        "wind": wind_summary(run),
        "sensing": run.sensing.summary() if run.sensing is not None else None,
        "warnings": list(run.warnings),
        "tracking": tracking(run),
        "barrier": None,
        "plant": plant_summary(run),
        "errors": {"E_lambda_initial": float(e_lam[0]), "E_lambda_final": float(e_lam[-1]),
                   "E_P_initial": float(e_p[0]), "E_P_final": float(e_p[-1])},
        "integrator": {"method": integrator_method(run), "steps": int(st.steps),
                       "rhs_evals": int(st.rhs_evals), "jac_evals": int(st.jac_evals),
                       "jac_rhs_evals": int(st.jac_rhs_evals), "error_test_fails": int(st.error_test_fails),
                       "nonlinear_iterations": int(st.nonlinear_iterations), "wall_seconds": float(st.wall_seconds),
                       "rtol": setup.simulation.rtol, "atol": setup.simulation.atol,
                       "jacobian": "exact" if setup.simulation.exact_jacobian else "difference"},
        "field": field_info,
        "solver": field_info.get("solver"),  # contract v2: the plan's solver at the top level too (null: no grid)
    }
    if bounded.any():
        b = r.barrier
        out["barrier"] = {
            "bounds": {name: [None if not np.isfinite(setup.u_min[i]) else float(setup.u_min[i]),
                              None if not np.isfinite(setup.u_max[i]) else float(setup.u_max[i])]
                       for i, name in enumerate(m.control_names) if bounded[i]},
            "barrier_gain": float(b.gain),
            "barrier_gain_chosen": not c.barrier_gain > 0,
            "max_abs_Q": float(b.max_abs_q_bounded),
            "eq45_condition_held": bool(b.condition_held),
            "events": int(b.events),
            "switches": int(b.switches),
            "held_inward_seconds": float(b.held_inward_seconds),
            "gain_rule": gain_rule(b, setup),
        }
    return out


def unconstrained_summary(free: Any) -> dict[str, Any]:
    """summary.json `unconstrained` ([simulation] compare_unconstrained): the outcome of the flight without the
    scenario's control bounds."""
    fu = np.asarray(free.control)
    return {"status": free.status, "final_distance": float(free.result.distance[-1]),
            "arrival_time": free.arrival_time,
            "max_abs_control": {name: float(np.max(np.abs(fu[:, i])))
                                for i, name in enumerate(free.setup.model.control_names)}}


# worst first (contract v3): failed, diverged, left_world, collided, then the v1 order
_STATUS_ORDER = ("failed", "diverged", "left_world", "collided", "trapped", "stalled", "timeout", "converged")


def fleet_summary(res: Any) -> dict[str, Any]:
    per = {r.setup.vehicle.name: r.summary() for r in res.runs}
    statuses = [s["status"] for s in per.values()]
    overall = "converged" if all(s == "converged" for s in statuses) else min(
        (s for s in statuses if s != "converged"), key=_STATUS_ORDER.index)
    mins = {f"{a}-{b}": float(res.separation[:, k].min()) for k, (a, b) in enumerate(res.pairs)}
    clear = [s["min_clearance"] for s in per.values() if s["min_clearance"] is not None]
    controls = {f"{name}.{c}": v for name, s in per.items() for c, v in s["max_abs_control"].items()}
    return {
        "name": res.scenario.title,
        "status": overall,
        "message": "; ".join(f"{n}: {s['status']}" + (f" ({s['message']})" if s["message"] else "")
                             for n, s in per.items() if s["status"] != "converged") or None,
        "final_distance": max(s["final_distance"] for s in per.values()),
        "min_clearance": min(clear) if clear else None,
        "max_abs_control": controls,
        "t_final": max(s["t_final"] for s in per.values()),
        "arrival_time": (max(s["arrival_time"] for s in per.values())
                         if all(s["arrival_time"] is not None for s in per.values()) else None),
        "control_effort": sum(s["control_effort"] for s in per.values()),
        "warnings": list(res.warnings),
        "min_separation": min(mins.values()),
        "separation": mins,
        "replanning": res.replanning,
        "sensing": ({n: s["sensing"] for n, s in per.items()} if res.scenario.sensing is not None else None),
        "integrator": {"steps": sum(s["integrator"]["steps"] for s in per.values()),
                       "rhs_evals": sum(s["integrator"]["rhs_evals"] for s in per.values()),
                       "wall_seconds": sum(s["integrator"]["wall_seconds"] for s in per.values())},
        "field": {name: s["field"] for name, s in per.items()},
        # the solver of the first vehicle planned on the grid (every vehicle's is under vehicles.<name>.solver)
        "solver": next((s["solver"] for s in per.values() if s["solver"] is not None), None),
        "vehicles": per,
    }
