"""Several vehicles (paper figs. 21-24): each with its own model, field and controller; a vehicle that
avoids the others treats each as a moving sphere of its radius, its harmonic field replanned at its
`replan_rate` by a Replanner that keeps the factorization's symbolic analysis."""

from __future__ import annotations

import itertools
import math
import os
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np

from . import _core
from .outputs import write_csv, write_json
from .planning import planner_settings
from .scenario import Scenario
from .simulation import Run, RunResult, _summary, classify, setup_vehicle, simulation_settings, write_figures, write_run

_STATUS_ORDER = ("failed", "collided", "trapped", "stalled", "timeout", "converged")


class MultiResult(RunResult):
    def __init__(self, scenario: Scenario, runs: list[Run], separation: np.ndarray, pairs: list[tuple[str, str]],
                 replanning: dict[str, Any]):
        super().__init__(scenario, runs)
        self.separation = separation  # rows x pairs, on the common output times
        self.pairs = pairs
        self.replanning = replanning

    @property
    def t(self) -> np.ndarray:
        return max((r.t for r in self.runs), key=len)

    def summary(self) -> dict[str, Any]:
        per = {r.setup.vehicle.name: r.summary() for r in self.runs}
        statuses = [s["status"] for s in per.values()]
        overall = "converged" if all(s == "converged" for s in statuses) else min(
            (s for s in statuses if s != "converged"), key=_STATUS_ORDER.index)
        mins = {f"{a}-{b}": float(self.separation[:, k].min()) for k, (a, b) in enumerate(self.pairs)}
        clear = [s["min_clearance"] for s in per.values() if s["min_clearance"] is not None]
        controls = {f"{name}.{c}": v for name, s in per.items() for c, v in s["max_abs_control"].items()}
        return {
            "name": self.scenario.name,
            "status": overall,
            "message": "; ".join(f"{n}: {s['status']}" + (f" ({s['message']})" if s["message"] else "")
                                 for n, s in per.items() if s["status"] != "converged") or None,
            "final_distance": max(s["final_distance"] for s in per.values()),
            "min_clearance": min(clear) if clear else None,
            "max_abs_control": controls,
            "t_final": max(s["t_final"] for s in per.values()),
            "min_separation": min(mins.values()),
            "separation": mins,
            "replanning": self.replanning,
            "integrator": {"steps": sum(s["integrator"]["steps"] for s in per.values()),
                           "rhs_evals": sum(s["integrator"]["rhs_evals"] for s in per.values()),
                           "wall_seconds": sum(s["integrator"]["wall_seconds"] for s in per.values())},
            "field": {name: s["field"] for name, s in per.items()},
            "vehicles": per,
        }

    def write(self, out: str | os.PathLike, plots: bool = True) -> Path:
        out = Path(out)
        for r in self.runs:
            if not np.all(np.isfinite(r.table())):
                raise RuntimeError(f"{self.scenario.path}: the run produced a non-finite value; nothing was written")
        figs = []
        if plots:
            from .plotting import multi_figures

            figs = multi_figures(self)
        for r in self.runs:
            write_run(r, out, name_suffix=f"-{r.setup.vehicle.name}")
        header = ["t"] + [f"d_{a}_{b}" for a, b in self.pairs]
        write_csv(out / "separation.csv", header, np.column_stack([self.t, self.separation]))
        write_figures(out, figs)
        write_json(out / "summary.json", self.summary())
        return out


def run_multi(sc: Scenario, obstacles: list) -> MultiResult:
    sim = sc.simulation
    setups = [setup_vehicle(sc, v) for v in sc.vehicles]
    dims = sc.world.dims if sc.world is not None else 3
    replanners: dict[int, Any] = {}
    for i, s in enumerate(setups):
        v = s.vehicle
        if v.avoid:
            if s.plan is None or v.field.type != "harmonic":
                raise sc.error(v.table, "avoid", "a vehicle that avoids the others needs a harmonic field (replanned "
                                                 "around them)")
            replanners[i] = _core.Replanner(planner_settings(sc, i))
    dt = min(sim.output_dt, sim.t_end)
    seg_steps = max(1, min(round(1.0 / (setups[i].vehicle.replan_rate * dt)) for i in replanners)) if replanners \
        else max(1, round(sim.t_end / dt))
    seg = seg_steps * dt
    n_veh = len(setups)
    state = [(s.vehicle.position.copy(), s.lam0.copy(), s.u0.copy()) for s in setups]
    refs = [s.reference for s in setups]
    acc = [SimpleNamespace(t=[], rows=[], e_lambda=[], e_p=[], distance=[], end="completed", message="", steps=0,
                           rhs_evals=0, jac_evals=0, jac_rhs_evals=0, error_test_fails=0, nonlinear_iterations=0,
                           wall_seconds=0.0, max_abs_q=0.0, max_abs_q_bounded=0.0, barrier_events=0,
                           barrier_gain=0.0, barrier_condition_held=True, min_clearance=math.inf) for _ in setups]
    alive = [True] * n_veh
    next_replan = {i: 0.0 for i in replanners}
    t = 0.0
    segment = 0
    while t < sim.t_end - 1e-9 * sim.t_end:
        h = min(seg, sim.t_end - t)
        positions = [st[0] for st in state]
        for i, rp in replanners.items():
            if alive[i] and t >= next_replan[i] - 1e-9:
                others = [j for j in range(n_veh) if j != i]
                centers = [_pad(positions[j], dims) for j in others]
                radii = [setups[j].vehicle.radius for j in others]
                field = rp.replan(centers, radii)
                spec = setups[i].vehicle.field
                goal = np.zeros(3)
                goal[: len(spec.goal)] = spec.goal
                altitude = spec.altitude if spec.altitude is not None else float(setups[i].vehicle.position[2])
                refs[i] = _core.HarmonicReference(field, goal, setups[i].plan.result.goal_radius, spec.speed,
                                                  spec.slow_radius, altitude, spec.altitude_gain)
                next_replan[i] += 1.0 / setups[i].vehicle.replan_rate
        for i, s in enumerate(setups):
            if not alive[i]:
                continue
            ss = simulation_settings(sc, list(s.model.control_names))
            ss.t_end = h
            ss.output_dt = dt
            if sim.noise:
                ss.noise_seed = (int(sim.noise["seed"]) + 1_000_003 * segment + 7919 * i) & (2**64 - 1)
            r = _core.simulate(s.model, refs[i], obstacles, state[i][0], state[i][1], state[i][2], s.controller, ss)
            a = acc[i]
            rows = np.asarray(r.rows)
            skip = 0 if not a.t else 1
            a.t += [t + x for x in list(r.t)[skip:]]
            a.rows += list(rows[skip:])
            a.e_lambda += list(r.e_lambda)[skip:]
            a.e_p += list(r.e_p)[skip:]
            a.distance += list(r.distance)[skip:]
            for key in ("steps", "rhs_evals", "jac_evals", "jac_rhs_evals", "error_test_fails",
                        "nonlinear_iterations", "barrier_events"):
                setattr(a, key, getattr(a, key) + getattr(r, key))
            a.wall_seconds += r.wall_seconds
            a.max_abs_q = max(a.max_abs_q, r.max_abs_q)
            a.max_abs_q_bounded = max(a.max_abs_q_bounded, r.max_abs_q_bounded)
            a.min_clearance = min(a.min_clearance, r.min_clearance)
            n, m = len(s.model.state_names), len(s.model.control_names)
            last = rows[-1]
            state[i] = (last[:3].copy(), last[3 : 3 + n].copy(), last[3 + n : 3 + n + m].copy())
            if r.end != "completed":
                alive[i] = False
                a.end, a.message = r.end, r.message
        t += h
        segment += 1
    runs = []
    for s, a in zip(setups, acc, strict=True):
        a.rows = np.asarray(a.rows)
        a.t_final = a.t[-1]
        if s.controller.barrier_gain > 0:
            a.barrier_gain = s.controller.barrier_gain
        else:
            a.barrier_gain = 1.05 * a.max_abs_q_bounded
        a.barrier_condition_held = a.barrier_gain >= a.max_abs_q_bounded
        status, message = classify(a, refs[setups.index(s)], s.model, sim.goal_tolerance, sim.t_end)
        run = Run(sc, s, a, status, message)
        run.summary_fields = _summary(run, obstacles)
        runs.append(run)
    # Separation on the common output times (a vehicle whose run ended stays where it ended).
    n_rows = max(len(r.t) for r in runs)
    pos = []
    for r in runs:
        p = r.rows[:, :3]
        if len(p) < n_rows:
            p = np.vstack([p, np.repeat(p[-1:], n_rows - len(p), axis=0)])
        pos.append(p[:, :dims] if dims == 2 else p)
    pairs = list(itertools.combinations(range(n_veh), 2))
    separation = np.column_stack([np.linalg.norm(pos[a] - pos[b], axis=1) for a, b in pairs]) if pairs \
        else np.zeros((n_rows, 0))
    names = [s.vehicle.name for s in setups]
    replanning = {names[i]: {"rate": setups[i].vehicle.replan_rate, "replans": rp.replans,
                             "symbolic_analyses": rp.analyses, "seconds": rp.seconds,
                             "last_flat_cells": rp.last_flat_cells} for i, rp in replanners.items()}
    return MultiResult(sc, runs, separation, [(names[a], names[b]) for a, b in pairs], replanning)


def _pad(p: np.ndarray, dims: int) -> list[float]:
    out = [0.0, 0.0, 0.0]
    out[:dims] = [float(x) for x in p[:dims]]
    return out
