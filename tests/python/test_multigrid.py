"""Issue 11 (part): [solver] method = "multigrid" (HYPRE PFMG-PCG) gives the direct solve's field and path, keeps
flat_cells 0 on the deep maze (its unresolved remainder re-solved), reports what it used, and bad [solver]
input is one line naming the key."""

from __future__ import annotations

import hpfvva
import numpy as np
import pytest
from conftest import SCENARIOS


def _plan(name: str, method: str) -> hpfvva.Plan:
    sc = hpfvva.load_scenario(SCENARIOS / name)
    sc.solver.method = method
    return hpfvva.plan(sc)


@pytest.mark.parametrize("name", ["maze-2d.toml", "room-3d.toml", "weighted-detour.toml"])
def test_multigrid_gives_the_direct_field_and_path(name):
    direct, mg = _plan(name, "direct"), _plan(name, "multigrid")
    sd, sm = direct.summary(), mg.summary()
    assert sd["solver"]["method"] == "direct" and sm["solver"]["method"] == "multigrid"
    assert sm["solver"]["iterations"] > 0 and sm["solver"]["relative_residual"] <= 1e-10
    assert sd["solver"]["iterations"] is None
    assert sm["solver"]["peak_memory_mib"] > 0 and sm["solver"]["ranks"] == 1
    assert sm["status"] == sd["status"] == "reached"
    assert sm["flat_cells"] == 0
    a, b = direct.field.log_attraction, mg.field.log_attraction
    ok = np.isfinite(a)
    assert np.array_equal(ok, np.isfinite(b))
    # ln W to the solver's tolerance (relative accuracy of W, also 10^-114 deep in the maze)
    assert np.max(np.abs(a[ok] - b[ok])) < 1e-4
    assert sm["path_length"] == pytest.approx(sd["path_length"], rel=1e-5)


def test_the_maze_remainder_is_resolved_again(scenarios_dir):
    s = _plan("maze-2d.toml", "multigrid").summary()
    # 1 - V falls to 10^-114 at the start: far below what a 1e-10 solve resolves; the remainder is solved again
    assert s["solver"]["levels"] >= 2 and s["solver"]["deep_unknowns"] > 0
    assert s["solver"]["min_log_attraction"] < np.log(1e-100)


def test_auto_keeps_the_direct_solver_for_small_problems():
    assert _plan("room-3d.toml", "auto").summary()["solver"]["method"] == "direct"


@pytest.mark.parametrize(("table", "message"), [
    ('[solver]\nmethod = "amg"\n', "[solver] method"),
    ('[solver]\nmethod = "multigrid"\ntolerance = 0.5\n', "[solver] tolerance"),
])
def test_bad_solver_input_is_one_line(tmp_path, cli, table, message):
    src = (SCENARIOS / "maze-2d.toml").read_text()
    path = tmp_path / "bad.toml"
    path.write_text(src + "\n" + table)
    r = cli("plan", str(path), "-o", str(tmp_path / "out"))
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and "Traceback" not in r.stderr
    assert not (tmp_path / "out").exists()


def test_multigrid_refuses_the_eq3_iteration_with_a_line(tmp_path, cli):
    path = tmp_path / "ow.toml"
    path.write_text((SCENARIOS / "one-way-band.toml").read_text() + '\n[solver]\nmethod = "multigrid"\n')
    r = cli("plan", str(path), "-o", str(tmp_path / "out"))
    assert r.returncode == 2
    assert "[solver] method" in r.stderr and "eq. (3)" in r.stderr
