"""docs/controller.md's table of `turn_speed` on the pitfall-4 start (docs/paper.md, pitfall 4), from fresh runs.

    python tools/turn_speed_table.py          # rewrite the table in docs/controller.md
    python tools/turn_speed_table.py --check  # exit 1 when the committed table differs from a fresh run

tests/python/test_docs_numbers.py runs the check: statuses equal, distances and times within 2% (rounding to three
figures in the table)."""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import doc_blocks
import hpfvva

DOC = Path(__file__).resolve().parent.parent / "docs" / "controller.md"
START, END = "<!-- turn_speed table -->", "<!-- /turn_speed table -->"
SCENARIO = """
[field]
type = "attractor"
target = [2.0, 2.0, 2.0]
slow_radius = 1.0
[vehicle]
model = "spherical"
position = [0.0, 0.0, 0.0]
state = { v = 0.0, theta = 1.5707963267948966, phi = 1.5707963267948966 }
[controller]
k_u = 1.0
k_lambda = 1.0
[simulation]
t_end = 60.0
output_dt = 0.1
"""
VALUES = [0.0, 0.2, 0.5, 1.0, None]  # None: the default


def rows() -> list[tuple[str, str, float, float | None]]:
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "pitfall4.toml"
        path.write_text(SCENARIO)
        for ts in VALUES:
            sc = hpfvva.load_scenario(path)
            sc.controller.turn_speed = ts
            s = hpfvva.run(sc).summary()
            label = f"{ts:g}" if ts is not None else f"default ({s['controller']['turn_speed']:g})"
            out.append((label, s["status"], s["final_distance"], s["arrival_time"]))
    return out


def table(values: list[tuple[str, str, float, float | None]]) -> str:
    lines = ["| turn_speed | status | final distance | arrival time |", "| --- | --- | --- | --- |"]
    for label, status, dist, arrival in values:
        if label == "0":
            label = "0 (eq. 10)"
        lines.append(f"| {label} | {status} | {dist:.3g} | {'never' if arrival is None else f'{arrival:.3g}'} |")
    return "\n".join(lines)


def committed(text: str) -> str:
    return doc_blocks.committed(text, START, END)


def parse(block: str) -> list[tuple[str, str, float, float | None]]:
    out = []
    for line in block.splitlines()[2:]:
        cells = [c.strip() for c in line.strip("|").split("|")]
        out.append((cells[0], cells[1], float(cells[2]), None if cells[3] == "never" else float(cells[3])))
    return out


def main() -> int:
    text = DOC.read_text()
    fresh = table(rows())
    if "--check" in sys.argv[1:]:
        return 0 if fresh == committed(text) else 1
    doc_blocks.write(DOC, START, END, fresh)
    return 0


if __name__ == "__main__":
    sys.exit(main())
