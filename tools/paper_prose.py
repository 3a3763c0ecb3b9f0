"""The numbers quoted in docs/paper.md's prose, written from fresh runs.

A measured number in the page is followed by a marker naming its measurement, `0.569<!--=fig45.dev_max-->`
(invisible once rendered); MEASURES below says how each is measured: a bundled paper scenario, or a copy of one
with the gains, start or world changed as the prose says.

    python tools/paper_prose.py          # rewrite every marked number in docs/paper.md
    python tools/paper_prose.py --check  # exit 1 when a committed number differs from a fresh run

tests/python/test_docs_numbers.py runs the check: a number agrees when it is within its measure's tolerance (2%
relative unless stated beside it), a word (a status) when it is equal; a marker without a measure, or a measure
the page does not quote, fails too."""

from __future__ import annotations

import functools
import math
import re
import sys
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import hpfvva
import numpy as np

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "paper.md"
PAPER = ROOT / "scenarios" / "paper"
PI = math.pi
MARK = re.compile(r"(-?\d+(?:\.\d+)?(?:e-?\d+)?|`[a-z_]+`)<!--=([\w.]+)-->")  # a number, or a `status`


@functools.cache
def flown(name: str, change: tuple = ()) -> Any:
    """A paper scenario flown as bundled, or with `change`: (("k", K), ("turn_speed", x), ("state", items),
    ("text", (old, new)))."""
    path = PAPER / name
    changes = dict(change)
    if "text" in changes:
        old, new = changes["text"]
        text = path.read_text()
        assert old in text, (name, old)
        with tempfile.TemporaryDirectory() as tmp:
            copy = Path(tmp) / name
            copy.write_text(text.replace(old, new))
            (Path(tmp) / "maps").symlink_to(PAPER / "maps")
            sc = hpfvva.load_scenario(copy)
            return hpfvva.run(sc)
    sc = hpfvva.load_scenario(path)
    for flight in sc.flights:
        if "k" in changes:
            flight.controller.k_u = flight.controller.k_lambda = changes["k"]
        if "turn_speed" in changes:
            flight.controller.turn_speed = changes["turn_speed"]
        if "state" in changes:
            flight.vehicle.state = dict(changes["state"])
    return hpfvva.run(sc)


def summary(name: str, *change: tuple) -> dict:
    return flown(name, tuple(change)).summary()


def final_controls(name: str) -> np.ndarray:
    return np.asarray(flown(name).runs[0].control[-1])


@dataclass(frozen=True)
class Measure:
    value: Callable[[], Any]
    fmt: str = ".3g"
    rel: float = 0.02
    abs: float = 1e-12


F14, F21, F21H = "fig14-20-fixed-wing-line.toml", "fig21-24-antipodal.toml", "fig21-24-head-on.toml"
F25, F25P, F30 = "fig25-29-spherical-target.toml", "fig25-29-printed-stalls.toml", "fig30-33-spherical-bounded.toml"
F34, F38, F45 = "fig34-37-spiral-search.toml", "fig38-42-spiral-noise.toml", "fig43-45-kinematic-vs-dynamic.toml"
F46, F47 = "fig46-matched-start.toml", "fig47-48-underactuated.toml"
PRINTED_46 = ("state", (("v", 0.0), ("theta", PI / 4), ("phi", -0.225 * PI)))


def _dev(s: dict, k: str) -> float:
    return s["field"]["kinematic_deviation"][k]


def _confined(s: dict) -> float:
    return float(re.search(r"confined within ([\d.e+-]+)", s["message"]).group(1))


def _sweep() -> list[dict]:
    sc = hpfvva.load_scenario(PAPER / F38)
    out = []
    for seed in range(100):
        sc.simulation.noise.seed = seed
        out.append(hpfvva.run(sc).summary())
    return out


_sweep_cached = functools.lru_cache(maxsize=None)(_sweep)

MEASURES: dict[str, Measure] = {
    "fig14.ep0": Measure(lambda: summary(F14)["errors"]["E_P_initial"], ".2g"),
    # E_P at t = 60 lies at the rounding floor (1e-26 to 1e-22 by platform): agrees below 1e-20.
    "fig14.ep1": Measure(lambda: summary(F14)["errors"]["E_P_final"], ".0e", rel=0.0, abs=1e-20),
    "fig21.sep": Measure(lambda: summary(F21)["min_separation"]),
    "fig21.arrival": Measure(lambda: summary(F21)["arrival_time"]),
    "fig21.narrow_left": Measure(lambda: summary(F21, ("text", ("lower = [-5.0,", "lower = [-3.0,")))[
        "vehicles"]["b"]["t_final"]),
    "fig21.narrow_status": Measure(lambda: summary(F21, ("text", ("lower = [-5.0,", "lower = [-3.0,")))[
        "vehicles"]["b"]["status"]),
    "fig21h.sep": Measure(lambda: summary(F21H)["min_separation"]),
    "fig25p.dist": Measure(lambda: summary(F25P)["final_distance"], ".2f"),
    "fig25p.status": Measure(lambda: summary(F25P)["status"]),
    "fig25k2.dist": Measure(lambda: summary(F25P, ("k", 2.0))["final_distance"]),
    "fig25k2.status": Measure(lambda: summary(F25P, ("k", 2.0))["status"]),
    "fig25.dist": Measure(lambda: summary(F25)["final_distance"]),
    "fig25.reverse": Measure(lambda: summary(F25)["reverse_seconds"], ".2g"),
    "fig30.dist": Measure(lambda: summary(F30)["final_distance"]),
    "fig30.switches": Measure(lambda: summary(F30)["barrier"]["switches"], "d", rel=0.0, abs=0.5),
    "fig30.held_inward": Measure(lambda: summary(F30)["barrier"]["held_inward_seconds"], "g", rel=0.0),
    "fig30.u_end": Measure(lambda: float(np.max(np.abs(final_controls(F30)))), ".3g", abs=2e-3),
    "fig34.dist": Measure(lambda: summary(F34)["final_distance"], ".2g"),
    "fig38.dist": Measure(lambda: summary(F38)["final_distance"], ".2g"),
    "fig38.sweep_converged": Measure(lambda: sum(s["status"] == "converged" for s in _sweep_cached()), "d",
                                     rel=0.0, abs=0.5),
    "fig38.sweep_worst": Measure(lambda: max(s["final_distance"] for s in _sweep_cached()), ".2g"),
    "fig45.dev_max": Measure(lambda: _dev(summary(F45), "max")),
    "fig45.dev_mean": Measure(lambda: _dev(summary(F45), "mean")),
    "fig45.k5_max": Measure(lambda: _dev(summary(F45, ("k", 5.0)), "max")),
    "fig46.dev_max": Measure(lambda: _dev(summary(F46), "max")),
    "fig46.dev_mean": Measure(lambda: _dev(summary(F46), "mean")),
    "fig46.k5_max": Measure(lambda: _dev(summary(F46, ("k", 5.0)), "max")),
    "fig46p.dev_max": Measure(lambda: _dev(summary(F46, PRINTED_46), "max")),
    "fig46p.dev_mean": Measure(lambda: _dev(summary(F46, PRINTED_46), "mean")),
    "fig46p.status": Measure(lambda: summary(F46, PRINTED_46)["status"]),
    "fig46p0.dev_max": Measure(lambda: _dev(summary(F46, PRINTED_46, ("turn_speed", 0.0)), "max")),
    "fig46p0.dev_mean": Measure(lambda: _dev(summary(F46, PRINTED_46, ("turn_speed", 0.0)), "mean")),
    "fig46p0.status": Measure(lambda: summary(F46, PRINTED_46, ("turn_speed", 0.0))["status"]),
    "fig46p0.dist": Measure(lambda: summary(F46, PRINTED_46, ("turn_speed", 0.0))["final_distance"], ".2g"),
    "fig47.speed": Measure(lambda: summary(F47)["final_speed"]),
    "fig47.confined": Measure(lambda: _confined(summary(F47))),
    "fig47.dist": Measure(lambda: summary(F47)["final_distance"]),
}


def text_of(key: str, value: Any) -> str:
    if isinstance(value, str):
        return f"`{value}`"
    fmt = MEASURES[key].fmt
    return format(int(round(value)), "d") if fmt == "d" else format(value, fmt)


def marked(text: str) -> list[tuple[str, str]]:
    """(committed text, measure) for every marker of the page."""
    return [(m.group(1), m.group(2)) for m in MARK.finditer(text)]


def fresh(keys: set[str]) -> dict[str, Any]:
    return {k: MEASURES[k].value() for k in sorted(keys)}


def disagree(text: str, values: dict[str, Any]) -> list[str]:
    """What the committed page says that a fresh run does not (within each measure's tolerance)."""
    bad = []
    found = marked(text)
    keys = {k for _, k in found}
    bad += [f"marker {k!r} has no measure in tools/paper_prose.py" for k in sorted(keys - set(MEASURES))]
    bad += [f"measure {k!r} is quoted nowhere in docs/paper.md" for k in sorted(set(MEASURES) - keys)]
    for said, key in found:
        if key not in values:
            continue
        now = values[key]
        if isinstance(now, str) or said.startswith("`"):
            ok = said == f"`{now}`"
        else:
            m = MEASURES[key]
            ok = bool(np.isclose(float(said), float(now), rtol=m.rel, atol=m.abs))
        if not ok:
            bad.append(f"{key}: docs/paper.md says {said}, a fresh run gives {text_of(key, now)}")
    return bad


def rewrite(text: str, values: dict[str, Any]) -> str:
    return MARK.sub(lambda m: f"{text_of(m.group(2), values[m.group(2)])}<!--={m.group(2)}-->", text)


def main() -> int:
    text = DOC.read_text()
    values = fresh({k for _, k in marked(text)} & set(MEASURES))
    if "--check" in sys.argv[1:]:
        bad = disagree(text, values)
        print("\n".join(bad))
        return 1 if bad else 0
    new = rewrite(text, values)
    tmp = DOC.with_suffix(".md.tmp")
    tmp.write_text(new)
    tmp.replace(DOC)
    return 0


if __name__ == "__main__":
    sys.exit(main())
