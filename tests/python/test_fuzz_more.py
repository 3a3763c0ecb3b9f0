"""Issue 32: the property-based fuzz beyond scenario files: map files (MovingAI and ROS map_server), damaged output
folders given to `export`, `sweep` options, batches of good and bad files, and signals at random moments. Whatever
the input, the exit status is 0, 1 or 2, there is no traceback, a refusal is one line, and nothing is written
where the command was refused. Each property runs in shards of its own fixed seed (repeatable, spread over the
cores by pytest-xdist)."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import ROOT, SCENARIOS, hpfvva_exe
from hpfvva.cli.main import cli
from hypothesis import HealthCheck, given, seed, settings
from hypothesis import strategies as st
from mutations import EXTREMES

SETTINGS = dict(deadline=None, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
FAST = SCENARIOS / "paper" / "fig25-29-spherical-target.toml"


def _invoke(args: list[str], cwd: Path):
    old = os.getcwd()
    os.chdir(cwd)
    try:
        return CliRunner().invoke(cli, args)
    finally:
        os.chdir(old)


def _contract(res, refused_names: tuple[str, ...] = ()) -> None:
    assert res.exception is None or isinstance(res.exception, SystemExit), (res.exception, res.output)
    assert res.exit_code in (0, 1, 2), res.output
    assert "Traceback" not in res.output
    if res.exit_code != 0:
        lines = res.stderr.strip().splitlines()
        assert len(lines) >= 1 and lines[-1].startswith(("hpfvva", "cli ")), res.stderr  # CliRunner's name: cli
        if res.exit_code == 2:
            assert len(lines) == 1, res.stderr
            for name in refused_names:
                assert name in lines[0], (name, lines[0])


def _plan_on_map(work: Path, map_name: str, resolution: float, goal, start, map_keys: str = "") -> None:
    """`hpfvva plan` of a scenario whose world is the map file alone, held to the exit-status contract."""
    (work / "s.toml").write_text(f"""name = "m"
command = "plan"
[world]
dims = 2
resolution = {resolution!r}
[[world.obstacles]]
shape = "map"
file = "{map_name}"
{map_keys}[field]
type = "harmonic"
goal = [{goal[0]!r}, {goal[1]!r}]
goal_radius = 0.3
[vehicle]
model = "spherical"
position = [{start[0]!r}, {start[1]!r}, 0.0]
""")
    res = _invoke(["plan", "s.toml", "-o", "out", "--no-plots", "--no-view"], work)
    _contract(res, ("s.toml",))
    if res.exit_code == 2:
        assert not (work / "out").exists()


# ---- map files ---------------------------------------------------------------------------------------------------

CELLS = st.sampled_from(list(".@TGSOW") + ["x", " ", "\t", "é"])


@st.composite
def movingai_maps(draw) -> str:
    h, w = draw(st.integers(1, 12)), draw(st.integers(1, 12))
    rows = ["".join(draw(st.lists(CELLS, min_size=w, max_size=w))) for _ in range(h)]
    header = {"type": "octile", "height": str(h), "width": str(w)}
    for key in draw(st.lists(st.sampled_from(["type", "height", "width"]), max_size=2)):
        header[key] = draw(st.sampled_from(["", "-1", "0", "1e9", "99999999999999999999", "abc", str(h + 1),
                                            str(w - 1)]))
    lines = [f"{k} {v}".strip() for k, v in header.items() if not draw(st.booleans()) or k == "type"]
    if draw(st.booleans()):
        lines = [f"{k} {v}" for k, v in header.items()]
    lines.append("map" if draw(st.integers(0, 9)) else "mop")
    lines += rows
    if draw(st.integers(0, 4)) == 0:
        lines += rows[: draw(st.integers(1, h))]  # rows beyond the declared height
    if draw(st.integers(0, 4)) == 0:
        lines = lines[: draw(st.integers(0, len(lines)))]  # truncated
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("shard", range(2))
def test_any_movingai_map_keeps_the_exit_status_contract(tmp_path_factory, shard):
    @seed(3200 + shard)
    @settings(max_examples=12, **SETTINGS)
    @given(text=movingai_maps(), res=st.sampled_from([1.0, 0.5, 1e-9, 1e308]))
    def check(text, res):
        work = tmp_path_factory.mktemp("mai")
        (work / "m.map").write_text(text, encoding="utf-8")
        _plan_on_map(work, "m.map", 0.5, (0.25, 0.25), (0.75, 0.75), f"resolution_map = {res!r}\n")

    check()


@st.composite
def ros_yamls(draw) -> dict:
    doc = {"image": "m.pgm", "resolution": 0.5, "origin": [0.0, 0.0, 0.0], "negate": 0, "occupied_thresh": 0.65,
           "free_thresh": 0.196}
    for key in draw(st.lists(st.sampled_from(sorted(doc) + ["mode"]), max_size=3, unique=True)):
        choice = draw(st.integers(0, 2))
        if choice == 0:
            doc.pop(key, None)
        else:
            doc[key] = draw(st.sampled_from(EXTREMES + ["trinary", "scale", "raw", "1e-1", [0.0, 0.0], [1e308] * 3]))
    return doc


@pytest.mark.parametrize("shard", range(1))
def test_any_ros_map_yaml_keeps_the_exit_status_contract(tmp_path_factory, shard):
    from PIL import Image

    @seed(3300 + shard)
    @settings(max_examples=12, **SETTINGS)
    @given(doc=ros_yamls(), pixels=st.lists(st.sampled_from([0, 205, 254, 100]), min_size=16, max_size=16))
    def check(doc, pixels):
        import yaml

        work = tmp_path_factory.mktemp("ros")
        Image.fromarray(np.array(pixels, dtype=np.uint8).reshape(4, 4)).save(work / "m.pgm")
        (work / "m.yaml").write_text(yaml.safe_dump(doc))
        _plan_on_map(work, "m.yaml", 0.25, (0.3, 0.3), (1.5, 1.5))

    check()


# ---- export of damaged folders -----------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def exported_folders(tmp_path_factory) -> dict[str, Path]:
    """A plan folder (a grid, an origin) and a run folder, written once for the module."""
    base = tmp_path_factory.mktemp("export-src")
    maze = base / "maze.toml"
    maze.write_text((SCENARIOS / "maze-2d.toml").read_text() + '\n')
    out = {}
    for name, cmd, src in (("plan", "plan", SCENARIOS / "maze-2d.toml"), ("run", "run", FAST)):
        res = CliRunner().invoke(cli, [cmd, str(src), "-o", str(base / name), "--no-plots", "--no-view"])
        assert res.exit_code == 0, res.output
        s = json.loads((base / name / "scenario.json").read_text())
        s.setdefault("world", {})["origin"] = {"lat": 47.4, "lon": 8.5, "alt": 400.0}
        (base / name / "scenario.json").write_text(json.dumps(s))
        out[name] = base / name
    return out


DAMAGE = ["delete", "truncate", "garbage", "json-key", "empty", "npz-key"]


@pytest.mark.parametrize("shard", range(2))
def test_export_of_any_damaged_folder_keeps_the_exit_status_contract(tmp_path_factory, exported_folders, shard):
    @seed(3400 + shard)
    @settings(max_examples=14, **SETTINGS)
    @given(which=st.sampled_from(["plan", "run"]), fmt=st.sampled_from(["qgc", "mavlink", "geojson", "kml", "csv"]),
           damages=st.lists(st.tuples(st.sampled_from(["scenario.json", "summary.json", "path.csv", "field.npz",
                                                       "trajectory.csv"]),
                                      st.sampled_from(DAMAGE), st.sampled_from(EXTREMES), st.integers(0, 400)),
                            max_size=3),
           tolerance=st.sampled_from([None, "0", "-1", "nan", "1e308", "0.5"]),
           route=st.sampled_from(["path", "shortened"]))
    def check(which, fmt, damages, tolerance, route):
        work = tmp_path_factory.mktemp("exp")
        folder = work / "o"
        shutil.copytree(exported_folders[which], folder)
        for name, how, value, cut in damages:
            p = folder / name
            if not p.exists():
                continue
            if how == "delete":
                p.unlink()
            elif how == "truncate":
                p.write_bytes(p.read_bytes()[:cut])
            elif how == "garbage":
                p.write_bytes(os.urandom(cut))
            elif how == "empty":
                p.write_bytes(b"")
            elif how == "npz-key" and name.endswith(".npz"):  # one array of field.npz (obstacles_wkb, margin, ...)
                try:
                    with np.load(p) as z:
                        arrays = dict(z)
                except (OSError, ValueError):
                    continue
                key = sorted(arrays)[cut % len(arrays)]
                arrays[key] = (np.frombuffer(os.urandom(cut % 64 + 1), np.uint8) if cut % 2
                               else np.asarray(value if isinstance(value, float) else np.nan))
                np.savez(p.with_suffix(".tmp.npz"), **arrays)
                p.with_suffix(".tmp.npz").replace(p)
            elif name.endswith(".json"):
                try:
                    doc = json.loads(p.read_text())
                except ValueError:
                    continue
                if isinstance(doc, dict) and doc:
                    key = sorted(doc)[cut % len(doc)]
                    doc[key] = value
                    p.write_text(json.dumps(doc))
        target = work / "mission.out"
        args = ["export", str(folder), "--format", fmt, "-o", str(target), "--allow-failed", "--route", route]
        if tolerance is not None:
            args += ["--tolerance", tolerance]
        res = _invoke(args, work)
        _contract(res)
        if res.exit_code != 0:
            assert not target.exists()
        else:
            assert target.is_file() and "nan" not in target.read_text().lower()

    check()


# ---- sweep options -----------------------------------------------------------------------------------------------

VARY_KEYS = ["controller.k_u", "controller.k_lambda", "simulation.t_end", "field.speed", "vehicle.state.v",
             "vehicle.position", "nosuch.key", "controller", "vehicles.0.name", ""]
VARY_VALUES = ["1,2", "1:2:3", "1:2:0", "1:2:99999999999", "a,b", "true", ",", "", "1e308", "-1", "nan", "inf",
               "1:nan:2", "0.5"]


@pytest.mark.parametrize("shard", range(1))
def test_any_sweep_options_keep_the_exit_status_contract(tmp_path_factory, shard):
    fast = tmp_path_factory.mktemp("sweep-src") / "fast.toml"
    fast.write_text(FAST.read_text().replace("t_end = 40.0", "t_end = 1.0"))

    @seed(3500 + shard)
    @settings(max_examples=10, **SETTINGS)
    @given(vary=st.lists(st.tuples(st.sampled_from(VARY_KEYS), st.sampled_from(VARY_VALUES)), max_size=2),
           seeds=st.sampled_from([None, "0", "2", "-3", "x"]), jobs=st.sampled_from(["1", "0"]))
    def check(vary, seeds, jobs):
        work = tmp_path_factory.mktemp("sw")
        args = ["sweep", str(fast), "-o", "out", "--no-plots", "--no-progress", "--jobs", jobs]
        for k, v in vary:
            args += ["--vary", f"{k}={v}"]
        if seeds is not None:
            args += ["--seeds", seeds]
        res = _invoke(args, work)
        _contract(res)
        if res.exit_code == 2:
            assert not (work / "out").exists()
        elif res.exit_code == 0:
            assert (work / "out" / "sweep.csv").is_file()

    check()


# ---- batches and signals (real processes) ----------------------------------------------------------------------


@seed(3600)
@settings(max_examples=4, **SETTINGS)
@given(picks=st.lists(st.sampled_from(["good", "bad-key", "bad-toml", "missing-file", "dup-name"]), min_size=1,
                      max_size=3))
def test_any_batch_keeps_the_exit_status_contract(tmp_path_factory, picks):
    work = tmp_path_factory.mktemp("batch")
    files = []
    for i, kind in enumerate(picks):
        p = work / f"s{i}.toml"
        text = FAST.read_text().replace("t_end = 40.0", "t_end = 1.0")
        if kind == "bad-key":
            text = text.replace("[controller]", "[controller]\nk_q = 1.0")
        elif kind == "bad-toml":
            text = text + "\n[[[\n"
        elif kind == "missing-file":
            text = text.replace("[field]", '[[world.obstacles]]\nshape = "map"\nfile = "nowhere.map"\n[field]')
        p.write_text(text)
        files.append(str(p))
    r = subprocess.run([hpfvva_exe(), "batch", *files, "-o", str(work / "b"), "--no-plots", "--jobs", "2"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode in (0, 1, 2) and "Traceback" not in r.stderr, r.stderr
    rows = json.loads((work / "b" / "batch.json").read_text())["scenarios"]
    assert len(rows) == len(files)
    bad = {"bad-key", "bad-toml", "missing-file"}
    for kind, row in zip(picks, rows, strict=True):
        assert (row["status"] == "bad_input") == (kind in bad), row
    if all(k in bad for k in picks):
        assert r.returncode == 2


@seed(3700)
@settings(max_examples=3, **SETTINGS)
@given(delay=st.floats(0.0, 4.0), sig=st.sampled_from([signal.SIGINT, signal.SIGTERM]))
def test_a_signal_at_any_moment_leaves_the_old_folder_or_the_new_one(tmp_path_factory, delay, sig):
    work = tmp_path_factory.mktemp("sig")
    out = work / "o"
    proc = subprocess.Popen([hpfvva_exe(), "run", str(ROOT / "python" / "hpfvva" / "data" / "quickstart.toml"),
                             "-o", str(out), "--no-view"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(delay)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert "Traceback" not in err, err
    if proc.returncode < 0:  # the signal came before the interpreter had its handlers: it ended with nothing done
        assert proc.returncode == -sig and not out.exists() and err == ""
    else:
        assert proc.returncode in (0, 1), err  # SIGTERM is answered as Ctrl-C is
    if proc.returncode == 1:
        assert err.strip().splitlines()[-1] == "hpfvva: interrupted; no output was written"
    if out.exists():  # the whole folder, never a part of one
        assert (out / "summary.json").is_file() and (out / "trajectory.csv").is_file()
    assert sorted(p.name for p in work.iterdir()) in ([], ["o"])  # no temporary sibling left behind
