"""Batch runs: many scenario files in parallel processes, one table of outcomes."""

from __future__ import annotations

import os
import time
import traceback
from pathlib import Path
from typing import Any

from .errors import ScenarioError

COLUMNS = ["scenario", "name", "command", "status", "final_distance", "min_clearance", "max_abs_control",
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


def scenario_command(sc) -> str:
    return sc.command


def run_one(path: str, out_root: str, plots: bool) -> dict[str, Any]:
    """Run one scenario (in a worker process) and return its row of the batch table."""
    import hpfvva

    row: dict[str, Any] = {"scenario": path, "name": Path(path).stem, "command": None, "status": None,
                           "final_distance": None, "min_clearance": None, "max_abs_control": None,
                           "flat_cells": None, "seconds": None, "expect": None, "failures": []}
    t0 = time.perf_counter()
    try:
        sc = hpfvva.load_scenario(path)
        row["name"] = sc.title
        cmd = scenario_command(sc)
        row["command"] = cmd
        out = Path(out_root) / sc.title
        if cmd == "plan":
            result = hpfvva.plan(sc)
        else:
            result = hpfvva.run(sc)
        result.write(out, plots=plots)
        s = result.summary()
        row["status"] = s["status"]
        row["final_distance"] = s.get("final_distance")
        row["min_clearance"] = s.get("min_clearance")
        mac = s.get("max_abs_control")
        row["max_abs_control"] = max(mac.values()) if mac else None
        row["flat_cells"] = s.get("flat_cells", (s.get("field") or {}).get("flat_cells"))
        failures = hpfvva.check_expectations(sc.expect.entries(), s)
        row["failures"] = failures
        row["expect"] = ("met" if not failures else "NOT met") if sc.expect.entries() else "none"
    except ScenarioError as exc:
        row["status"] = "bad_input"
        row["failures"] = [str(exc)]
        row["expect"] = "NOT met"
    except Exception as exc:  # a crash in one scenario must not hide the others
        row["status"] = "error"
        row["failures"] = [f"{type(exc).__name__}: {exc}", traceback.format_exc(limit=3)]
        row["expect"] = "NOT met"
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
        w.writerow(["" if r[c] is None else ("; ".join(r[c]) if isinstance(r[c], list) else r[c]) for c in COLUMNS])
    atomic_write_bytes(out / "batch.csv", buf.getvalue().encode())
