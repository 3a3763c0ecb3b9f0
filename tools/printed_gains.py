"""Each figure group of the paper's section VI flown with the gains and initial state the paper prints, beside
the bundled scenario (which docs/paper.md explains). Prints one Markdown table row per group. The printed runs use
eq. (10) and (14) as printed: no feed-forward, turn_speed 0.

    python tools/printed_gains.py          # rewrite the table in docs/paper.md
    python tools/printed_gains.py --check  # exit 1 when the committed table differs from a fresh run

tests/python/test_docs_numbers.py compares the committed table with a fresh run as tools/paper_table.py's.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import doc_blocks
import hpfvva
import paper_prose
from hpfvva.errors import ScenarioError

ROOT = Path(__file__).resolve().parent.parent / "scenarios" / "paper"
DOC = ROOT.parent.parent / "docs" / "paper.md"
START, END = "<!-- printed gains -->", "<!-- /printed gains -->"
PI = math.pi
# group: (scenario, printed K_u, K_lambda (None: the scenario's), printed initial state or None (as the scenario), note)
GROUPS = [
    ("14-20", "fig14-20-fixed-wing-line.toml", 1.0, 2.0, {"v": 0.0, "gamma": 0.0, "psi": PI / 4}, "printed"),
    ("14-20", "fig14-20-fixed-wing-line.toml", 1.0, 2.0, {"v": 0.1, "gamma": 0.0, "psi": PI / 4},
     "printed; v(0) = 0.1 as the scenario"),
    ("21-24", "fig21-24-antipodal.toml", 1.0, 2.0, None, "gains of 14-20 assumed (none printed)"),
    ("25-29", "fig25-29-spherical-target.toml", 1.0, 1.0, {"v": 0.0, "theta": PI / 2, "phi": PI / 2}, "printed"),
    ("30-33", "fig30-33-spherical-bounded.toml", 1.0, 1.0, {"v": 0.0, "theta": PI / 2, "phi": PI / 2},
     "printed (as 25-29)"),
    ("34-37", "fig34-37-spiral-search.toml", 1.0, 1.0, {"v": 0.0, "theta": PI / 2, "phi": PI / 2},
     "none printed: 25-29's assumed"),
    ("38-42", "fig38-42-spiral-noise.toml", 1.0, 1.0, {"v": 0.0, "theta": PI / 2, "phi": PI / 2},
     "none printed: 25-29's assumed"),
    ("43-45", "fig43-45-kinematic-vs-dynamic.toml", 1.0, 1.0, {"v": 0.0, "theta": PI / 4, "phi": PI / 4},
     "state printed, gains 25-29's assumed"),
    ("46", "fig46-matched-start.toml", 1.0, 1.0, {"v": 0.0, "theta": PI / 4, "phi": -0.225 * PI},
     "state printed, gains 25-29's assumed"),
    ("46", "fig46-matched-start.toml", None, None, {"v": 0.0, "theta": PI / 4, "phi": -0.225 * PI},
     "the scenario's gains, the printed state"),
    ("47-48", "fig47-48-underactuated.toml", 1.0, 1.0, {"v": 0.0, "theta": PI / 2, "phi": PI / 2},
     "printed (as 25-29)"),
]


def outcome(sc: hpfvva.Scenario | None, bundled: str | None = None) -> str:
    """The outcome of a changed copy `sc`, or of the bundled scenario `bundled` (its run shared with
    tools/paper_prose.py's cache)."""
    if bundled is not None:
        s = paper_prose.summary(bundled)
    else:
        try:
            hpfvva.translate.check(sc)
            s = hpfvva.run(sc).summary()
        except ScenarioError as exc:
            return f"refused: {str(exc).split(': ', 1)[-1]}"
    text = f"{s['status']}, final distance {s['final_distance']:.3g}"
    if s.get("min_separation") is not None:
        text += f", min separation {s['min_separation']:.3g}"
    if s["status"] == "failed":
        text += f" ({s['message'].split(' at t = ')[0]} at t = {float(s['t_final']):.3g})"
    return text


def table() -> str:
    lines = ["| figures | printed K_u, K_lambda | printed initial state | outcome as printed | scenario's gains |"
             " scenario's outcome |", "| --- | --- | --- | --- | --- | --- |"]
    for group, name, ku, kl, state, note in GROUPS:
        base = hpfvva.load_scenario(ROOT / name)
        printed = hpfvva.load_scenario(ROOT / name)
        for flight in printed.flights:
            if ku is not None:
                flight.controller.k_u, flight.controller.k_lambda = ku, kl
            if flight.controller.feed_forward is not None:
                flight.controller.feed_forward = False
            flight.controller.turn_speed = 0.0  # eq. (10) as printed (the default lifts a vehicle that can rest)
            if state is not None:
                flight.vehicle.state = dict(state)
        f0 = base.flights[0]
        shown = ", ".join(f"{k} = {v:.4g}" for k, v in (state or {}).items()) or "as the scenario"
        gains = f"{ku:g}, {kl:g}" if ku is not None else f"{f0.controller.k_u:g}, {f0.controller.k_lambda:g}"
        lines.append(f"| {group} | {gains} ({note}) | {shown} | {outcome(printed)} | "
                     f"{f0.controller.k_u:g}, {f0.controller.k_lambda:g} | {outcome(None, name)} |")
    return "\n".join(lines)


def main() -> int:
    fresh = table()
    if "--check" in sys.argv[1:]:
        import paper_table

        bad = paper_table.agree(doc_blocks.committed(DOC.read_text(), START, END), fresh)
        print("\n".join(bad))
        return 1 if bad else 0
    doc_blocks.write(DOC, START, END, fresh)
    return 0


if __name__ == "__main__":
    sys.exit(main())
