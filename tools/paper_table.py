"""docs/paper.md's table of the bundled paper scenarios, written from fresh runs.

    python tools/paper_table.py          # rewrite the table in docs/paper.md
    python tools/paper_table.py --check  # exit 1 when the committed table differs from a fresh run

tests/python/test_docs_numbers.py compares the committed table with a fresh run: the statuses exactly, every number
to 2% or 1e-12 (the table rounds to three figures)."""

from __future__ import annotations

import re
import sys
from pathlib import Path

import doc_blocks
import numpy as np
import paper_prose

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "paper.md"
PAPER = ROOT / "scenarios" / "paper"
START, END = "<!-- paper table -->", "<!-- /paper table -->"


def _run(name: str) -> dict:
    # The runs tools/paper_prose.py also measures: one cache, so a check of both flies each scenario once.
    return paper_prose.summary(name)


def _g(x: float) -> str:
    return f"{x:.3g}"


def rows() -> list[tuple[str, str, str, str]]:
    out = []
    s = _run("fig14-20-fixed-wing-line.toml")
    out.append(("14-20", "`fig14-20-fixed-wing-line.toml`", s["status"],
                f"distance to the line {_g(s['final_distance'])} at t = {s['t_final']:g}, speed "
                f"{s['final_speed']:.4f}"))
    a, h = _run("fig21-24-antipodal.toml"), _run("fig21-24-head-on.toml")
    out.append(("21-24", "`fig21-24-antipodal.toml`, `fig21-24-head-on.toml`",
                f"{a['status']} and {h['status']} (at `a`'s arrival, t = {_g(a['arrival_time'])} and "
                f"{_g(h['arrival_time'])})",
                f"min separation {_g(a['min_separation'])} and {_g(h['min_separation'])} (radii sum 1.5), "
                f"{a['replanning']['a']['replans']} and {h['replanning']['a']['replans']} replans on "
                f"{a['replanning']['a']['symbolic_analyses']} symbolic analysis"))
    s = _run("fig25-29-spherical-target.toml")
    out.append(("25-29", "`fig25-29-spherical-target.toml`", s["status"], f"{_g(s['final_distance'])} from the target"))
    s = _run("fig25-29-printed-stalls.toml")
    out.append(("25-29 as printed", "`fig25-29-printed-stalls.toml`", s["status"],
                f"parks {_g(s['final_distance'])} from the target at speed {_g(s['final_speed'])}"))
    s = _run("fig30-33-spherical-bounded.toml")
    out.append(("30-33", "`fig30-33-spherical-bounded.toml`", s["status"],
                f"{_g(s['final_distance'])} from the target, max abs u = {_g(max(s['max_abs_control'].values()))}, "
                f"eq. (45) {'held' if s['barrier']['eq45_condition_held'] else 'not held'}, held inward "
                f"{_g(s['barrier']['held_inward_seconds'])} s"))
    s = _run("fig34-37-spiral-search.toml")
    out.append(("34-37", "`fig34-37-spiral-search.toml`", f"{s['status']} (altitude)",
                f"altitude error {_g(s['final_distance'])}, max abs u = {_g(max(s['max_abs_control'].values()))}"))
    s = _run("fig38-42-spiral-noise.toml")
    out.append(("38-42", "`fig38-42-spiral-noise.toml`", f"{s['status']} (altitude)",
                f"altitude error {_g(s['final_distance'])} with noise std 0.05, held inward "
                f"{_g(s['barrier']['held_inward_seconds'])} s"))
    for fig, name in (("43-45", "fig43-45-kinematic-vs-dynamic.toml"), ("46", "fig46-matched-start.toml")):
        s = _run(name)
        dev = s["field"]["kinematic_deviation"]
        out.append((fig, f"`{name}`", s["status"], f"deviation from the kinematic path: max {_g(dev['max'])}, mean "
                                                    f"{_g(dev['mean'])}"))
    s = _run("fig47-48-underactuated.toml")
    out.append(("47-48", "`fig47-48-underactuated.toml`", s["status"],
                f"moving at {_g(s['final_speed'])}, {_g(s['final_distance'])} from the target"))
    return out


def table(values: list[tuple[str, str, str, str]]) -> str:
    lines = ["| figures | scenario | status | key figures |", "| --- | --- | --- | --- |"]
    lines += [f"| {a} | {b} | {c} | {d} |" for a, b, c, d in values]
    return "\n".join(lines)


def committed(text: str) -> str:
    return doc_blocks.committed(text, START, END)


NUMBER = re.compile(r"-?\d+(?:\.\d+)?(?:e-?\d+)?")


def numbers(line: str) -> list[float]:
    return [float(x) for x in NUMBER.findall(line)]


def agree(doc: str, fresh: str) -> list[str]:
    """The rows where the committed table and a fresh one disagree: words differ, or a number beyond 2% (or 1e-12)."""
    bad = []
    for d, f in zip(doc.splitlines(), fresh.splitlines(), strict=True):
        if NUMBER.sub("#", d) != NUMBER.sub("#", f):
            bad.append(f"{d}\n  fresh: {f}")
            continue
        for x, y in zip(numbers(d), numbers(f), strict=True):
            if not np.isclose(x, y, rtol=0.02, atol=1e-12):
                bad.append(f"{d}\n  fresh: {f}")
                break
    return bad


def main() -> int:
    text = DOC.read_text()
    fresh = table(rows())
    if "--check" in sys.argv[1:]:
        return 1 if agree(committed(text), fresh) else 0
    doc_blocks.write(DOC, START, END, fresh)
    return 0


if __name__ == "__main__":
    sys.exit(main())
