"""Writing plans and runs: every file of an output folder is written here, the folder as a whole atomically
(outputs.folder)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .files import write_animation, write_csv, write_figure, write_json, write_npz
from .folder import output_folder


def write_figures(out: Path, figs: list, audit: list | None = None) -> None:
    """Each (file name, figure) to OUT (atomically), then closed: its titles fitted to its width and its layout
    tightened first (plotting.finish). With `audit` a list, every defect figure_audit finds is appended to it."""
    if not figs:
        return
    import matplotlib.pyplot as plt

    from ..plotting import finish

    for name, fig in figs:
        fig.set_dpi(110)  # the resolution it is saved at (write_figure): what is measured is what is drawn
        finish(fig)
        write_figure(out / name, fig)
        if audit is not None:  # the figure as the save just drew it
            from ..figure_audit import audit as defects

            audit.extend(defects(fig, name, drawn=True))
        plt.close(fig)


def field_arrays(p: Any) -> dict[str, np.ndarray]:
    """What field.npz holds: the potential, the node kinds and the grid of a plan; in 2-D, the obstacles as
    polygons and the margin, for `export --route shortened` (hpfvva.route2d.to_arrays)."""
    from ..route2d import to_arrays

    f = p.field
    return {"potential": f.potential, "obstacle": f.obstacle, "lower": f.lower, "upper": f.upper,
            "spacing": np.float64(f.spacing), "kind": f.kind, "log_attraction": f.log_attraction,
            "goal": f.spec.goal, "start": p.path[0], **to_arrays(p.obstacles2d)}


def resolved_scenario(sc: Any) -> dict:
    """scenario.json: the scenario as it was flown, every key the file left out that the loader filled in (world
    bounds from maps) included, file names made absolute."""
    data = sc.model_dump(mode="json", exclude_none=True)
    base = Path(sc.path).parent
    obstacles = data.get("world", {}).get("obstacles", [])
    for ob in obstacles:
        if "file" in ob:
            ob["file"] = str(Path(ob["file"]) if Path(ob["file"]).is_absolute() else (base / ob["file"]).resolve())
    for fld in [data.get("field")] + [v.get("field") for v in data.get("vehicles", []) or []]:
        if fld and fld.get("fitness"):
            f = Path(fld["fitness"])
            fld["fitness"] = str(f if f.is_absolute() else (base / f).resolve())
    return data


def write_plan(p: Any, out: Path, plots: bool = True, view: bool = True, audit: list | None = None) -> Path:
    """field.npz, path.csv, plan.png, view.html (view), scenario.json and summary.json."""
    figs = []
    if plots:
        from ..plotting import plan_figure

        figs = [("plan.png", plan_figure(p))]
    f = p.field
    header = ["t", "x", "y"] + (["z"] if f.dims == 3 else [])
    summary = p.summary()
    with output_folder(out) as tmp:
        write_npz(tmp / "field.npz", **field_arrays(p))
        write_json(tmp / "scenario.json", resolved_scenario(p.scenario))
        write_csv(tmp / "path.csv", header, np.column_stack([p.arc_length, p.path]))
        write_figures(tmp, figs, audit)
        if view:
            from ..view import write_view

            write_view(tmp, p.scenario, [p], [], p.field.reference)
        write_json(tmp / "summary.json", summary)
    return out


def _write_vehicle(run: Any, out: Path, suffix: str = "") -> None:
    """trajectory[-name].csv, diagnostics[-name].csv and, on a planner field, field[-name].npz."""
    write_csv(out / f"trajectory{suffix}.csv", run.header(), run.table())
    if run.setup.model.name == "multirotor":  # contract v3: the commands in PX4 offboard conventions
        from .setpoints import HEADER, setpoints

        write_csv(out / f"setpoints{suffix}.csv", HEADER, setpoints(run))
    if run.setup.plan is not None:
        write_npz(out / f"field{suffix}.npz", **field_arrays(run.setup.plan))
    r = run.result
    write_csv(out / f"diagnostics{suffix}.csv", ["t", "E_lambda", "E_P", "distance", "arrival_distance"],
              np.column_stack([run.t, np.asarray(r.e_lambda), np.asarray(r.e_p), np.asarray(r.distance),
                               np.asarray(r.arrival_distance)]))


def known_map_arrays(run: Any) -> dict[str, np.ndarray]:
    """known_map.npz: what the vehicle had seen at the end, per node (0 unseen, 1 free, 2 occupied), when each
    node became known (-1: never), the world's true obstacle nodes, the grid, and the flown path (`flown`, `t`)."""
    km = run.sensing.known_map
    g = km.grid
    d = g.dims
    return {"state": np.asarray(km.state), "seen_time": np.asarray(km.seen_time), "truth": np.asarray(km.truth),
            "lower": np.asarray(g.lower)[:d], "upper": np.asarray(g.upper)[:d], "spacing": np.array(g.spacing),
            "flown": run.position[:, :d], "t": run.t}


def write_run(res: Any, out: Path, plots: bool = True, animate: bool = False, view: bool = True,
              audit: list | None = None) -> Path:
    """The trajectories, diagnostics, separations (several vehicles), plots, animation.gif (animate), view.html
    (view) and summary.json."""
    for r in res.runs:  # refuse before writing anything: no NaN ever reaches a file
        for label, arr in (("trajectory", r.table()), ("E_lambda", r.result.e_lambda), ("E_P", r.result.e_p),
                           ("distance", r.result.distance)):
            if not np.all(np.isfinite(np.asarray(arr))):
                raise RuntimeError(f"{res.scenario.path}: the run produced a non-finite {label} value; "
                                   "nothing was written")
    figs = []
    if plots:
        from ..plotting import multi_figures, run_figures

        figs = multi_figures(res) if res.multi else run_figures(res)
        if res.scenario.sensing is not None:
            from ..plotting import known_map_figures

            figs += known_map_figures(res)
    with output_folder(out) as tmp:
        for r in res.runs:
            _write_vehicle(r, tmp, f"-{r.setup.vehicle.name}" if res.multi else "")
        if res.scenario.sensing is not None:  # one map when shared, else one per vehicle
            for r in (res.runs[:1] if res.scenario.sensing.share else res.runs):
                name = "" if not res.multi or res.scenario.sensing.share else f"-{r.setup.vehicle.name}"
                write_npz(tmp / f"known_map{name}.npz", **known_map_arrays(r))
        if res.multi:
            header = ["t"] + [f"d_{a}_{b}" for a, b in res.pairs]
            write_csv(tmp / "separation.csv", header, np.column_stack([res.t, res.separation]))
        write_figures(tmp, figs, audit)
        write_json(tmp / "scenario.json", resolved_scenario(res.scenario))
        if animate:
            from ..plotting import animation

            write_animation(tmp / "animation.gif", *animation(res))
        if view:
            from ..view import write_view

            plans = [r.setup.plan for r in res.runs if r.setup.plan is not None][:1]
            write_view(tmp, res.scenario, plans, list(res.runs), res.runs[0].setup.reference)
        write_json(tmp / "summary.json", res.summary())
    return out
