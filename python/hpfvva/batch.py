"""Batch runs: many scenario files, each in a child process of its own (a thread pool of --jobs launches them),
one table of outcomes."""

from __future__ import annotations

import contextlib
import os
import time
import traceback
from pathlib import Path
from typing import Any

from .errors import ScenarioError
from .lifetime import PARENT_ENV, Children, die_with_parent

CHILDREN = Children()  # the batch's running children: the CLI stops them all on an interrupt

COLUMNS = ["scenario", "name", "folder", "command", "status", "final_distance", "min_clearance", "max_abs_control",
           "flat_cells", "seconds", "expect", "failures"]


def collect(paths: list[str | os.PathLike]) -> list[Path]:
    """Scenario files named directly, and every *.toml below the folders named (sorted)."""
    out: list[Path] = []
    for p in map(Path, paths):
        if p.is_dir():
            out += sorted(q for q in p.rglob("*.toml") if q.is_file())
        else:
            out.append(p)
    seen: set[Path] = set()
    unique = []
    for p in out:
        key = p.resolve()
        if key not in seen:
            seen.add(key)
            unique.append(p)
    return unique


def folders(files: list[Path]) -> list[str]:
    """The output folder name of each scenario: its name (or file stem), made unique within the batch by a
    suffix -2, -3, ... in file order (two scenarios never share a folder)."""
    from .scenario import read_scenario
    from .scenario.model import safe_name

    names, seen = [], {}
    for p in files:
        try:
            name = read_scenario(p).title
        except ScenarioError:
            name = safe_name(p.stem)
        seen[name] = seen.get(name, 0) + 1
        names.append(name if seen[name] == 1 else f"{name}-{seen[name]}")
    return names


def _empty_row(path: str) -> dict[str, Any]:
    return {"scenario": path, "name": Path(path).stem, "command": None, "status": None, "final_distance": None,
            "min_clearance": None, "max_abs_control": None, "flat_cells": None, "seconds": None, "expect": None,
            "failures": []}


def run_one(path: str, out: str, plots: bool, view: bool = True, audit: bool = False) -> dict[str, Any]:
    """Run one scenario into the folder `out` (in the batch's child process) and return its row. With `audit`, every
    defect figure_audit finds in its figures is a failure of the row."""
    import hpfvva

    from .errors import OutputError

    row = _empty_row(path)
    t0 = time.perf_counter()
    try:
        sc = hpfvva.load_scenario(path)
        row["name"] = sc.title
        row["command"] = sc.command
        result = hpfvva.plan(sc) if sc.command == "plan" else hpfvva.run(sc)
        problems: list[str] | None = [] if audit and plots else None
        result.write(Path(out), plots=plots, view=plots and view, audit=problems)  # report.html links the view
        s = result.summary()
        row["status"] = s["status"]
        row["final_distance"] = s.get("final_distance")
        row["min_clearance"] = s.get("min_clearance")
        mac = s.get("max_abs_control")
        row["max_abs_control"] = max(mac.values()) if mac else None
        row["flat_cells"] = s.get("flat_cells", (s.get("field") or {}).get("flat_cells"))
        failures = hpfvva.check_expectations(sc.expect.entries(), s) + [f"figure {p}" for p in problems or []]
        row["failures"] = failures
        row["expect"] = ("met" if not failures else "NOT met") if sc.expect.entries() or failures else "none"
    except ScenarioError as exc:
        row["status"] = "bad_input"
        row["failures"] = [str(exc)]
        row["expect"] = "NOT met"
    except (OutputError, MemoryError, RuntimeError) as exc:
        row["status"] = "failed"
        row["failures"] = [f"{type(exc).__name__}: {exc}"]
        row["expect"] = "NOT met"
    except Exception as exc:  # a defect in one scenario must not hide the others
        row["status"] = "error"
        row["failures"] = [f"{type(exc).__name__}: {exc}", traceback.format_exc(limit=3)]
        row["expect"] = "NOT met"
    row["seconds"] = time.perf_counter() - t0
    return row


def run_child(path: str, out: str, plots: bool, timeout: float | None, view: bool = True,
              audit: bool = False) -> dict[str, Any]:
    """run_one in a child process of its own: a crash, a kill (out of memory) or a time-out becomes this
    scenario's row (status failed, with the reason) and nothing else."""
    import json
    import signal
    import subprocess
    import sys

    t0 = time.perf_counter()
    row = _empty_row(path)
    proc = CHILDREN.start([sys.executable, "-m", "hpfvva.batch", path, out, "1" if plots else "0",
                           "1" if view else "0", "1" if audit else "0"],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, stdin=subprocess.DEVNULL)
    if proc is None:  # the batch was interrupted before this one started
        row.update(status="failed", expect="NOT met", failures=["not started: the batch was interrupted"])
        return row
    try:
        stdout, stderr = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        row.update(status="failed", expect="NOT met", failures=[f"exceeded the time limit of {timeout:g} s"])
    else:
        lines = stdout.strip().splitlines()
        if proc.returncode == 0 and lines:
            CHILDREN.done(proc)
            return json.loads(lines[-1])
        if proc.returncode < 0:
            try:
                why = f"killed by signal {signal.Signals(-proc.returncode).name}"
            except ValueError:
                why = f"killed by signal {-proc.returncode}"
            if proc.returncode == -signal.SIGKILL:
                why += " (out of memory, or killed from outside)"
        else:
            tail = (stderr.strip().splitlines() or ["no output"])[-1]
            why = f"exited with status {proc.returncode}: {tail}"
        row.update(status="failed", expect="NOT met", failures=[why])
    finally:
        CHILDREN.done(proc)
    row["seconds"] = time.perf_counter() - t0
    return row


def format_table(rows: list[dict[str, Any]]) -> str:
    def f(v, spec=".4g"):
        if v is None:
            return "-"
        if isinstance(v, float):
            return format(v, spec)
        return str(v)

    head = ["scenario", "status", "final dist", "clearance", "max |u|", "flat", "seconds", "expect"]
    body = [[r["name"], f(r["status"]), f(r["final_distance"]), f(r["min_clearance"]), f(r["max_abs_control"]),
             f(r["flat_cells"]), f(r["seconds"], ".2f"), f(r["expect"])] for r in rows]
    widths = [max(len(h), *(len(b[i]) for b in body)) if body else len(h) for i, h in enumerate(head)]
    lines = ["  ".join(h.ljust(w) for h, w in zip(head, widths, strict=True))]
    lines.append("  ".join("-" * w for w in widths))
    for b in body:
        lines.append("  ".join(c.ljust(w) for c, w in zip(b, widths, strict=True)))
    return "\n".join(lines)


def write_tables(rows: list[dict[str, Any]], out: Path) -> None:
    import numpy as np  # noqa: F401  (outputs imports numpy anyway)

    from .outputs import atomic_write_bytes, write_json

    write_json(out / "batch.json", {"scenarios": rows})
    import csv
    import io

    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COLUMNS)
    for r in rows:
        w.writerow(["" if r.get(c) is None else ("; ".join(r[c]) if isinstance(r[c], list) else r[c]) for c in COLUMNS])
    atomic_write_bytes(out / "batch.csv", buf.getvalue().encode())


if __name__ == "__main__":  # the child of run_child: python -m hpfvva.batch PATH OUT PLOTS VIEW AUDIT
    import json
    import sys

    parent = os.environ.get(PARENT_ENV)
    die_with_parent(int(parent) if parent and parent.isdigit() else None)  # no child outlives its batch
    plots, view, audit = (sys.argv[i] == "1" for i in (3, 4, 5))
    print(json.dumps(run_one(sys.argv[1], sys.argv[2], plots, view, audit), default=str))
