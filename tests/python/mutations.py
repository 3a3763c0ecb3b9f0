"""Mutations of the bundled scenarios, as a user's mistakes would make them: keys deleted, retyped, set to
extremes, misspelt; names and file paths altered. Shared by the in-suite fuzz test (hypothesis) and the
longer run of tools/fuzz_scenarios.py."""

from __future__ import annotations

import copy
import math
import tomllib
from pathlib import Path
from typing import Any

from hypothesis import strategies as st

ROOT = Path(__file__).resolve().parents[2]
# Bundled scenarios that run in well under a second: the fuzz cost is in the runs that pass validation.
FAST = ["paper/fig25-29-spherical-target.toml", "paper/fig14-20-fixed-wing-line.toml", "weighted-detour.toml",
        "maze-2d.toml", "paper/fig30-33-spherical-bounded.toml", "paper/fig47-48-underactuated.toml",
        "wind/crosswind-line.toml"]

EXTREMES: list[Any] = [0, -1, 1, 0.0, -0.0, 1e-300, 5e-324, 1e308, -1e308, 2**80, -(2**63), 1e-9, 1e9, "", "x",
                       "x" * 300, True, [], [1.0], [[], [], []], {}, {"a": 1.0}, "../../../escaped", "/abs/path",
                       "$\\frac$", "nan"]
NAMES = ["../x", "/abs/path", "a/b", "$\\frac$", "x" * 300, "", ".hidden", "ok-name", "spaces in it", "ünï"]


def leaves(doc: Any, prefix: tuple = ()) -> list[tuple]:
    """Paths (tuples of keys and indices) to every value in a TOML document."""
    out = []
    if isinstance(doc, dict):
        for k, v in doc.items():
            out.append(prefix + (k,))
            out += leaves(v, prefix + (k,))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            out.append(prefix + (i,))
            out += leaves(v, prefix + (i,))
    return out


def _parent(doc: Any, path: tuple) -> tuple[Any, Any]:
    for k in path[:-1]:
        doc = doc[k]
    return doc, path[-1]


def mutate(doc: dict, path: tuple, action: str, value: Any) -> dict:
    doc = copy.deepcopy(doc)
    parent, key = _parent(doc, path)
    if action == "delete":
        del parent[key]
    elif action == "set":
        parent[key] = value
    elif action == "scale" and isinstance(parent[key], (int, float)) and not isinstance(parent[key], bool):
        parent[key] = parent[key] * value if math.isfinite(parent[key] * value) else value
    elif action == "rename" and isinstance(parent, dict):
        parent[str(key)[:-1] + "q" if str(key) else "q"] = parent.pop(key)
    elif action == "name":
        doc["name"] = value
    elif action == "unknown" and isinstance(parent, dict):
        parent[value if isinstance(value, str) else "unknown_key"] = 1.0
    return doc


@st.composite
def mutated_scenarios(draw) -> tuple[str, dict]:
    """(base scenario file, mutated document)."""
    base = draw(st.sampled_from(FAST))
    doc = tomllib.loads((ROOT / "scenarios" / base).read_text())
    n = draw(st.integers(1, 3))
    for _ in range(n):
        paths = leaves(doc)
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        action = draw(st.sampled_from(["delete", "set", "set", "scale", "rename", "name", "unknown"]))
        value = draw(st.sampled_from(NAMES if action == "name" else
                                     [1e-12, 1e12, -1.0, 0.0, 1e300] if action == "scale" else EXTREMES))
        doc = mutate(doc, path, action, value)
    return base, doc


def write(doc: dict, folder: Path, base: str) -> Path:
    """The document as a scenario file in folder, its relative files (images) resolving as the original's."""
    import tomli_w

    src = ROOT / "scenarios" / base
    for ob in (doc.get("world") or {}).get("obstacles", []) if isinstance(doc.get("world"), dict) else []:
        if isinstance(ob, dict) and isinstance(ob.get("file"), str) and not ob["file"].startswith("/"):
            ob["file"] = str((src.parent / ob["file"]).resolve())
    field = doc.get("field")
    if isinstance(field, dict) and isinstance(field.get("fitness"), str) and not field["fitness"].startswith("/"):
        field["fitness"] = str((src.parent / field["fitness"]).resolve())
    path = folder / "fuzz.toml"
    try:
        path.write_text(tomli_w.dumps(doc))
    except (TypeError, ValueError):  # not expressible in TOML (None and the like): the file as it stands
        path.write_text(src.read_text())
    return path
