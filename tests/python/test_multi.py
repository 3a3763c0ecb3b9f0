"""Several vehicles (figs. 21-24): replanned avoidance of a non-cooperative vehicle, outputs."""

from __future__ import annotations

import csv
import json

import hpfvva
import numpy as np
from conftest import ROOT


def test_avoiding_vehicle_keeps_its_distance_and_the_analysis_is_reused(cli, scenarios_dir, tmp_path):
    path = scenarios_dir / "paper" / "fig21-24-antipodal.toml"
    out = tmp_path / "anti"
    res = cli("run", str(path), "-o", str(out), "--check")
    assert res.returncode == 0, res.stdout + res.stderr
    s = json.loads((out / "summary.json").read_text())
    assert set(s["vehicles"]) == {"a", "b"}
    assert s["min_separation"] >= 1.5
    rp = s["replanning"]["a"]
    assert rp["replans"] >= 50 and rp["symbolic_analyses"] == 1  # one symbolic analysis for every replan
    for name in ("a", "b"):
        with open(out / f"trajectory-{name}.csv") as fh:
            rows = list(csv.reader(fh))
        assert rows[0] == ["t", "x", "y", "z", "v", "gamma", "psi", "F_T", "F_N", "sigma", "vx_ref", "vy_ref",
                           "vz_ref", "vx_cmd", "vy_cmd", "vz_cmd"]
    sep = np.genfromtxt(out / "separation.csv", delimiter=",", names=True)
    a = np.genfromtxt(out / "trajectory-a.csv", delimiter=",", names=True)
    b = np.genfromtxt(out / "trajectory-b.csv", delimiter=",", names=True)
    d = np.hypot(a["x"] - b["x"], a["y"] - b["y"])
    assert np.allclose(sep["d_a_b"], d)  # the separation file is the distance of the two trajectory files
    assert sep["d_a_b"].min() == s["min_separation"] or abs(sep["d_a_b"].min() - s["min_separation"]) < 1e-9
    assert {"trajectories_3d.png", "separation.png", "speeds.png"} <= {p.name for p in out.iterdir()}


def test_without_avoidance_the_vehicles_meet(scenarios_dir, tmp_path):
    text = (scenarios_dir / "paper" / "fig21-24-antipodal.toml").read_text().replace("avoid = true", "avoid = false")
    (tmp_path / "s.toml").write_text(text)
    r = hpfvva.run(hpfvva.load_scenario(tmp_path / "s.toml"))
    s = r.summary()
    assert s["min_separation"] < 1.5  # the avoidance above is what kept them apart
    # contract v3: both end where they collided (held there, not flown through each other)
    assert [r.t[-1] for r in r.runs] == [r.runs[0].t[-1]] * 2 and r.runs[0].t[-1] < 10.0
    assert s["arrival_time"] is None and all(v["arrival_time"] is None for v in s["vehicles"].values())
    # contract v2: a separation below the radii sum is a collision, for both vehicles and overall
    assert s["status"] == "collided"
    assert {v["status"] for v in s["vehicles"].values()} == {"collided"}
    assert "below the radii sum 1.5" in s["vehicles"]["a"]["message"]


def test_avoid_needs_a_harmonic_field(cli, scenarios_dir, tmp_path):
    text = (scenarios_dir / "paper" / "fig21-24-antipodal.toml").read_text().replace(
        "avoid = false", "avoid = true")
    (tmp_path / "s.toml").write_text(text)
    res = cli("run", str(tmp_path / "s.toml"), "-o", str(tmp_path / "o"))
    assert res.returncode == 2
    assert "[vehicles.1] avoid" in res.stderr


def test_animation_gif(scenarios_dir, tmp_path):
    from hpfvva.outputs import write_animation
    from hpfvva.plotting import animation
    from PIL import Image

    r = hpfvva.run(hpfvva.load_scenario(scenarios_dir / "paper" / "fig21-24-antipodal.toml"))
    write_animation(tmp_path / "a.gif", *animation(r, frames=8), fps=4)
    with Image.open(tmp_path / "a.gif") as im:
        assert im.n_frames == 8
    assert [p.name for p in tmp_path.iterdir()] == ["a.gif"]  # no temporary left behind


def test_bundled_antipodal_scenarios_are_what_the_tool_writes(tmp_path, scenarios_dir):
    # tools/make_antipodal.py is the one source of scenarios/antipodal/ (the 10-vehicle swaps of issue 27
    # included): a hand edit of a bundled file, or a changed generator, fails here.
    import importlib.util

    spec = importlib.util.spec_from_file_location("make_antipodal", ROOT / "tools" / "make_antipodal.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    written = {p.name: p.read_text() for p in mod.write(tmp_path)}
    bundled = {p.name: p.read_text() for p in (scenarios_dir / "antipodal").glob("*.toml")}
    assert written == bundled
    assert {"antipodal-10-spherical-r4.toml", "antipodal-10-spherical-r5.toml"} <= set(bundled)
