"""Issue 15: the same answer whatever the BLAS thread count (a Dask worker starts with one)."""

from __future__ import annotations

import json
import os
import subprocess

from conftest import SCENARIOS, hpfvva_exe

TIMINGS = {"wall_seconds", "solve_seconds", "timings", "seconds", "replanning"}


def _strip(d):
    if isinstance(d, dict):
        return {k: _strip(v) for k, v in d.items() if k not in TIMINGS}
    if isinstance(d, list):
        return [_strip(x) for x in d]
    return d


def test_the_bundled_batch_is_the_same_with_one_and_two_blas_threads(tmp_path):
    outs = {}
    for n in (1, 2):
        out = tmp_path / f"threads-{n}"
        env = dict(os.environ, OPENBLAS_NUM_THREADS=str(n), OMP_NUM_THREADS=str(n))
        res = subprocess.run([hpfvva_exe(), "batch", str(SCENARIOS), "--no-plots", "-o", str(out), "--jobs", "2"],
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
    assert compared > 50
