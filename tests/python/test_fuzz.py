"""Property-based fuzzing of the command line on mutated bundled scenarios: whatever the input, the exit
status is 0, 1 or 2; bad input is one line naming the file; no traceback; nothing is written outside OUT, and
an exit 2 writes nothing at all. (tools/fuzz_scenarios.py runs the same mutations longer, in processes.)"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from hpfvva.cli.main import cli
from hypothesis import HealthCheck, given, seed, settings
from mutations import mutated_scenarios, write

# 150 examples in SHARDS tests of their own, each with its own fixed seed (repeatable, and spread over the
# cores by pytest-xdist; one test of 150 examples would run on one core).
SHARDS = 10
EXAMPLES = 150


@pytest.mark.parametrize("shard", range(SHARDS))
def test_every_mutation_keeps_the_exit_status_contract(tmp_path_factory, shard):
    @seed(20261221 + shard)
    @settings(max_examples=EXAMPLES // SHARDS, deadline=None, database=None,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
    @given(case=mutated_scenarios())
    def check(case):
        _check(tmp_path_factory, case)

    check()


def _check(tmp_path_factory, case):
    base, doc = case
    work = tmp_path_factory.mktemp("fuzz")
    path = write(doc, work, base)
    out = work / "out"
    command = "plan" if doc.get("command") == "plan" else "run"
    cwd = os.getcwd()
    os.chdir(work)
    try:
        res = CliRunner().invoke(cli, [command, str(path), "-o", str(out), "--no-plots"])
    finally:
        os.chdir(cwd)
    assert res.exception is None or isinstance(res.exception, SystemExit), (res.exception, res.output)
    assert res.exit_code in (0, 1, 2), res.output
    assert "Traceback" not in res.output
    if res.exit_code == 2:
        lines = res.stderr.strip().splitlines()
        assert len(lines) == 1 and str(path) in lines[0], res.stderr
        assert not out.exists()
    written = {p.name for p in work.iterdir()}
    assert written <= {"fuzz.toml", "out"}, written  # nothing beside OUT, not even a temporary
    if out.exists():
        for csv in Path(out).glob("*.csv"):
            data = np.loadtxt(csv, delimiter=",", skiprows=1, ndmin=2)
            assert np.all(np.isfinite(data)), csv
        text = (out / "summary.json").read_text()
        assert "NaN" not in text and "Infinity" not in text
        assert math.isfinite(len(text))
