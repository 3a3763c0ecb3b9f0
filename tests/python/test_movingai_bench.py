"""Contract v3: `hpfvva bench movingai` on a MovingAI map and its .scen (instances from the benchmark itself), and
bench/ompl_compare.py's cell-exact motion validator against dense sampling."""

from __future__ import annotations

import csv
import json
import math
import sys

import numpy as np
import pytest
from conftest import ROOT
from hypothesis import given, settings
from hypothesis import strategies as st

MAPS = ROOT / "scenarios" / "maps"
MAP, SCEN = MAPS / "random-32-32-10.map", MAPS / "random-32-32-10-random-1.scen"


def test_bench_movingai_plans_every_instance_of_the_buckets_asked(cli, tmp_path):
    out = tmp_path / "b"
    r = cli("bench", "movingai", str(MAP), str(SCEN), "--buckets", "0:1", "-o", str(out), "--no-progress",
            "--jobs", "2")
    assert r.returncode == 0, r.stderr
    from hpfvva.scenario.maps import read_scen

    scen = read_scen(SCEN)
    want = [i for i, s in enumerate(scen) if s["bucket"] <= 1]
    with open(out / "movingai.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [int(row["instance"]) for row in rows] == want
    for row in rows:
        inst = scen[int(row["instance"])]
        assert float(row["optimal"]) == pytest.approx(inst["optimal"]) and int(row["bucket"]) == inst["bucket"]
        assert row["status"] == "reached"
        # the straight line is the shortest any route can be; the route never exceeds the path
        (sx, sy), (gx, gy) = inst["start"], inst["goal"]
        assert float(row["route_length"]) >= math.hypot(gx - sx, gy - sy) - 1e-9
        assert float(row["route_length"]) <= float(row["path_length"]) + 1e-9
        assert float(row["ratio"]) == pytest.approx(float(row["route_length"]) / inst["optimal"])
        # the route keeps the planner's default margin (half a diagonal of the 0.25-cell grid) from every occupied
        # cell, as geometry
        assert float(row["route_clearance"]) >= 0.125 * math.sqrt(2.0) * (1 - 1e-9)
    summary = json.loads((out / "movingai.json").read_text())
    assert [b["bucket"] for b in summary["buckets"]] == [0, 1]
    assert summary["buckets"][0]["instances"] == sum(s["bucket"] == 0 for s in scen)
    assert "ratio median" in r.stdout and f"{len(want)} instances, {len(want)} reached" in r.stdout


@pytest.mark.parametrize("args", [["--buckets", "3:1"], ["--buckets", "x"], ["--jobs", "0"],
                                  ["--resolution", "nan"]])
def test_bench_movingai_bad_options_are_one_line(cli, tmp_path, args):
    r = cli("bench", "movingai", str(MAP), str(SCEN), "-o", str(tmp_path / "b"), *args)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert not (tmp_path / "b").exists()


@settings(max_examples=80, deadline=None)
@given(a=st.tuples(st.floats(0.01, 31.99), st.floats(0.01, 31.99)),
       b=st.tuples(st.floats(0.01, 31.99), st.floats(0.01, 31.99)))
def test_the_ompl_motion_validator_agrees_with_dense_sampling(a, b):
    sys.path.insert(0, str(ROOT / "bench"))
    from hpfvva.scenario.maps import OCCUPIED, read_movingai
    from ompl_compare import cell_walk_free

    free = read_movingai(MAP, 1.0).state != OCCUPIED
    h = free.shape[0]
    n = int(math.ceil(math.dist(a, b) / 1e-3)) + 2
    t = np.linspace(0, 1, n)[:, None]
    pts = np.array(a) + t * (np.array(b) - np.array(a))
    cols, rows = np.floor(pts[:, 0]).astype(int), h - 1 - np.floor(pts[:, 1]).astype(int)
    sampled = bool(free[rows, cols].all())
    exact = cell_walk_free(free, a, b)
    if exact:
        assert sampled  # what the walk passes, every sample passes
    elif sampled:
        # the walk refuses what sampling passes only where the segment grazes a blocked cell's corner (closer to
        # it than the samples' spacing)
        blocked = np.argwhere(~free)  # (row, col) -> cell [col, col + 1] x [h - 1 - row, h - row]
        corners = np.concatenate([np.column_stack([blocked[:, 1] + dx, h - 1 - blocked[:, 0] + dy])
                                  for dx in (0, 1) for dy in (0, 1)]).astype(float)
        seg = np.array(b) - np.array(a)
        s = np.clip((corners - a) @ seg / max(seg @ seg, 1e-300), 0, 1)
        gap = np.linalg.norm(corners - (np.array(a) + s[:, None] * seg), axis=1)
        assert gap.min() <= 2e-3
