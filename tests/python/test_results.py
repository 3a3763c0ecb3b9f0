"""The public API's results are typed Python data (hpfvva.results), never the core's structs: every value
reachable from Plan.result and Run.result is a dataclass, a number, a string or a read-only array, and the
values are the core's own (compared with the core's result of the same run)."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from types import MappingProxyType

import hpfvva
import numpy as np
import pytest
from hpfvva import results

PLAN = """
[world]
dims = 2
lower = [0.0, 0.0]
upper = [4.0, 3.0]
resolution = 0.1
[[world.obstacles]]
shape = "sphere"
center = [2.0, 1.5]
radius = 0.5
[field]
type = "harmonic"
goal = [3.5, 1.5]
[vehicle]
model = "spherical"
position = [0.5, 1.4, 0.0]
[simulation]
t_end = 3.0
"""


def _walk(value, where):
    if dataclasses.is_dataclass(value):
        for f in dataclasses.fields(value):
            yield from _walk(getattr(value, f.name), f"{where}.{f.name}")
    elif isinstance(value, Mapping):  # a plant's own columns: a read-only mapping of read-only arrays
        assert isinstance(value, MappingProxyType), f"{where} is a mutable mapping"
        for k, v in value.items():
            yield from _walk(v, f"{where}[{k!r}]")
    else:
        yield where, value


def _plain(result):
    for where, v in _walk(result, "result"):
        assert not type(v).__module__.startswith("hpfvva._core"), f"{where} is a core object: {type(v)}"
        assert isinstance(v, (bool, int, float, str, np.ndarray)), f"{where}: {type(v)}"
        if isinstance(v, np.ndarray):
            assert not v.flags.writeable, f"{where} is writeable"


@pytest.fixture(scope="module")
def scenario(tmp_path_factory):
    path = tmp_path_factory.mktemp("typed") / "s.toml"
    path.write_text(PLAN)
    return hpfvva.load_scenario(path)


def test_plan_result_is_typed(scenario):
    p = hpfvva.plan(scenario)
    assert isinstance(p.result, results.PlanResult)
    _plain(p.result)
    assert p.result.status == "reached" and p.status == "reached" and p.result.problem == "harmonic"
    assert p.result.solver.method in ("direct", "multigrid")
    core = hpfvva._core.planner.plan(p.settings)
    assert p.result.path.length == core.path.length and p.result.nodes.cells == core.nodes.cells
    np.testing.assert_array_equal(p.result.points, np.asarray(core.points))


def test_run_result_is_typed(scenario):
    r = hpfvva.run(scenario)
    run = r.runs[0]
    assert isinstance(run.result, results.SimulationResult)
    _plain(run.result)
    assert run.result.end == "completed" and isinstance(run.result.barrier, results.Barrier)
    assert run.result.rows.shape == (len(run.t), run.rows.shape[1])
    assert run.result.integrator.steps > 0
    assert run.summary_fields["final_distance"] == float(run.result.distance[-1])
