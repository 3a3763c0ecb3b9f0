"""`hpfvva bench movingai MAP.map SCEN.scen` (contract v3): the MovingAI grid benchmark as the planning field
reports it. Every instance of the .scen is planned: one harmonic field per goal (every start of that goal is
traced on it, eq. (2)), the path shortened within its homotopy class at the margin (hpfvva.route2d), and its
length compared with the instance's optimal 8-connected length, by bucket.

A cell (column x, row y) of the .scen is the world point (x + 0.5, H - y - 0.5). The lengths reported end at the
goal: the path stops in the goal region and the straight remainder to the goal's cell centre is added, as
bench/movingai.py does; the route is the shortened path with that remainder (when it is free), so that it bends
toward the goal before the goal region rather than at its edge."""

from __future__ import annotations

import math
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

# seconds: the instance's own trace and shortening, plus its goal's field solve on the goal's first instance;
# field_seconds: the goal's field solve (the same on every instance of the goal); trace_seconds: the instance's own
# route_clearance: the route's least distance from an occupied cell, in map cells (empty: no occupied cell)
COLUMNS = ["instance", "bucket", "optimal", "path_length", "route_length", "ratio", "status", "seconds",
           "field_seconds", "trace_seconds", "route_clearance"]


def cell_centre(cell: tuple[int, int], height: int) -> list[float]:
    """The world point of a .scen cell (column x, row y; row 0 at the top) of a map `height` rows high."""
    return [cell[0] + 0.5, height - cell[1] - 0.5]


def scenario(map_file: Path, resolution: float, start: list[float], goal: list[float]):
    """A plan of the harmonic field on the map alone, from start to goal (x-y world points)."""
    from .scenario.load import parse_scenario

    raw = {"name": map_file.stem.replace(" ", "_")[:60] or "map", "command": "plan",
           "world": {"dims": 2, "resolution": resolution,
                     "obstacles": [{"shape": "map", "file": str(Path(map_file).resolve())}]},
           "vehicle": {"model": "spherical", "position": [*start, 0.0]},
           "field": {"type": "harmonic", "goal": goal}}
    return parse_scenario(raw, Path(map_file).resolve().with_suffix(".toml"))


_OBSTACLES: dict[tuple, Any] = {}


def _obstacles(p: Any) -> Any:
    """The plan's obstacle polygons (hpfvva.route2d), built once per map file, resolution and margin: every goal
    of a map shares them."""
    ob = p.scenario.world.obstacles[0]
    key = (str(ob.path), p.scenario.world.resolution, p.result.margin)
    if key not in _OBSTACLES:
        _OBSTACLES.clear()
        _OBSTACLES[key] = p.obstacles2d
    return _OBSTACLES[key]


def plan_goal(map_file: Path, resolution: float, height: int, goal: tuple[int, int],
              instances: list[tuple[int, dict]]) -> list[dict[str, Any]]:
    """The rows of every instance of one goal, on that goal's field."""
    import hpfvva

    from ._core import planner
    from .route2d import shortened
    from .shorten import FreeSpace, length

    g = np.array(cell_centre(goal, height))
    t0 = time.perf_counter()
    p = hpfvva.plan(scenario(map_file, resolution, cell_centre(instances[0][1]["start"], height), list(g)))
    field_seconds = time.perf_counter() - t0
    space = FreeSpace(p.field.obstacle, p.field.lower, p.field.spacing, 2)
    obs = _obstacles(p)
    rows = []
    for k, (index, inst) in enumerate(instances):
        t1 = time.perf_counter()
        if k == 0:
            status, pts, plen = p.status, p.path[:, :2], p.result.path.length
        else:
            kp = planner.path_from(p.settings, p.result, [*cell_centre(inst["start"], height), 0.0])
            status = "reached" if kp.status.name == "reached" else "not_reached"
            pts, plen = np.asarray(kp.points)[:, :2], kp.length
        row = {"instance": index, "bucket": inst["bucket"], "optimal": inst["optimal"], "path_length": None,
               "route_length": None, "ratio": None, "status": status, "route_clearance": None}
        if status == "reached":
            # the .scen's optimum ends at the goal's cell centre: the path's straight step there (inside the goal
            # region) is part of what is shortened when it is free, so that no kink is left where the path ends
            row["path_length"] = plen + float(np.linalg.norm(pts[-1] - g))
            if space.segment_free(pts[-1], g):
                pts = np.vstack([pts, g])
            made = shortened(pts, space, obs)
            route = made.points
            row["route"] = route  # not columns: for the callers that measure them (bench/ompl_compare.py)
            row["route_geometric"] = made.exact
            if made.clearance is not None and math.isfinite(made.clearance):
                row["route_clearance"] = made.clearance
            rest = float(np.linalg.norm(route[-1] - g))
            row["route_length"] = length(route) + rest
            row["ratio"] = row["route_length"] / inst["optimal"] if inst["optimal"] > 0 else None
        # the field's solve counted once, with the goal's first instance
        row["trace_seconds"] = time.perf_counter() - t1
        row["field_seconds"] = field_seconds
        row["seconds"] = row["trace_seconds"] + (field_seconds if k == 0 else 0.0)
        row["goal"] = goal
        rows.append(row)
    return rows


def _plan_goal_task(args: tuple) -> list[dict[str, Any]]:
    return plan_goal(*args)


def _init() -> None:
    from .lifetime import worker_init

    worker_init()


def run(map_file: Path, scen_file: Path, buckets: tuple[int, int] | None = None, jobs: int = 1,
        resolution: float = 0.25, progress: bool = True) -> list[dict[str, Any]]:
    """Every instance's row (COLUMNS), in .scen order."""
    from .scenario.maps import read_movingai, read_scen

    height = read_movingai(map_file, 1.0).state.shape[0]
    scen = read_scen(scen_file)
    chosen = [(i, s) for i, s in enumerate(scen) if buckets is None or buckets[0] <= s["bucket"] <= buckets[1]]
    by_goal: dict[tuple[int, int], list] = defaultdict(list)
    for i, s in chosen:
        by_goal[s["goal"]].append((i, s))
    tasks = [(map_file, resolution, height, goal, group) for goal, group in by_goal.items()]
    from tqdm.auto import tqdm

    rows: list[dict[str, Any]] = []
    with tqdm(total=len(chosen), desc="instances", disable=not progress, leave=False) as bar:
        if jobs <= 1:
            for t in tasks:
                got = _plan_goal_task(t)
                rows += got
                bar.update(len(got))
        else:
            import multiprocessing as mp
            from concurrent.futures import ProcessPoolExecutor

            ctx = mp.get_context("fork")
            with ProcessPoolExecutor(max_workers=jobs, mp_context=ctx, initializer=_init) as ex:
                for got in ex.map(_plan_goal_task, tasks):
                    rows += got
                    bar.update(len(got))
    return sorted(rows, key=lambda r: r["instance"])


def by_bucket(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per bucket: instances, reached, the median and largest route/optimal ratio, seconds per query (each
    goal's field counted once), per goal (the field's solve, over the bucket's distinct goals) and per query on a
    goal's field (the trace and the shortening alone)."""
    out = []
    for b in sorted({r["bucket"] for r in rows}):
        sub = [r for r in rows if r["bucket"] == b]
        ratios = np.array([r["ratio"] for r in sub if r["ratio"] is not None], dtype=float)
        out.append({"bucket": b, "instances": len(sub), "reached": sum(r["status"] == "reached" for r in sub),
                    "ratio_median": float(np.median(ratios)) if len(ratios) else None,
                    "ratio_max": float(ratios.max()) if len(ratios) else None,
                    "seconds_per_query": float(np.mean([r["seconds"] for r in sub])),
                    "seconds_per_goal": float(np.mean([*{tuple(r["goal"]): r["field_seconds"] for r in sub}.values()])),
                    "seconds_per_trace": float(np.mean([r["trace_seconds"] for r in sub]))})
    return out


def format_table(buckets: list[dict[str, Any]]) -> str:
    head = (f"{'bucket':>6} {'instances':>9} {'reached':>7} {'ratio median':>12} {'ratio max':>9} {'s/query':>8} "
            f"{'s/goal':>8} {'s/trace':>8}")
    lines = [head, "-" * len(head)]
    for b in buckets:
        med = "-" if b["ratio_median"] is None else f"{b['ratio_median']:.3f}"
        mx = "-" if b["ratio_max"] is None else f"{b['ratio_max']:.3f}"
        lines.append(f"{b['bucket']:>6} {b['instances']:>9} {b['reached']:>7} {med:>12} {mx:>9} "
                     f"{b['seconds_per_query']:>8.3f} {b['seconds_per_goal']:>8.3f} {b['seconds_per_trace']:>8.4f}")
    return "\n".join(lines)


def write(rows: list[dict[str, Any]], out: Path, meta: dict[str, Any]) -> Path:
    """OUT/movingai.csv and OUT/movingai.json (the table by bucket), the folder atomically."""
    import csv
    import io

    from .outputs.files import atomic_write_bytes, write_json
    from .outputs.folder import output_folder

    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COLUMNS)
    for r in rows:
        w.writerow(["" if r[c] is None else (f"{r[c]:.10g}" if isinstance(r[c], float) else r[c]) for c in COLUMNS])
    with output_folder(Path(out)) as tmp:
        atomic_write_bytes(tmp / "movingai.csv", buf.getvalue().encode())
        write_json(tmp / "movingai.json", {**meta, "buckets": by_bucket(rows)})
    return Path(out)
