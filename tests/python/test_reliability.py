"""Issue 9, item by item: every input refused or run (never a signal, a traceback or a hang), nothing written
outside OUT, output folders complete or absent, batch rows for children that die, Ctrl-C within a second."""

from __future__ import annotations

import json
import os
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import hpfvva_exe
from PIL import Image

ROOT = Path(__file__).resolve().parents[2]
FAST = ROOT / "scenarios" / "paper" / "fig25-29-spherical-target.toml"
TWO = ROOT / "scenarios" / "paper" / "fig21-24-antipodal.toml"
MAZE = ROOT / "scenarios" / "maze-2d.toml"


def edited(tmp_path: Path, src: Path, changes: dict, name: str = "s.toml") -> Path:
    """src with changes applied: dotted key -> value (None deletes), written to tmp_path/name."""
    import tomllib

    import tomli_w

    doc = tomllib.loads(src.read_text())
    for dotted, value in changes.items():
        parts = [int(k) if k.isdigit() else k for k in dotted.split(".")]
        table = doc
        for k in parts[:-1]:
            table = table.setdefault(k, {}) if isinstance(k, str) else table[k]  # a missing table is added
        if value is None:
            table.pop(parts[-1], None)
        else:
            table[parts[-1]] = value
    path = tmp_path / name
    path.write_text(tomli_w.dumps(doc))
    return path


def bad(cli, tmp_path, path, *needles, command="run", **kw):
    out = tmp_path / "out"
    t0 = time.perf_counter()
    res = cli(command, str(path), "-o", str(out), "--no-plots", **kw)
    took = time.perf_counter() - t0
    assert res.returncode == 2, (res.stdout, res.stderr)
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in res.stderr and str(path) in lines[0], res.stderr
    for n in needles:
        assert n in lines[0], lines[0]
    assert not out.exists() and not list(tmp_path.glob(".out.tmp-*"))
    return lines[0], took


def test_output_times_that_overflow_or_do_not_fit(cli, tmp_path):
    p = edited(tmp_path, FAST, {"simulation.t_end": 1e308, "simulation.output_dt": 5e-324})
    bad(cli, tmp_path, p, "[simulation] output_dt")
    p = edited(tmp_path, FAST, {"simulation.t_end": 1e3, "simulation.output_dt": 1e-9})
    line, took = bad(cli, tmp_path, p, "[simulation] output_dt", "GiB")
    assert took < 10  # refused before anything is allocated (the process start dominates)


def test_grids_beyond_any_memory(cli, tmp_path):
    for changes in ({"world.lower": [-1e308, -1e308], "world.upper": [1e308, 1e308]},
                    {"world.resolution": 1e-300}, {"world.resolution": 1e-308}):
        p = edited(tmp_path, MAZE, changes)
        bad(cli, tmp_path, p, "[world]", command="plan")


def test_integer_coordinates_beyond_floats_are_numbers(cli, tmp_path):
    p = edited(tmp_path, MAZE, {"world.upper": [2**80, 10]})
    bad(cli, tmp_path, p, "[world]", command="plan")


def test_images_are_regular_files_read_with_a_pixel_cap(cli, tmp_path):
    big = tmp_path / "big.png"
    Image.new("L", (8000, 8000), 255).save(big)  # 64 M pixels, over the 50 M cap
    fifo = tmp_path / "fifo.png"
    os.mkfifo(fifo)
    for file, needle in ((big, "pixels"), (fifo, "not a regular file")):
        p = edited(tmp_path, MAZE, {"world.obstacles.0": {"shape": "image", "file": str(file)}})
        line, took = bad(cli, tmp_path, p, "[world.obstacles.0] file", needle, command="plan")
        assert took < 30


def test_typed_mistakes_in_inline_tables_and_matrices(cli, tmp_path):
    p = edited(tmp_path, FAST, {"controller.u_min": {"u6": []}})
    bad(cli, tmp_path, p, "[controller] u_min.u6")
    p = edited(tmp_path, FAST, {"vehicle.params": {"actuation": [[], [], []]}})
    bad(cli, tmp_path, p, "[vehicle] params.actuation", "m >= 1")
    p = edited(tmp_path, FAST, {"simulation.t_end": 1e-300})
    bad(cli, tmp_path, p, "[simulation] t_end")


def test_names_are_not_paths(cli, tmp_path):
    for name in ("../x", "/abs/path", "$\\\\frac$", "x" * 300):
        p = edited(tmp_path, FAST, {"name": name})
        bad(cli, tmp_path, p, "top level name", "safe file name")
    p = edited(tmp_path, TWO, {"vehicles.0.name": "../../../escaped_vehicle"})
    bad(cli, tmp_path, p, "[vehicles.0] name")
    assert not (tmp_path.parent / "escaped_vehicle").exists()


def test_a_file_stem_that_is_not_a_safe_name_still_writes_inside_out(cli, tmp_path):
    p = edited(tmp_path, FAST, {"simulation.t_end": 3.0, "name": None}, name="$\\frac$ run.toml")
    res = cli("run", str(p), cwd=tmp_path)  # default OUT results/<name>: the stem made safe
    assert res.returncode == 0, res.stderr
    assert [q.name for q in (tmp_path / "results").iterdir()] == ["__frac__run"]
    assert (tmp_path / "results" / "__frac__run" / "trajectory_3d.png").exists()  # titles are plain text


def test_unknown_empty_key_is_shown(cli, tmp_path):
    p = edited(tmp_path, FAST, {"controller.": 1.0})
    bad(cli, tmp_path, p, "[controller] ''")


def test_directional_sigmas_name_their_key(cli, tmp_path):
    p = edited(tmp_path, ROOT / "scenarios" / "one-way-against.toml", {"field.sigma_forward": 1e300})
    bad(cli, tmp_path, p, "[field] sigma_forward", command="plan")


def test_integrator_messages_never_reach_stderr_raw(cli, tmp_path):
    # K_u = K_lambda = 1e6, the largest accepted: on the quick start CVODE's error test fails at t = 1.24 (the build
    # before the error handler printed "[CVODE ERROR] ..." raw)
    quick = ROOT / "python" / "hpfvva" / "data" / "quickstart.toml"
    p = edited(tmp_path, quick, {"controller.k_u": 1e6, "controller.k_lambda": 1e6,
                                 "expect": None})
    out = tmp_path / "o"
    res = cli("run", str(p), "-o", str(out), "--no-plots", "--no-view")
    assert res.returncode == 0, res.stderr
    assert "[CVODE" not in res.stderr and "[ARKODE" not in res.stderr, res.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed" and "error test failed" in summary["message"]


def test_out_that_cannot_be_a_folder(cli, tmp_path):
    (tmp_path / "file").write_text("x")
    res = cli("run", str(FAST), "-o", str(tmp_path / "file" / "out"), "--no-plots")
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and "is a file" in res.stderr
    other = tmp_path / "mine"
    other.mkdir()
    (other / "notes.txt").write_text("keep me")
    res = cli("run", str(FAST), "-o", str(other), "--no-plots")
    assert res.returncode == 2 and "not an hpfvva output" in res.stderr
    assert (other / "notes.txt").read_text() == "keep me"


def test_a_write_that_fails_midway_is_exit_1_and_leaves_nothing(tmp_path):
    def small_files():  # files above 64 KiB fail with EFBIG (Python ignores SIGXFSZ)
        resource.setrlimit(resource.RLIMIT_FSIZE, (65536, 65536))

    out = tmp_path / "out"
    res = subprocess.run([hpfvva_exe(), "run", str(FAST), "-o", str(out), "--no-plots"], capture_output=True,
                         text=True, preexec_fn=small_files, timeout=300)
    assert res.returncode == 1, res.stderr
    assert res.stderr.count("\n") == 1 and "writing failed" in res.stderr and "Traceback" not in res.stderr
    assert not out.exists() and not list(tmp_path.glob(".out.tmp-*"))


def test_output_folders_are_replaced_whole(cli, tmp_path):
    out = tmp_path / "out"
    assert cli("run", str(FAST), "-o", str(out), "--no-plots").returncode == 0
    (out / "stale-from-an-old-version.png").write_bytes(b"x")
    (tmp_path / ".out.tmp-leftover").mkdir()  # what a kill leaves
    assert cli("plan", str(MAZE), "-o", str(out), "--no-plots").returncode == 0
    assert sorted(p.name for p in out.iterdir()) == ["field.npz", "path.csv", "plotly.min.js", "scenario.json",
                                                     "summary.json", "view.html"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


@pytest.mark.serial
def test_ctrl_c_interrupts_a_long_solve_within_a_second(tmp_path):
    # 600,000 unknowns, factored directly (multigrid would solve them within the 4 s)
    p = edited(tmp_path, ROOT / "scenarios" / "room-3d.toml", {"world.resolution": 0.05, "solver.method": "direct"})
    out = tmp_path / "out"
    # As from a terminal: SIGINT at its default in the child, even when this test runs where it is ignored (a
    # background job of a non-interactive shell ignores SIGINT, and its children inherit that).
    with subprocess.Popen([hpfvva_exe(), "plan", str(p), "-o", str(out), "--no-plots"], stderr=subprocess.PIPE,
                          stdout=subprocess.PIPE, text=True,
                          preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL)) as proc:
        try:
            time.sleep(4.0)  # well into the factorization
            assert proc.poll() is None
            t0 = time.perf_counter()
            proc.send_signal(signal.SIGINT)
            try:
                _, err = proc.communicate(timeout=30)
            except subprocess.TimeoutExpired:  # where it hangs: the CLI dumps every thread's stack on SIGUSR1
                proc.send_signal(signal.SIGUSR1)
                time.sleep(1.0)
                proc.kill()
                _, err = proc.communicate()
                raise AssertionError(f"no exit 30 s after SIGINT; stacks:\n{err}") from None
            took = time.perf_counter() - t0
        finally:
            proc.kill()
    assert proc.returncode == 1 and took < 1.0, (proc.returncode, took, err)
    assert err.strip().splitlines() == ["hpfvva: interrupted; no output was written"]
    assert sorted(q.name for q in tmp_path.iterdir()) == ["s.toml"]


def test_memory_check_uses_the_process_limit(tmp_path):
    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (8 * 2**30, 8 * 2**30))

    # 72 M nodes: multigrid (auto) would need ~30 GB
    p = edited(tmp_path, ROOT / "scenarios" / "room-3d.toml", {"world.resolution": 0.01})
    env = {k: v for k, v in os.environ.items() if k != "HPFVVA_MEMORY_LIMIT"}
    t0 = time.perf_counter()
    res = subprocess.run([hpfvva_exe(), "plan", str(p), "-o", str(tmp_path / "o")], capture_output=True, text=True,
                         preexec_fn=limit, env=env, timeout=120)
    assert res.returncode == 2 and "[world] resolution" in res.stderr and "GiB" in res.stderr, res.stderr
    assert time.perf_counter() - t0 < 30


@pytest.mark.serial
def test_batch_survives_children_that_die_or_overrun(cli, tmp_path, monkeypatch):
    slow = edited(tmp_path, ROOT / "scenarios" / "room-3d.toml", {"world.resolution": 0.05, "solver.method": "direct"},
                  name="slow.toml")  # the direct solve of 600,000 unknowns: well over the time limit
    (tmp_path / "dup").mkdir()
    same = edited(tmp_path / "dup", FAST, {"simulation.t_end": 2.0}, name=FAST.name)
    res = cli("batch", str(slow), str(FAST), str(same), "-o", str(tmp_path / "b"), "--no-plots", "--timeout", "20")
    assert res.returncode == 1, res.stderr
    rows = {r["scenario"]: r for r in json.loads((tmp_path / "b" / "batch.json").read_text())["scenarios"]}
    assert rows[str(slow)]["status"] == "failed" and "time limit" in rows[str(slow)]["failures"][0]
    # two scenarios with one name: two folders
    assert {rows[str(FAST)]["folder"], rows[str(same)]["folder"]} == {FAST.stem, FAST.stem + "-2"}
    assert (tmp_path / "b" / "batch.csv").exists()
    # a child killed by a signal: its own row
    from hpfvva import batch

    crash = tmp_path / "crash.sh"
    crash.write_text("#!/bin/sh\nkill -SEGV $$\n")
    crash.chmod(0o755)
    monkeypatch.setattr(sys, "executable", str(crash))
    row = batch.run_child(str(FAST), str(tmp_path / "c"), False, None)
    assert row["status"] == "failed" and row["failures"] == ["killed by signal SIGSEGV"]


def test_no_nan_in_any_output(tmp_path, cli):
    out = tmp_path / "o"
    assert cli("run", str(FAST), "-o", str(out), "--no-plots").returncode == 0
    for f in out.glob("*.csv"):
        assert np.all(np.isfinite(np.loadtxt(f, delimiter=",", skiprows=1)))
    pytest.importorskip("json").loads((out / "summary.json").read_text())
