"""Issue 15: the same answer whatever the BLAS thread count (a Dask worker starts with one)."""

from __future__ import annotations

import json
import os
import subprocess

from conftest import SCENARIOS, hpfvva_exe

TIMINGS = {"wall_seconds", "solve_seconds", "timings", "seconds", "replanning", "peak_memory_mib"}  # measurements


def _strip(d):
    if isinstance(d, dict):
        return {k: _strip(v) for k, v in d.items() if k not in TIMINGS}
    if isinstance(d, list):
        return [_strip(x) for x in d]
    return d


# One of each kind of solve and flight where BLAS threads act: CHOLMOD's supernodal factor in 2-D and 3-D, eq. (3)
# and (4), two vehicles (the regression in test.sh flies the rest).
PICKED = ["one-way-band", "weighted-detour", "quickstart", "paper/fig21-24-head-on"]


def test_the_bundled_batch_is_the_same_with_one_and_two_blas_threads(tmp_path):
    outs = {}
    picked = [str(SCENARIOS / f"{name}.toml") for name in PICKED]
    for n in (1, 2):
        out = tmp_path / f"threads-{n}"
        env = dict(os.environ, OPENBLAS_NUM_THREADS=str(n), OMP_NUM_THREADS=str(n))
        res = subprocess.run([hpfvva_exe(), "batch", *picked, "--no-plots", "-o", str(out), "--jobs", "2"],
                             capture_output=True, text=True, env=env, timeout=900)
        assert res.returncode == 0, res.stderr
        outs[n] = out
    files = sorted(p.relative_to(outs[1]) for p in outs[1].rglob("*") if p.is_file())
    assert files == sorted(p.relative_to(outs[2]) for p in outs[2].rglob("*") if p.is_file())
    compared = 0
    for rel in files:
        a, b = outs[1] / rel, outs[2] / rel
        if rel.suffix == ".json":
            assert _strip(json.loads(a.read_text())) == _strip(json.loads(b.read_text())), rel
        elif rel.name == "batch.csv":
            continue  # its seconds column; batch.json holds the same rows
        else:  # csv and npz: byte for byte
            assert a.read_bytes() == b.read_bytes(), rel
        compared += 1
    assert compared >= 5 * len(PICKED)  # every table of every run (summary, trajectories, fields), not a few


MIRRORED = """
name = "mirror"
[world]
dims = 2
lower = [0.0, 0.0]
upper = [6.0, 4.0]
resolution = 0.1
[[world.obstacles]]
shape = "sphere"
center = [1.6, 2.8]
radius = 0.5
[[world.obstacles]]
shape = "sphere"
center = [4.4, 2.8]
radius = 0.5
[field]
type = "harmonic"
goal = [3.0, 2.0]
goal_radius = 0.2
[vehicle]
model = "spherical"
position = [{x}, 1.5, 1.0]
state = {{ v = 0.1, theta = 1.5707963, phi = {phi} }}
[controller]
k_u = 2.0
k_lambda = 2.0
[simulation]
t_end = 25.0
output_dt = 0.05
"""


def test_mirrored_starts_in_a_mirror_symmetric_world_plan_mirrored_paths(tmp_path):
    # The field is mirror-symmetric (tests/cpp: Planner.MirrorSymmetricWorldGivesAMirrorSymmetricField), so the
    # kinematic paths of eq. (2) from mirrored starts are mirror images. (The vehicles' own runs are not: the
    # actuation matrix of eq. (57) couples u4 into v and phi, which is not mirror-symmetric.)
    import math

    import hpfvva
    import numpy as np

    plans = []
    for x, phi in ((0.5, 0.0), (5.5, math.pi)):
        p = tmp_path / f"m{x}.toml"
        p.write_text(MIRRORED.format(x=x, phi=phi))
        plans.append(hpfvva.plan(hpfvva.load_scenario(p)))
    a, b = plans
    assert a.status == b.status == "reached"
    assert a.summary()["goal_cells"] == b.summary()["goal_cells"] == 13
    assert abs(a.summary()["path_length"] - b.summary()["path_length"]) < 1e-4  # the build before: 0.013
    mirrored = b.path.copy()
    mirrored[:, 0] = 6.0 - mirrored[:, 0]
    n = min(len(a.path), len(mirrored))
    assert np.abs(a.path[:n] - mirrored[:n]).max() < 1e-4
