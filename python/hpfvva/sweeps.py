"""Sweeps and Monte Carlo: one scenario flown over the cartesian product of varied keys and noise seeds.

Every distinct field is solved once, in the calling process, and shipped to the workers (a planning.ShippedPlan:
the core field pickles whole); a varied key that changes the field (a [world], [solver] or planner [field] key)
re-plans once per distinct field. The runs go to worker processes on this machine (concurrent.futures, forked
workers that inherit the scenario) or, with `client`, to a Dask cluster. Rows come back in the order of the
product, whatever the number of workers, and a run that raises, or whose worker dies, is a row with status
"failed" and the reason.
"""

from __future__ import annotations

import itertools
import json
import math
import os
import pickle
import re
import time
import uuid
from collections.abc import Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from . import planning, simulation, translate
from .errors import ScenarioError
from .scenario import PLANNER_FIELDS, Scenario

# [field] keys that shape only the reference velocity, not the potential: a sweep over them shares one field
REFERENCE_ONLY = {"speed", "slow_radius", "altitude", "altitude_gain"}
COLUMNS = ["status", "final_distance", "t_final", "arrival_time", "min_clearance", "max_abs_control", "wall_seconds"]


# ---- keys ------------------------------------------------------------------------------------------------------


def _bad_key(sc: Scenario, key: str, problem: str) -> ScenarioError:
    return ScenarioError(f"{sc.path}: --vary {key}: {problem}", sc.path, "", key)


def _resolve(sc: Scenario, key: str) -> tuple[Any, str, str | None]:
    """(table, attribute, entry) of a dotted key: the key sets table.attribute, or, when entry is not None, the
    entry `entry` of the name = number table table.attribute (state, control, u_min, u_max, noise.std)."""
    parts = key.split(".")
    if not all(parts):
        raise _bad_key(sc, key, "not a dotted key such as controller.k_u")
    obj: Any = sc
    walked: list[str] = []
    if parts[0] == "vehicles":
        if sc.vehicles is None:
            raise _bad_key(sc, key, "the scenario has no [[vehicles]]")
        if len(parts) < 3:
            raise _bad_key(sc, key, "name a vehicle and a key: vehicles.NAME.controller.k_u")
        match = [v for v in sc.vehicles if v.name == parts[1]]
        if not match:
            raise _bad_key(sc, key, f"no vehicle {parts[1]!r} (vehicles: {', '.join(v.name for v in sc.vehicles)})")
        obj, walked, parts = match[0], parts[:2], parts[2:]
    elif sc.vehicles is not None and parts[0] in ("vehicle", "field", "controller"):
        raise _bad_key(sc, key, "the scenario has [[vehicles]]: use vehicles.NAME." + key)
    for i, part in enumerate(parts):
        if part not in getattr(type(obj), "model_fields", {}):
            raise _bad_key(sc, key, f"unknown key {'.'.join(walked + [part])!r}")
        if i == len(parts) - 1:
            return obj, part, None
        nxt = getattr(obj, part)
        if nxt is None and part == "controller" and sc.vehicles is None:
            nxt = sc.controller
        if nxt is None:
            raise _bad_key(sc, key, f"the scenario has no [{'.'.join(walked + [part])}] table to vary")
        if isinstance(nxt, dict):  # a name = number table: the next part names its entry, and is the last
            if i != len(parts) - 2:
                raise _bad_key(sc, key, f"{'.'.join(walked + [part])} holds numbers, not tables")
            return obj, part, parts[-1]
        obj = nxt
        walked.append(part)
    raise AssertionError("unreachable")


def set_key(sc: Scenario, key: str, value: Any) -> None:
    """Set a dotted key (controller.k_u, vehicle.state.phi, simulation.noise.seed, vehicles.a.controller.k_u):
    validated as the file would be; a bad key or value is a ScenarioError naming it."""
    from pydantic import ValidationError

    from .scenario.load import from_validation_error

    table, attribute, entry = _resolve(sc, key)
    try:
        if entry is None:
            setattr(table, attribute, value)
        else:
            setattr(table, attribute, {**getattr(table, attribute), entry: value})
    except ScenarioError as exc:
        raise _bad_key(sc, key, str(exc).split(": ", 1)[-1]) from None
    except ValidationError as exc:
        problem = str(from_validation_error(exc, sc.path)).rsplit(": ", 1)[-1]
        raise _bad_key(sc, key, f"{value!r}: {problem}") from None


def set_seed(sc: Scenario, seed: int) -> None:
    """Every seed of the scenario (the control noise's, the wind turbulence's) to `seed`; a scenario with neither
    has none."""
    if sc.simulation.noise is not None:
        sc.simulation.noise.seed = int(seed)
    if sc.wind is not None and sc.wind.turbulence is not None:
        sc.wind.seed = int(seed)


MAX_VALUES = 1_000_000  # of one --vary key (a:b:n)
# What one run of a sweep holds until the sweep ends: its task, its row, its record and its share of the DataFrame
# and of sweep.csv: 0.7 KB measured (tracemalloc: the peak of a 120-run sweep less a 20-run one, over 100), with a
# margin of 6 for pandas and Python versions; tests/python/test_reliability3.py keeps the measure below it.
RUN_BYTES = 4096


def check_run_count(sc: Scenario, vary: Mapping[str, Sequence[Any]], seeds: Any) -> int:
    """The number of runs a sweep would fly; a ScenarioError, before anything is built, when their table would not
    fit in memory (translate.memory_limit)."""
    n = math.prod(len(v) for v in vary.values()) * (len(seeds) if seeds is not None else 1)
    limit = translate.memory_limit()
    if n * RUN_BYTES > limit:
        what = " x ".join([f"{len(v)} ({k})" for k, v in vary.items()] + ([f"{len(seeds)} seeds"] if seeds else []))
        raise ScenarioError(f"{sc.path}: a sweep of {what} = {n:,} runs: its table would need about "
                            f"{n * RUN_BYTES / 2**30:.3g} GiB, more than the {limit / 2**30:.3g} GiB available",
                            sc.path, "", "")
    return n


def parse_values(text: str) -> list[Any]:
    """`a:b:n` (n values from a to b, as numpy.linspace) or a comma list of numbers, true/false or words."""
    m = re.fullmatch(r"\s*([^:,]+):([^:,]+):(\d+)\s*", text)
    if m:
        a, b, n = float(m.group(1)), float(m.group(2)), int(m.group(3))
        if n < 1:
            raise ValueError("a:b:n needs n >= 1")
        if n > MAX_VALUES:
            raise ValueError(f"a:b:n with n = {n}: at most {MAX_VALUES:,} values")
        return [float(v) for v in np.linspace(a, b, n)]
    out: list[Any] = []
    for item in text.split(","):
        item = item.strip()
        if not item:
            raise ValueError(f"empty value in {text!r}")
        if item.lower() in ("true", "false"):
            out.append(item.lower() == "true")
            continue
        try:
            out.append(int(item))
        except ValueError:
            try:
                out.append(float(item))
            except ValueError:
                out.append(item)
    return out


def _field_key(sc: Scenario, index: int) -> str:
    """What a vehicle's field depends on: the world, the solver and the planner field's keys (not the reference
    keys; the start too for eq. (4), where V = 1 at the start)."""
    f = sc.flights[index]
    drift = f.field.type == "drift"  # planned with the known wind, at its speed
    spec = f.field.model_dump(mode="json", exclude=REFERENCE_ONLY - {"speed"} if drift else REFERENCE_ONLY)
    parts = {"world": sc.world.model_dump(mode="json") if sc.world else None,
             "solver": sc.solver.model_dump(mode="json"), "field": spec}
    if f.field.type == "weighted":
        parts["start"] = [float(x) for x in f.position]
    if drift:  # the gusts are not known to the planner
        parts["wind"] = sc.wind.model_dump(mode="json", include={"mean", "file"})
    return json.dumps(parts, sort_keys=True)


# ---- one run ---------------------------------------------------------------------------------------------------

# Per process: the shipped plans of a sweep, unpickled once (they are only read), and the scenario's own bytes,
# unpickled afresh for every run (a run changes its copy).
_CACHE: dict[str, tuple[bytes, dict]] = {}


def _row(res: Any, fleet: bool) -> dict[str, Any]:
    s = res.summary()
    row = {"status": s["status"], "final_distance": s["final_distance"], "t_final": s["t_final"],
           "arrival_time": s["arrival_time"], "control_effort": s["control_effort"],
           "min_clearance": s["min_clearance"],
           "max_abs_control": max(s["max_abs_control"].values()) if s["max_abs_control"] else None,
           "message": s.get("message")}
    if fleet:
        row["min_separation"] = s["min_separation"]
        for name, v in s["vehicles"].items():
            row[f"{name}.status"] = v["status"]
            row[f"{name}.final_distance"] = v["final_distance"]
    return row


def run_one(blob: bytes, task: tuple[int, dict[str, Any], int | None, str | None, str]) -> dict[str, Any]:
    """Fly one row of a sweep: the scenario (pickled with its shipped plans) with the task's values and seed."""
    index, values, seed, field, token = task
    t0 = time.perf_counter()
    try:
        if token not in _CACHE:
            _CACHE.clear()
            _CACHE[token] = pickle.loads(blob)
        scenario_bytes, plans = _CACHE[token]
        sc = pickle.loads(scenario_bytes)
        for key, value in values.items():
            set_key(sc, key, value)
        if seed is not None:
            set_seed(sc, seed)
        res = simulation.run(sc, plans.get(field, {}) if field is not None else {})
        row = _row(res, sc.multi)
    except MemoryError:
        row = {"status": "failed", "message": "out of memory"}
    except Exception as exc:  # noqa: BLE001 - any failure of one run is that run's row, the sweep goes on
        row = {"status": "failed", "message": f"{type(exc).__name__}: {exc}"}
    row["wall_seconds"] = time.perf_counter() - t0
    row["_index"] = index
    return row


_WORKER_BLOB: bytes | None = None


def _local_task(task: tuple) -> dict[str, Any]:
    return run_one(_WORKER_BLOB, task)


def _init_worker(blob: bytes) -> None:
    global _WORKER_BLOB
    from .lifetime import worker_init

    worker_init()  # killed with the sweep (Ctrl-C, kill -9), never left asleep holding the terminal
    _WORKER_BLOB = blob


# ---- the sweep -------------------------------------------------------------------------------------------------


def _progress(total: int, enabled: bool | None):
    from tqdm.auto import tqdm

    return tqdm(total=total, desc="sweep", unit="run", disable=(enabled is False), leave=False, dynamic_ncols=True)


def _run_local(blob: bytes, tasks: list, jobs: int) -> Iterator[tuple[int, dict]]:
    """(index, row) of each run as it finishes, in this process (jobs 1) or in `jobs` forked worker processes,
    at most one run in flight per worker: when a worker dies and takes the pool down, the runs in flight are
    exactly the ones that may have killed it. Each is flown again alone in a fresh worker (a run that kills that
    one too is a failed row), and the rest go on in a new pool."""
    import multiprocessing as mp
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    from concurrent.futures.process import BrokenProcessPool

    if jobs <= 1:
        for t in tasks:
            yield t[0], run_one(blob, t)
        return
    # forked workers start at once and inherit the loaded module; each receives the scenario once
    ctx = mp.get_context("fork" if "fork" in mp.get_all_start_methods() else "spawn")

    def pool(workers: int) -> ProcessPoolExecutor:
        return ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_init_worker, initargs=(blob,))

    queue = list(reversed(tasks))
    while queue:
        suspects = []
        with pool(jobs) as ex:
            running: dict = {}
            while queue or running:
                while queue and len(running) < jobs:
                    t = queue.pop()
                    running[ex.submit(_local_task, t)] = t
                done, _ = wait(running, return_when=FIRST_COMPLETED)
                try:
                    for fut in done:
                        row = fut.result()
                        del running[fut]
                        yield row["_index"], row
                except BrokenProcessPool:
                    suspects = list(running.values())
                    break
        for t in suspects:
            with pool(1) as solo:
                try:
                    row = solo.submit(_local_task, t).result()
                except BrokenProcessPool:
                    row = {"status": "failed", "_index": t[0], "wall_seconds": float("nan"),
                           "message": "the worker process died (killed, or out of memory) during this run"}
            yield t[0], row


def _run_dask(blob: bytes, tasks: list, client: Any) -> Iterator[tuple[int, dict]]:
    """(index, row) of each run as it finishes on the cluster. The runs are submitted as earlier ones finish, at
    most IN_FLIGHT_PER_THREAD per worker thread at a time (at least 64): a sweep of many runs never holds all of
    them on the scheduler."""
    from distributed import as_completed

    shared = client.scatter(blob, broadcast=True)
    threads = sum(client.nthreads().values()) or 1
    window = max(64, IN_FLIGHT_PER_THREAD * threads)
    pending = iter(tasks)
    index: dict[str, tuple] = {}

    def submit() -> Any:
        t = next(pending, None)
        if t is None:
            return None
        fut = client.submit(run_one, shared, t, pure=False, key=f"hpfvva-run-{t[0]}-{t[4][:8]}")
        index[fut.key] = t
        return fut

    first = [f for f in (submit() for _ in range(window)) if f is not None]
    queue = as_completed(first)
    for fut in queue:
        t = index.pop(fut.key)
        try:
            row = fut.result()
        except Exception as exc:  # noqa: BLE001 - e.g. KilledWorker: the run's worker died (crash, memory)
            row = {"status": "failed", "_index": t[0], "wall_seconds": float("nan"),
                   "message": f"{type(exc).__name__}: {exc}"}
        fut.release()
        nxt = submit()
        if nxt is not None:
            queue.add(nxt)
        yield t[0], row


IN_FLIGHT_PER_THREAD = 4


def _in_order(pairs: Iterable[tuple[int, dict]]) -> Iterator[tuple[int, dict]]:
    """The (index, row) pairs in index order, each as soon as every earlier one has come."""
    waiting: dict[int, dict] = {}
    nxt = 0
    for i, row in pairs:
        waiting[i] = row
        while nxt in waiting:
            yield nxt, waiting.pop(nxt)
            nxt += 1
    assert not waiting, "a run's row never came"


class SweepRuns:
    """The runs of a sweep, prepared: the count checked against memory, every value set once on a copy and
    checked, and each distinct field solved here, once. `records()` flies them and yields one record per run in
    the order of the product as soon as it and every earlier one have finished; `columns` names a record's
    columns (the varied keys, seed, the outcomes, message; with several vehicles theirs)."""

    def __init__(self, scenario: Scenario, vary: Mapping[str, Sequence[Any]] | None = None,
                 seeds: Iterable[int] | None = None) -> None:
        vary = dict(vary or {})
        if seeds is not None and not hasattr(seeds, "__len__"):
            seeds = list(seeds)
        check_run_count(scenario, vary, seeds)
        seed_list = [int(s) for s in seeds] if seeds is not None else None
        for key, values in vary.items():
            if not len(values):
                raise _bad_key(scenario, key, "no values")
        translate.check(scenario)
        base = pickle.loads(pickle.dumps(scenario))  # the caller's scenario is never changed
        self.keys = list(vary)
        combos = itertools.product(*(list(vary[k]) for k in self.keys)) if self.keys else [()]
        seed_iter: list[int | None] = seed_list if seed_list is not None else [None]
        plans: dict[str, dict[int, Any]] = {}
        self.tasks: list[tuple] = []
        token = uuid.uuid4().hex
        trial = pickle.loads(pickle.dumps(base))  # every combination sets every varied key: one copy serves all
        for combo in combos:
            values = dict(zip(self.keys, combo, strict=True))
            for key, value in values.items():
                set_key(trial, key, value)
            translate.check(trial)
            fkey = None
            planned = [f.index for f in trial.flights if f.field.type in PLANNER_FIELDS]
            if planned:
                fkey = json.dumps([_field_key(trial, i) for i in planned])
                if fkey not in plans:
                    prepared = translate.prepare(trial)
                    plans[fkey] = {i: planning.ShippedPlan(planning.solve(prepared, i)) for i in planned}
            for seed in seed_iter:
                self.tasks.append((len(self.tasks), values, seed, fkey, token))
        self.fields_solved = len(plans)
        self._blob = pickle.dumps((pickle.dumps(base), plans))
        fleet = []
        if base.multi:
            fleet = ["min_separation"] + [f"{v.name}.{c}" for v in base.vehicles for c in ("status", "final_distance")]
        self.columns = [*self.keys, "seed", *COLUMNS, "control_effort", "message", *fleet]

    def __len__(self) -> int:
        return len(self.tasks)

    def records(self, jobs: int | None = None, client: Any = None, progress: bool | None = None
                ) -> Iterator[dict[str, Any]]:
        jobs = (os.cpu_count() or 1) if jobs is None else max(1, int(jobs))
        pairs = _run_dask(self._blob, self.tasks, client) if client is not None else \
            _run_local(self._blob, self.tasks, jobs)
        with _progress(len(self.tasks), progress) as bar:
            for i, row in _in_order(_counted(pairs, bar)):
                t = self.tasks[i]
                rec: dict[str, Any] = dict(t[1])
                rec["seed"] = t[2]
                for c in self.columns[len(self.keys) + 1:]:
                    rec[c] = row.get(c)
                yield rec


def _counted(pairs: Iterable[tuple[int, dict]], bar) -> Iterator[tuple[int, dict]]:
    for pair in pairs:
        bar.update(1)
        yield pair


def sweep(scenario: Scenario, vary: Mapping[str, Sequence[Any]] | None = None, seeds: Iterable[int] | None = None,
          jobs: int | None = None, client: Any = None, progress: bool | None = None):
    """Fly `scenario` once per combination of the varied values (the cartesian product, keys in the order given)
    and seeds. Returns a pandas DataFrame, one row per run in that order: a column per varied key (its dotted
    name), seed, status, final_distance, t_final, arrival_time, min_clearance, max_abs_control (the largest over
    every control), wall_seconds, control_effort and message (the reason, for a failed run); with several vehicles
    also min_separation and <vehicle>.status, <vehicle>.final_distance.

    jobs: worker processes (default: every core; 1 runs in this process). client: a dask.distributed.Client,
    the runs then go to its cluster. progress: a tqdm bar (None or True: shown; False: not). SweepRuns gives the
    same records one at a time, as they finish (stream_sweep writes them so)."""
    import pandas as pd

    runs = SweepRuns(scenario, vary, seeds)
    df = pd.DataFrame.from_records(list(runs.records(jobs, client, progress)), columns=runs.columns)
    df.attrs["varied"] = runs.keys
    df.attrs["fields_solved"] = runs.fields_solved
    return df


# ---- summaries and outputs -------------------------------------------------------------------------------------


def wilson(successes: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson's score interval for a success rate (scipy.stats.binomtest)."""
    from scipy.stats import binomtest

    if n == 0:
        return (math.nan, math.nan)
    ci = binomtest(successes, n).proportion_ci(confidence_level=confidence, method="wilson")
    return float(ci.low), float(ci.high)


def summarize(df, varied: list[str]) -> dict[str, Any]:
    """sweep.json: counts by status overall and per varied value, the success rate (status converged) and the
    arrival rate (arrival_time not null: within goal_tolerance at some time), each with Wilson's 95% interval,
    overall and per varied value."""

    def block(sub) -> dict[str, Any]:
        n = int(len(sub))
        ok = int((sub["status"] == "converged").sum())
        lo, hi = wilson(ok, n)
        arrived = int(sub["arrival_time"].notna().sum()) if "arrival_time" in sub else 0
        alo, ahi = wilson(arrived, n)
        fd = sub["final_distance"].dropna()
        return {"runs": n, "status": {str(k): int(v) for k, v in sub["status"].value_counts().items()},
                "success_rate": ok / n if n else None, "success_ci95": [lo, hi],
                "arrival_rate": arrived / n if n else None, "arrival_ci95": [alo, ahi],
                "final_distance": {"median": float(fd.median()) if len(fd) else None,
                                   "max": float(fd.max()) if len(fd) else None}}

    out: dict[str, Any] = {"runs": int(len(df)), "varied": varied,
                           "seeds": sorted({int(s) for s in df["seed"].dropna()}) if "seed" in df else [],
                           "fields_solved": df.attrs.get("fields_solved"), "overall": block(df), "by_value": {}}
    for key in varied:
        out["by_value"][key] = [{"value": _plain(v), **block(df[df[key] == v])} for v in dict.fromkeys(df[key])]
    return out


def _plain(v: Any) -> Any:
    return v.item() if hasattr(v, "item") else v


def figures(df, varied: list[str]) -> list[tuple[str, Any]]:
    """Each outcome against each varied value, status counts, and for seeds the success rate with its interval
    and the distribution of final distances."""
    import matplotlib.pyplot as plt

    figs = []
    outcomes = [c for c in ("final_distance", "arrival_time", "control_effort", "min_clearance", "max_abs_control",
                            "t_final")
                if c in df and df[c].notna().any()]
    statuses = sorted(df["status"].unique())
    colors = {s: plt.cm.tab10(i % 10) for i, s in enumerate(statuses)}
    for key in varied:
        numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in df[key])
        fig, axes = plt.subplots(1, len(outcomes), figsize=(4.2 * len(outcomes), 3.6), squeeze=False)
        for ax, col in zip(axes[0], outcomes, strict=True):
            for s in statuses:
                sub = df[df["status"] == s]
                x = sub[key] if numeric else sub[key].astype(str)
                ax.scatter(x, sub[col], s=14, color=colors[s], label=s, alpha=0.8)
            ax.set_xlabel(key)
            ax.set_ylabel(col)
            ax.grid(alpha=0.3)
        axes[0][0].legend(fontsize=8)
        fig.suptitle(f"outcomes against {key}")
        fig.tight_layout()
        figs.append((f"outcomes-{_safe(key)}.png", fig))
        values = list(dict.fromkeys(df[key]))
        fig, ax = plt.subplots(figsize=(6, 3.6))
        bottom = np.zeros(len(values))
        for s in statuses:
            counts = np.array([int(((df[key] == v) & (df["status"] == s)).sum()) for v in values])
            ax.bar([str(v) for v in values], counts, bottom=bottom, color=colors[s], label=s)
            bottom += counts
        ax.set_xlabel(key)
        ax.set_ylabel("runs")
        ax.legend(fontsize=8)
        ax.set_title(f"status by {key}")
        fig.tight_layout()
        figs.append((f"status-{_safe(key)}.png", fig))
        if df["seed"].notna().any():
            rates = [summarize(df[df[key] == v], []) ["overall"] for v in values]
            fig, ax = plt.subplots(figsize=(6, 3.6))
            r = np.array([b["success_rate"] for b in rates], dtype=float)
            lo = np.array([b["success_ci95"][0] for b in rates])
            hi = np.array([b["success_ci95"][1] for b in rates])
            xs = np.arange(len(values))
            ax.errorbar(xs, r, yerr=[r - lo, hi - r], fmt="o", capsize=4)
            ax.set_xticks(xs, [str(v) for v in values])
            ax.set_ylim(-0.05, 1.05)
            ax.set_xlabel(key)
            ax.set_ylabel("success rate (Wilson 95%)")
            fig.tight_layout()
            figs.append((f"success-{_safe(key)}.png", fig))
    if not varied:
        fig, ax = plt.subplots(figsize=(6, 3.6))
        counts = df["status"].value_counts()
        ax.bar(counts.index.astype(str), counts.values, color=[colors[s] for s in counts.index])
        ax.set_ylabel("runs")
        ax.set_title("status")
        fig.tight_layout()
        figs.append(("status.png", fig))
    if df["seed"].notna().any() and df["final_distance"].notna().any():
        fig, ax = plt.subplots(figsize=(6, 3.6))
        d = df["final_distance"].dropna().to_numpy(dtype=float)
        n_bins = min(30, max(5, len(df) // 4))
        pos = d[d > 0]
        if len(pos) and pos.max() > 20 * pos.min():  # log bins: the near-tolerance misses stay apart
            from .plotting import _plain_log_ticks

            ax.hist(pos, bins=np.geomspace(pos.min(), pos.max() * (1 + 1e-9), n_bins + 1), color="tab:blue",
                    alpha=0.8)
            ax.set_xscale("log")
            _plain_log_ticks(ax.xaxis)
        else:
            ax.hist(d, bins=n_bins, color="tab:blue", alpha=0.8)
        ok = summarize(df, [])["overall"]
        ax.set_xlabel("final distance [m]" + (f" ({int(np.sum(d == 0))} runs at 0 not shown)"
                                              if ax.get_xscale() == "log" and np.any(d == 0) else ""))
        ax.set_ylabel("runs")
        ax.set_title(f"{len(df)} runs: success {ok['success_rate']:.0%} "
                     f"(95% {ok['success_ci95'][0]:.0%}-{ok['success_ci95'][1]:.0%})")
        fig.tight_layout()
        figs.append(("final_distance.png", fig))
    return figs


def _safe(key: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]", "_", key)


def write_sweep(df, out: Path, plots: bool = True) -> Path:
    """OUT/sweep.csv (the DataFrame), OUT/sweep.json (summarize) and the figures, the folder atomically."""
    from .outputs.files import atomic_write_bytes, write_json
    from .outputs.folder import output_folder
    from .outputs.write import write_figures

    varied = list(df.attrs.get("varied", []))
    summary = summarize(df, varied)
    figs = figures(df, varied) if plots else []
    text = df.to_csv(index=False, na_rep="")
    with output_folder(Path(out)) as tmp:
        atomic_write_bytes(tmp / "sweep.csv", text.encode())
        write_figures(tmp, figs)
        write_json(tmp / "sweep.json", summary)
    return Path(out)


# What sweep.json and the figures read of each run (summarize, figures): stream_sweep keeps only these.
KEPT = ["status", "final_distance", "t_final", "arrival_time", "control_effort", "min_clearance", "max_abs_control"]


def _cell(v: Any) -> Any:
    """A sweep.csv cell as pandas' to_csv(na_rep="") writes it: None and NaN empty."""
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return ""
    return v


def stream_sweep(runs: SweepRuns, out: Path, jobs: int | None = None, client: Any = None,
                 progress: bool | None = None, plots: bool = True):
    """Fly `runs` and write OUT/sweep.csv as the runs finish: each row, in the order of the product, as soon as it
    and every earlier one are done (the folder being written is OUT's temporary sibling, .NAME.tmp-*, swapped in
    at the end). Only the columns sweep.json and the figures read are kept in memory (KEPT, the varied keys and
    seed); they are written at the end. The file is the one write_sweep writes of sweep()'s DataFrame. Returns
    that smaller DataFrame."""
    import csv

    import pandas as pd

    from .outputs.files import write_json
    from .outputs.folder import output_folder
    from .outputs.write import write_figures

    keep = [*runs.keys, "seed", *KEPT]
    kept: dict[str, list] = {c: [] for c in keep}
    with output_folder(Path(out)) as tmp:
        with open(tmp / "sweep.csv", "w", newline="", encoding="utf-8") as f:
            writer = csv.writer(f, lineterminator="\n")
            writer.writerow(runs.columns)
            for rec in runs.records(jobs, client, progress):
                writer.writerow([_cell(rec[c]) for c in runs.columns])
                f.flush()
                for c in keep:
                    kept[c].append(rec[c])
        df = pd.DataFrame(kept, columns=keep)
        df.attrs["varied"] = runs.keys
        df.attrs["fields_solved"] = runs.fields_solved
        figs = figures(df, runs.keys) if plots else []
        write_figures(tmp, figs)
        write_json(tmp / "sweep.json", summarize(df, runs.keys))
    return df
