"""Issue 10: fields with no false sinks. Random worlds (boxes and disks; one-way regions of random direction and
size, eq. (3); fitness regions, eq. (4)), 2-D and 3-D, and many random starts on each: every start connected to
the goal reaches it along the kinematic path of eq. (2), and every other is reported unreachable at once
(no integration). Connectivity is decided here, independently of the planner: nodes within the obstacle margin
of a shape (computed with numpy from the shapes as given) are blocked, and the goal's component is found
with scipy.ndimage.label over the 4- (6-) neighbour graph."""

from __future__ import annotations

import math
import os

import hpfvva
import numpy as np
import pytest
from hpfvva import _core, translate
from hpfvva.scenario import parse_scenario
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy import ndimage

EXAMPLES = int(os.environ.get("HPFVVA_PROPERTY_EXAMPLES", "5"))
STARTS = int(os.environ.get("HPFVVA_PROPERTY_STARTS", "200"))
SPACING = 0.1
SIZE = {2: 4.0, 3: 2.0}


def _distance_to_box(x: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    d = np.maximum(np.maximum(lo - x, x - hi), 0.0)
    return np.linalg.norm(d, axis=-1)


def _blocked(nodes: np.ndarray, shapes: list[dict], margin: float) -> np.ndarray:
    out = np.zeros(nodes.shape[:-1], dtype=bool)
    for s in shapes:
        if s["shape"] == "box":
            out |= _distance_to_box(nodes, np.array(s["min"]), np.array(s["max"])) <= margin
        else:
            out |= np.linalg.norm(nodes - np.array(s["center"]), axis=-1) <= s["radius"] + margin
    return out


@st.composite
def worlds(draw, dims: int, kind: str) -> dict:
    size = SIZE[dims]
    coord = st.floats(0.05 * size, 0.95 * size, allow_nan=False)
    shapes = []
    for _ in range(draw(st.integers(1, 4))):
        c = np.array([draw(coord) for _ in range(dims)])
        if draw(st.booleans()):
            half = np.array([draw(st.floats(0.03 * size, 0.2 * size)) for _ in range(dims)])
            shapes.append({"shape": "box", "min": (c - half).tolist(), "max": (c + half).tolist()})
        else:
            shapes.append({"shape": "sphere", "center": c.tolist(), "radius": draw(st.floats(0.04 * size, 0.2 * size))})
    goal = [draw(coord) for _ in range(dims)]
    margin = 0.5 * SPACING * math.sqrt(dims)
    shapes = [s for s in shapes if not _blocked(np.array(goal)[None], [s], margin + 0.3)[0]]  # keep the goal clear
    if not shapes:  # eq. (1) with a zero-flux boundary needs a Dirichlet V = 1 somewhere: a small disk far away
        far = [0.1 * size if g > 0.5 * size else 0.9 * size for g in goal]
        shapes.append({"shape": "sphere", "center": far, "radius": 0.05 * size})
    field: dict = {"type": {"one-way": "directional", "harmonic": "harmonic", "weighted": "weighted"}[kind],
                   "goal": goal, "goal_radius": 0.2}
    regions = []
    for _ in range(draw(st.integers(1, 3)) if kind != "harmonic" else 0):
        lo = np.array([draw(st.floats(0.0, 0.7 * size)) for _ in range(dims)])
        ext = np.array([draw(st.floats(0.1 * size, 0.5 * size)) for _ in range(dims)])
        region = {"shape": "box", "min": lo.tolist(), "max": np.minimum(lo + ext, size).tolist()}
        if kind == "one-way":
            angle = draw(st.floats(0, 2 * math.pi))
            tilt = draw(st.floats(-1.0, 1.0)) if dims == 3 else 0.0
            region["direction"] = [math.cos(angle), math.sin(angle)] + ([tilt] if dims == 3 else [])
        else:
            region["value"] = draw(st.floats(0.05, 1.0))
        regions.append(region)
    if kind == "one-way":
        field.update({"regions": regions, "sigma_forward": 1.0, "sigma_backward": draw(st.sampled_from([0.01, 0.1]))})
    elif kind == "weighted":
        field.update({"fitness_regions": regions, "default_fitness": 1.0, "start_radius": 0.15})
    return {"world": {"dims": dims, "lower": [0.0] * dims, "upper": [size] * dims, "resolution": SPACING,
                      "boundary": "open", "obstacles": shapes},
            "field": field, "seed": draw(st.integers(0, 2**31 - 1))}


def _scenario(raw: dict, start: list[float]) -> hpfvva.Scenario:
    doc = {"name": "property", "command": "plan", "world": raw["world"], "field": raw["field"],
           "vehicle": {"model": "spherical", "position": [*start, 0.0][:3]}}
    return parse_scenario(doc, __import__("pathlib").Path("property.toml"))


def _oracle(raw: dict) -> tuple[np.ndarray, np.ndarray, float]:
    """Node coordinates (shape (n,)*dims + (dims,)) and the goal-connected mask, from the shapes alone."""
    dims, size = raw["world"]["dims"], raw["world"]["upper"][0]
    n = round(size / SPACING) + 1
    axes = [np.linspace(0.0, size, n)] * dims
    nodes = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
    margin = 0.5 * SPACING * math.sqrt(dims)
    free = ~_blocked(nodes, raw["world"]["obstacles"], margin)
    labels, _ = ndimage.label(free)
    goal_nodes = (np.linalg.norm(nodes - np.array(raw["field"]["goal"]), axis=-1) <= raw["field"]["goal_radius"]) & free
    connected = np.isin(labels, np.unique(labels[goal_nodes])) & free & (labels > 0)
    return nodes, connected, margin


def _start_connected(p: np.ndarray, connected: np.ndarray, size: float) -> bool:
    i0 = np.clip(np.floor(p / SPACING).astype(int), 0, connected.shape[0] - 2)
    for corner in np.ndindex(*(2,) * len(p)):
        if connected[tuple(i0 + np.array(corner))]:
            return True
    return False


def _starts(raw: dict, rng: np.random.Generator, count: int) -> list[np.ndarray]:
    """Random starts at least a cell clear of every obstacle's margin and outside the goal region."""
    dims, size = raw["world"]["dims"], raw["world"]["upper"][0]
    margin = 0.5 * SPACING * math.sqrt(dims)
    out = []
    while len(out) < count:
        p = rng.uniform(0.05 * size, 0.95 * size, size=dims)
        if _blocked(p[None], raw["world"]["obstacles"], margin + SPACING)[0]:
            continue
        if np.linalg.norm(p - np.array(raw["field"]["goal"])) <= raw["field"]["goal_radius"] + SPACING:
            continue
        out.append(p)
    return out


def _goal_clear(raw: dict) -> bool:
    dims = raw["world"]["dims"]
    margin = 0.5 * SPACING * math.sqrt(dims)
    return not _blocked(np.array(raw["field"]["goal"])[None], raw["world"]["obstacles"], margin + 0.3)[0]


def _check_world(raw: dict) -> tuple[int, int]:
    """(connected starts that reached the goal, cut-off starts reported unreachable)."""
    if not _goal_clear(raw):
        return 0, 0
    rng = np.random.default_rng(raw["seed"])
    _, connected, _ = _oracle(raw)
    size = raw["world"]["upper"][0]
    weighted = raw["field"]["type"] == "weighted"
    count = STARTS if raw["world"]["dims"] == 2 else STARTS // 3  # 3-D paths cost ~3x as much to trace
    starts = _starts(raw, rng, count if not weighted else max(10, count // 10))
    sc = _scenario(raw, list(starts[0]))
    translate.check(sc)
    st_ = translate.planner_settings(sc, sc.flights[0])
    base = _core.planner.plan(st_)
    counts = [0, 0]
    for p in starts:
        expect = _start_connected(p, connected, size)
        counts[0 if expect else 1] += 1
        if weighted:
            sc = _scenario(raw, list(p))
            res = _core.planner.plan(translate.planner_settings(sc, sc.flights[0]))
            path, status = res.path, res.status.name
        else:
            path = _core.planner.path_from(st_, base, [*p, 0.0][:3] if len(p) == 2 else list(p))
            status = "reached" if path.status.name == "reached" else "not_reached"
        where = f"start {np.round(p, 4).tolist()} in {raw}"
        if expect:
            assert status == "reached", f"{path.status.name}: {path.message}; {where}"
            assert path.min_clearance >= 0.0, where
        else:
            assert path.status.name == "unreachable" and path.steps == 0, f"{path.status.name}; {where}"
    return counts[0], counts[1]


COMMON = {"deadline": None, "derandomize": True,
          "suppress_health_check": [HealthCheck.too_slow, HealthCheck.filter_too_much, HealthCheck.data_too_large]}


@pytest.mark.parametrize("dims", [2, 3])
@pytest.mark.parametrize("kind", ["harmonic", "one-way", "weighted"])
def test_every_connected_start_reaches_the_goal_and_no_other_is_traced(dims, kind):
    totals = [0, 0, 0]

    @settings(max_examples=EXAMPLES, **COMMON)
    @given(worlds(dims, kind))
    def check(raw):
        reached, cut_off = _check_world(raw)
        totals[0] += reached
        totals[1] += cut_off
        totals[2] += reached + cut_off > 0

    check()
    # the property was exercised: worlds checked, and starts of the kind that must reach the goal
    assert totals[2] >= EXAMPLES // 2 and totals[0] >= 10 * totals[2]
