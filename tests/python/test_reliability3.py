"""Issue 32 (reliability, round three): the fresh audit's findings, each reproduced as it was reported. Bad input
is exit 2 with one line naming the file, the table and the key, no traceback, nothing written."""

from __future__ import annotations

import json
import re
import shutil

import hpfvva
import pytest
from conftest import ROOT
from test_reliability import FAST, MAZE, bad, edited


def _text(tmp_path, src, old, new, name="s.toml"):
    text = src.read_text()
    assert old in text
    path = tmp_path / name
    path.write_text(text.replace(old, new, 1))
    return path


def test_an_integer_beyond_any_float_inside_a_vector_is_one_line(cli, tmp_path):
    p = _text(tmp_path, MAZE, "upper = [", "upper = [" + "9" * 400 + ", ")  # a vector entry of 400 digits
    bad(cli, tmp_path, p, "[world] upper", "finite", command="plan")


def test_a_nul_byte_in_a_file_name_is_one_line(cli, tmp_path):
    text = (ROOT / "scenarios" / "turtlebot3-world.toml").read_text()
    assert 'file = "' in text
    p = tmp_path / "s.toml"
    p.write_text(text.replace('file = "', 'file = "\\u0000', 1))
    bad(cli, tmp_path, p, "NUL", command="plan")


@pytest.mark.parametrize("speed", [0.0, -1.0, -9223372036854775809])
def test_a_field_speed_that_is_not_positive_is_refused(cli, tmp_path, speed):
    bad(cli, tmp_path, edited(tmp_path, FAST, {"field.speed": speed}), "[field] speed")


def test_batch_timeout_nan_and_an_empty_out_are_one_line(cli, tmp_path):
    for args in (("batch", str(FAST), "--timeout", "nan", "-o", str(tmp_path / "b")),
                 ("batch", str(FAST), "--timeout", "inf", "-o", str(tmp_path / "b")),
                 ("run", str(FAST), "-o", "")):
        r = cli(*args)
        lines = r.stderr.strip().splitlines()
        assert r.returncode == 2 and len(lines) == 1 and "Traceback" not in r.stderr, (args, r.stderr)
    assert not (tmp_path / "b").exists() and not (ROOT / "results" / "fig25-29-spherical-target-x").exists()


@pytest.mark.parametrize("lat", [float("nan"), 1e308])
def test_export_refuses_an_origin_that_is_no_place(cli, tmp_path, lat):
    out = tmp_path / "o"
    assert cli("plan", str(MAZE), "-o", str(out), "--no-plots", "--no-view").returncode == 0
    s = json.loads((out / "scenario.json").read_text())
    s.setdefault("world", {})["origin"] = {"lat": lat, "lon": 10.0, "alt": 0.0}
    (out / "scenario.json").write_text(json.dumps(s))  # json writes NaN as NaN, and reads it back
    r = cli("export", str(out), "--format", "qgc", "-o", str(tmp_path / "m.plan"))
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and "origin.lat" in lines[0], r.stderr
    assert not (tmp_path / "m.plan").exists()


def test_a_sweep_of_a_sensing_scenario_flies_every_run(tmp_path):
    sc = hpfvva.load_scenario(ROOT / "scenarios" / "sensing" / "room-explore.toml")
    sc.simulation.t_end = 3.0
    df = hpfvva.sweep(sc, {"controller.k_u": [1.0, 2.0]}, jobs=1, progress=False)
    assert list(df["status"]) != ["failed", "failed"], df["message"].tolist()
    assert not df["message"].astype(str).str.contains("ShippedPlan").any()
    shutil.rmtree(tmp_path, ignore_errors=True)


def test_report_on_a_corrupt_summary_or_batch_or_a_read_only_folder_is_one_line(cli, tmp_path):
    for name, text in (("summary.json", "{bad"), ("batch.json", '{"scenarios": 5}'), ("summary.json", "[1, 2]")):
        folder = tmp_path / f"r-{name}-{len(text)}"
        folder.mkdir()
        (folder / name).write_text(text)
        r = cli("report", str(folder))
        lines = r.stderr.strip().splitlines()
        assert r.returncode == 2 and len(lines) == 1 and name in lines[0] and "Traceback" not in r.stderr, r.stderr
        assert not (folder / "report.html").exists()
    out = tmp_path / "run"
    assert cli("run", str(FAST), "-o", str(out), "--no-plots", "--no-view").returncode == 0
    (out / "report.html").mkdir()  # the page cannot be written there (as a read-only folder, even for root)
    (out / "report.html" / "x").write_text("")
    r = cli("report", str(out))
    assert r.returncode == 1 and len(r.stderr.strip().splitlines()) == 1 and "report.html" in r.stderr, r.stderr
    assert not list(out.glob(".report.html.*"))


def test_a_folder_name_beyond_name_max_and_a_deeply_nested_file_are_one_line(cli, tmp_path):
    r = cli("run", str(FAST), "-o", str(tmp_path / ("a" * 300)))
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and "longer than this file system allows" in lines[0], r.stderr
    nested = tmp_path / "nested.toml"
    nested.write_text("[world]\nupper = " + "[" * 1000 + "]" * 1000 + "\n")
    bad(cli, tmp_path, nested, "nested too deeply")


@pytest.mark.parametrize("value", ["1e-1", '"0.05"'])
def test_a_ros_resolution_that_yaml_1_1_reads_as_a_string_is_a_number(tmp_path, value):
    # map_server reads its YAML with yaml-cpp, which takes both as numbers; PyYAML (YAML 1.1) gives strings
    maps = ROOT / "scenarios" / "maps"
    (tmp_path / "maps").mkdir()
    shutil.copy(maps / "turtlebot3_world.pgm", tmp_path / "maps")
    text = (maps / "turtlebot3_world.yaml").read_text()
    (tmp_path / "maps" / "turtlebot3_world.yaml").write_text(
        "\n".join(f"resolution: {value}" if ln.startswith("resolution:") else ln for ln in text.splitlines()))
    sc_text = (ROOT / "scenarios" / "turtlebot3-world.toml").read_text()
    (tmp_path / "s.toml").write_text(sc_text)
    from hpfvva.scenario.maps import read_map

    m = read_map(tmp_path / "maps" / "turtlebot3_world.yaml")
    assert m.resolution == pytest.approx(float(value.strip('"')))


def test_noise_segments_beyond_what_a_run_can_integrate_are_refused(cli, tmp_path):
    noisy = ROOT / "scenarios" / "paper" / "fig38-42-spiral-noise.toml"
    line, took = bad(cli, tmp_path, edited(tmp_path, noisy, {"simulation.noise.rate": 1e9}),
                     "[simulation.noise] rate", "noise segments")
    assert took < 20  # refused before the run starts


@pytest.mark.parametrize("angle", [1e308, 0.0, 2.0])
def test_an_approach_angle_outside_zero_to_a_right_angle_is_refused(cli, tmp_path, angle):
    line = ROOT / "scenarios" / "paper" / "fig14-20-fixed-wing-line.toml"
    bad(cli, tmp_path, edited(tmp_path, line, {"field.approach_angle": angle}), "[field] approach_angle")


@pytest.mark.parametrize("address", ["localhost", "http://localhost:8787", "tcp://localhost:99999"])
def test_a_dask_address_that_is_not_a_scheduler_s_is_one_line(cli, tmp_path, address):
    r = cli("sweep", str(FAST), "--vary", "controller.k_u=1,2", "--dask", address, "-o", str(tmp_path / "s"))
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and "tcp://HOST:PORT" in lines[0], r.stderr
    assert not (tmp_path / "s").exists()


def test_export_into_a_path_below_a_file_blames_the_file(cli, tmp_path):
    out = tmp_path / "o"
    assert cli("plan", str(MAZE), "-o", str(out), "--no-plots", "--no-view").returncode == 0
    (tmp_path / "FILE").write_text("")
    r = cli("export", str(out), "--format", "csv", "-o", str(tmp_path / "FILE" / "x"))
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and "is a file, not a folder" in lines[0], r.stderr


@pytest.mark.parametrize("seed", [2**64, -1])
def test_a_noise_seed_outside_64_bits_is_refused_not_reduced(cli, tmp_path, seed):
    noisy = ROOT / "scenarios" / "paper" / "fig38-42-spiral-noise.toml"
    bad(cli, tmp_path, edited(tmp_path, noisy, {"simulation.noise.seed": seed}), "[simulation.noise] seed")


DRIFT = ROOT / "scenarios" / "wind" / "two-routes-drift.toml"


@pytest.mark.parametrize("change", [{"field.drift_gain": 1e308}, {"wind.file": None, "wind.mean": [1e300, 0.0, 0.0]}])
def test_a_drift_whose_conductances_leave_the_doubles_is_refused_with_its_numbers(cli, tmp_path, change):
    # sigma = exp(drift_gain w d / speed): at gain x |w| / speed > 345 an edge's conductance underflows, and the
    # factorization used to fail as "conductivity changes the sparsity pattern" with a traceback
    shutil.copy(DRIFT.parent / "two-routes-wind.npz", tmp_path)
    line, _ = bad(cli, tmp_path, edited(tmp_path, DRIFT, change), "[field] drift_gain", "exceeds 345", command="plan")


@pytest.mark.parametrize("key", ["controller.k_u", "controller.k_lambda"])
def test_an_attractor_gain_beyond_1e6_is_refused(cli, tmp_path, key):
    bad(cli, tmp_path, edited(tmp_path, FAST, {key: 1e12}), f"[controller] {key.split('.')[1]}", "1e+06]")


def _mpiexec(*args, env=None):
    import os
    import subprocess

    from test_multigrid import MPI_ENV

    return subprocess.run(["mpiexec", *args], capture_output=True, text=True, timeout=300,
                          env=dict(os.environ, **MPI_ENV, **(env or {})))


def test_one_mpi_rank_refusing_makes_every_rank_exit_with_its_line(tmp_path):
    # rank 1 alone has too little memory (as a smaller node of a cluster would): before the collective check the
    # other rank entered the multigrid solve and waited for it for good
    from conftest import SCENARIOS, hpfvva_exe

    path = tmp_path / "room.toml"
    path.write_text((SCENARIOS / "room-3d.toml").read_text() + '\n[solver]\nmethod = "multigrid"\n')
    cmd = [hpfvva_exe(), "plan", str(path), "-o", str(tmp_path / "o"), "--no-plots", "--no-view"]
    r = _mpiexec("--quiet", "-n", "1", *cmd, ":", "-n", "1", "-x", "HPFVVA_MEMORY_LIMIT=1000", *cmd)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1, r.stderr
    assert lines[0].startswith("hpfvva: rank 1 of 2 refused: ") and "[world] resolution" in lines[0]
    assert not (tmp_path / "o").exists()


def test_a_usage_error_under_mpiexec_is_printed_once(tmp_path):
    from conftest import hpfvva_exe

    r = _mpiexec("--quiet", "-n", "2", hpfvva_exe(), "plan", str(tmp_path / "missing.toml"))
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    r = _mpiexec("--quiet", "-n", "2", hpfvva_exe(), "plan", "--no-such-option")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr


def test_an_out_that_is_a_symbolic_link_is_followed(cli, tmp_path):
    target = tmp_path / "real"
    link = tmp_path / "link"
    link.symlink_to(target)  # dangling at first: the run makes the folder it names
    for _ in range(2):  # a new folder, then a folder replaced in place
        r = cli("plan", str(MAZE), "-o", str(link), "--no-plots", "--no-view")
        assert r.returncode == 0, r.stderr
        assert link.is_symlink() and (target / "summary.json").is_file()
        assert sorted(p.name for p in tmp_path.iterdir()) == ["link", "real"]  # no .link.tmp-* left beside it


def test_a_sweep_whose_table_would_not_fit_is_refused_before_it_starts(cli, tmp_path):
    import time

    t0 = time.perf_counter()
    r = cli("sweep", str(FAST), "--vary", "controller.k_u=1:2:1000", "--vary", "controller.k_lambda=1:2:1000",
            "--seeds", "100", "-o", str(tmp_path / "s"), env={"HPFVVA_MEMORY_LIMIT": str(2**30)})
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and "100,000,000 runs" in lines[0] and "GiB" in lines[0], r.stderr
    assert time.perf_counter() - t0 < 30 and not (tmp_path / "s").exists()
    r = cli("sweep", str(FAST), "--vary", "controller.k_u=1:2:100000000", "-o", str(tmp_path / "s"))
    assert r.returncode == 2 and "at most 1,000,000 values" in r.stderr, r.stderr


def test_a_sweep_run_holds_less_than_the_bytes_its_count_check_assumes():
    import tracemalloc

    from hpfvva.sweeps import RUN_BYTES

    sc = hpfvva.load_scenario(FAST)
    sc.simulation.t_end = 0.5
    peaks = {}
    tracemalloc.start()
    try:
        for n in (5, 20, 120):  # the first warms every cache a sweep fills once
            tracemalloc.reset_peak()
            base, _ = tracemalloc.get_traced_memory()
            df = hpfvva.sweep(sc, {"controller.k_u": [1.0 + i / n for i in range(n)]}, jobs=1, progress=False)
            peaks[n] = tracemalloc.get_traced_memory()[1] - base
            assert len(df) == n
            del df
    finally:
        tracemalloc.stop()
    per_run = (peaks[120] - peaks[20]) / 100
    assert 0 < per_run < RUN_BYTES, per_run


def test_a_dask_address_where_something_else_listens_is_one_line_in_time(cli, tmp_path):
    # a TCP service that accepts and never speaks Dask's protocol (it sends an HTTP greeting and then nothing)
    import socket
    import threading
    import time

    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(8)
    conns = []

    def serve():
        while True:
            try:
                c, _ = server.accept()
            except OSError:
                return
            c.sendall(b"HTTP/1.1 200 OK\r\nContent-Length: 99999\r\n\r\n")
            conns.append(c)

    threading.Thread(target=serve, daemon=True).start()
    t0 = time.perf_counter()
    r = cli("sweep", str(FAST), "--vary", "controller.k_u=1,2", "--dask", f"tcp://127.0.0.1:{server.getsockname()[1]}",
            "-o", str(tmp_path / "s"))
    took = time.perf_counter() - t0
    server.close()
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and "Dask scheduler" in lines[0], r.stderr
    assert took < 60 and not (tmp_path / "s").exists()


def test_movingai_rows_beyond_the_height_and_an_overflowing_cell_size_are_refused(cli, tmp_path):
    src = ROOT / "scenarios" / "sensing" / "maze-explore.toml"
    text = src.read_text()
    m = (ROOT / "scenarios" / "maps" / "maze-32-32-2.map").read_text()
    (tmp_path / "maps").mkdir()
    (tmp_path / "maps" / "maze-32-32-2.map").write_text(m.rstrip("\n") + "\n" + m.splitlines()[-1] + "\n")
    (tmp_path / "sensing").mkdir()
    p = tmp_path / "sensing" / "s.toml"
    p.write_text(text)
    bad(cli, tmp_path, p, "[world.obstacles.0] file", "more map rows than the header's height 32")
    (tmp_path / "maps" / "maze-32-32-2.map").write_text(m)
    q = edited(tmp_path / "sensing", p, {"world.obstacles.0.resolution_map": 1e308}, "q.toml")
    bad(cli, tmp_path, q, "resolution_map", "larger than any number")


def test_export_of_a_run_that_did_not_reach_its_goal_is_refused_unless_allowed(cli, tmp_path):
    out = tmp_path / "o"
    p = edited(tmp_path, FAST, {"simulation.t_end": 0.5, "expect": None})
    assert cli("run", str(p), "-o", str(out), "--no-plots", "--no-view").returncode == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "timeout"
    r = cli("export", str(out), "--format", "csv", "-o", str(tmp_path / "w.csv"))
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 1 and len(lines) == 1 and "did not reach its goal (status timeout" in lines[0], r.stderr
    assert f"{s['final_distance']:.4g} from its goal" in lines[0] and not (tmp_path / "w.csv").exists()
    r = cli("export", str(out), "--format", "csv", "-o", str(tmp_path / "w.csv"), "--allow-failed")
    assert r.returncode == 0 and (tmp_path / "w.csv").is_file(), r.stderr


# ---- the step budget ([simulation] max_steps): a run's work bounded, estimated, and said ---------------------------

BUDGET_END = re.compile(r"the integration would need about ([0-9.e+]+) CVODE steps to reach t_end = 30 s at its rate "
                        r"so far \((\d+) steps for the first ([0-9.e+-]+) s\), more than 4 times its budget of 20000 "
                        r"\(\[simulation\] max_steps\), at t = ([0-9.e+-]+), P = \(")


def _quickstart(**changes):
    sc = hpfvva.load_scenario(hpfvva.quickstart_scenario())
    for dotted, value in changes.items():
        table, key = dotted.split(".")
        setattr(getattr(sc, table), key, value)
    return sc


def test_a_run_that_cannot_finish_in_its_step_budget_ends_early_with_the_estimate():
    stiff = {"controller.k_u": 1e6, "controller.k_lambda": 1e6}  # the largest gains the keys take
    s = hpfvva.run(_quickstart(**stiff, **{"simulation.max_steps": 20000})).summary()
    assert s["status"] == "failed", s
    m = BUDGET_END.search(s["message"])
    assert m, s["message"]
    needed, taken, t = float(m.group(1)), int(m.group(2)), float(m.group(3))
    assert taken == s["integrator"]["steps"] and 2000 <= taken < 20000  # ended once a tenth was spent
    assert t == pytest.approx(s["t_final"], rel=1e-2) and float(m.group(4)) == pytest.approx(s["t_final"], rel=1e-5)
    assert needed == pytest.approx(taken * 30.0 / s["t_final"], rel=1e-2) and needed > 4 * 20000
    # the claim, against the run itself: without a budget it takes more than 4 times 20000 steps (and fails
    # before t_end, CVODE's error test failing again and again)
    free = hpfvva.run(_quickstart(**stiff, **{"simulation.max_steps": 10**12})).summary()
    assert free["integrator"]["steps"] > 4 * 20000, free
    for summary in (s, free):
        assert "nan" not in json.dumps(summary).lower()


def test_a_run_within_its_step_budget_is_the_run_without_one():
    free = hpfvva.run(_quickstart()).summary()
    n = free["integrator"]["steps"]
    exact = hpfvva.run(_quickstart(**{"simulation.max_steps": n})).summary()  # every step it takes, no more
    assert exact["status"] == free["status"] == "converged"
    assert exact["final_distance"] == free["final_distance"] and exact["integrator"]["steps"] == n
    short = hpfvva.run(_quickstart(**{"simulation.max_steps": n - 1})).summary()
    assert short["status"] == "failed" and f"used its budget of {n - 1} CVODE steps" in short["message"]
    assert short["integrator"]["steps"] == n - 1


@pytest.mark.parametrize(("src", "budget", "why"), [
    (ROOT / "python" / "hpfvva" / "data" / "quickstart.toml", 1000, "t_end / output_dt = 30 s / 0.02 s"),
    (ROOT / "scenarios" / "paper" / "fig38-42-spiral-noise.toml", 1000, "every noise segment is a step"),
])
def test_a_run_whose_least_steps_exceed_its_budget_is_refused_before_it_starts(cli, tmp_path, src, budget, why):
    line, took = bad(cli, tmp_path, edited(tmp_path, src, {"simulation.max_steps": budget}),
                     "[simulation] max_steps", "CVODE steps, more than its budget of 1,000", why)
    assert took < 20
