"""Bad input: exit status 2, one line naming file, table and key, no traceback, nothing written."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

BASE = """
[world]
dims = 2
lower = [0.0, 0.0]
upper = [4.0, 3.0]
resolution = 0.1
{world_extra}

[[world.obstacles]]
shape = "sphere"
center = [2.0, 1.5]
radius = 0.5
{obstacle_extra}

[field]
type = "harmonic"
goal = {goal}
{field_extra}

[vehicle]
model = "spherical"
position = {position}
{vehicle_extra}
"""


def scenario(tmp_path, name="s.toml", goal="[3.5, 1.5]", position="[0.5, 1.5, 1.0]", world_extra="",
             obstacle_extra="", field_extra="", vehicle_extra="", raw=None):
    path = tmp_path / name
    path.write_text(raw if raw is not None else BASE.format(goal=goal, position=position, world_extra=world_extra,
                                                            obstacle_extra=obstacle_extra, field_extra=field_extra,
                                                            vehicle_extra=vehicle_extra))
    return path


CASES = {
    "unknown key with suggestion": (dict(world_extra="resoluton = 0.2"), ["[world]", "resoluton", "resolution"]),
    "unknown field key": (dict(field_extra="goal_radus = 0.2"), ["[field]", "goal_radus", "goal_radius"]),
    "wrong type": (dict(world_extra='boundary = 3'), ["[world]", "boundary", "string"]),
    "wrong enum": (dict(world_extra='boundary = "opne"'), ["[world]", "boundary", "open"]),
    "vector length": (dict(goal="[3.5, 1.5, 2.0]"), ["[field]", "goal", "2 entries"]),
    "non-finite": (dict(field_extra="speed = nan"), ["[field]", "speed", "finite"]),
    "infinite": (dict(field_extra="goal_radius = inf"), ["[field]", "goal_radius", "finite"]),
    "negative radius": (dict(obstacle_extra="", field_extra="goal_radius = -1.0"), ["[field]", "goal_radius",
                                                                                   "positive"]),
    "goal inside obstacle": (dict(goal="[2.0, 1.6]"), ["[field]", "goal", "inside an obstacle"]),
    "start inside obstacle": (dict(position="[2.1, 1.4, 0.0]"), ["[vehicle]", "position", "inside an obstacle"]),
    "goal outside world": (dict(goal="[5.0, 1.0]"), ["[field]", "goal", "outside the world"]),
    "start outside world": (dict(position="[-1.0, 1.0, 0.0]"), ["[vehicle]", "position", "outside the world"]),
    "resolution does not divide": (dict(raw=BASE.replace("resolution = 0.1", "resolution = 0.7").format(
        goal="[3.5, 1.5]", position="[0.5, 1.5, 1.0]", world_extra="", obstacle_extra="", field_extra="",
        vehicle_extra="")), ["[world]", "resolution", "whole number"]),
    "unknown obstacle shape": (dict(raw=BASE.replace('shape = "sphere"', 'shape = "sphre"').format(
        goal="[3.5, 1.5]", position="[0.5, 1.5, 1.0]", world_extra="", obstacle_extra="", field_extra="",
        vehicle_extra="")), ["[world.obstacles.0]", "shape", "sphere"]),
    "cylinder in 2-D": (dict(raw=BASE.replace('shape = "sphere"', 'shape = "cylinder"').format(
        goal="[3.5, 1.5]", position="[0.5, 1.5, 1.0]", world_extra="", obstacle_extra="z_min = 0.0\nz_max = 1.0",
        field_extra="", vehicle_extra="")), ["[world.obstacles.0]", "shape", "3-D"]),
    "missing required key": (dict(raw=BASE.replace("resolution = 0.1", "").format(
        goal="[3.5, 1.5]", position="[0.5, 1.5, 1.0]", world_extra="", obstacle_extra="", field_extra="",
        vehicle_extra="")), ["[world]", "resolution", "missing"]),
    "missing table": (dict(raw="[world]\ndims = 2\nlower = [0.0, 0.0]\nupper = [1.0, 1.0]\nresolution = 0.1\n"),
                      ["vehicle", "missing required table"]),
    "grid too large": (dict(raw=BASE.replace("resolution = 0.1", "resolution = 0.0001").format(
        goal="[3.5, 1.5]", position="[0.5, 1.5, 1.0]", world_extra="", obstacle_extra="", field_extra="",
        vehicle_extra="")), ["[world]", "resolution", "GiB"]),
    "toml syntax": (dict(raw="[world]\ndims = 2\nlower = = [0.0, 0.0]\n"), ["TOML syntax error", "line 3"]),
    "toml unclosed": (dict(raw="[world]\ndims = 2\nlower = [0.0, 0.0\n"), ["TOML syntax error", "line 4"]),
    "unknown top-level table": (dict(raw=BASE.format(goal="[3.5, 1.5]", position="[0.5, 1.5, 1.0]", world_extra="",
                                                     obstacle_extra="", field_extra="", vehicle_extra="")
                                     + "\n[simulaton]\nt_end = 3.0\n"), ["simulaton", "simulation"]),
    "negative turn speed": (dict(raw=BASE.format(goal="[3.5, 1.5]", position="[0.5, 1.5, 1.0]", world_extra="",
                                                 obstacle_extra="", field_extra="", vehicle_extra="")
                                 + "\n[controller]\nturn_speed = -0.5\n"), ["[controller]", "turn_speed", "0"]),
    "infinite turn speed": (dict(raw=BASE.format(goal="[3.5, 1.5]", position="[0.5, 1.5, 1.0]", world_extra="",
                                                 obstacle_extra="", field_extra="", vehicle_extra="")
                                 + "\n[controller]\nturn_speed = inf\n"), ["[controller]", "turn_speed", "finite"]),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_input_exits_2_with_one_line(cli, tmp_path, case):
    kwargs, needles = CASES[case]
    path = scenario(tmp_path, **kwargs)
    out = tmp_path / "out"
    res = cli("plan", str(path), "-o", str(out))
    assert res.returncode == 2, (res.stdout, res.stderr)
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, res.stderr
    assert "Traceback" not in res.stderr
    assert str(path) in lines[0]
    for needle in needles:
        assert needle in lines[0], lines[0]
    assert not out.exists()


def test_image_files(cli, tmp_path):
    garbage = tmp_path / "bad.png"
    garbage.write_bytes(b"this is not a png")
    raw = BASE.replace('shape = "sphere"\ncenter = [2.0, 1.5]\nradius = 0.5',
                       'shape = "image"\nfile = "@FILE@"').format(
        goal="[3.5, 1.5]", position="[0.5, 1.5, 1.0]", world_extra="", obstacle_extra="", field_extra="",
        vehicle_extra="")
    for file, needle in (("bad.png", "cannot read image"), ("missing.png", "not found")):
        path = scenario(tmp_path, raw=raw.replace("@FILE@", file))
        res = cli("plan", str(path), "-o", str(tmp_path / "o"))
        assert res.returncode == 2
        line = res.stderr.strip()
        assert "\n" not in line and "[world.obstacles.0] file" in line and needle in line
    # A readable one plans, relative to the scenario file's folder.
    img = np.full((30, 40), 255, np.uint8)
    img[5:25, 18:22] = 0  # a dark wall in the middle
    Image.fromarray(img).save(tmp_path / "map.png")
    path = scenario(tmp_path, raw=raw.replace("@FILE@", "map.png"))
    res = cli("plan", str(path), "-o", str(tmp_path / "ok"), "--no-plots")
    assert res.returncode == 0, res.stderr


def test_missing_scenario_file(cli, tmp_path):
    res = cli("plan", str(tmp_path / "nope.toml"))
    assert res.returncode == 2
    assert res.stderr.count("\n") == 1 and "nope.toml" in res.stderr


def test_bad_union_tags_and_folders_name_the_table(cli, tmp_path):
    path = scenario(tmp_path, raw=BASE.replace('type = "harmonic"', 'type = "harmonik"').format(
        goal="[3.5, 1.5]", position="[0.5, 1.5, 1.0]", world_extra="", obstacle_extra="", field_extra="",
        vehicle_extra=""))
    res = cli("plan", str(path), "-o", str(tmp_path / "o"))
    assert res.returncode == 2 and "[field] type:" in res.stderr and "did you mean 'harmonic'" in res.stderr
    folder = tmp_path / "a-folder.toml"
    folder.mkdir()
    for command in ("plan", "run"):
        res = cli(command, str(folder), "-o", str(tmp_path / "o"))
        assert res.returncode == 2 and res.stderr.count("\n") == 1 and "is a directory" in res.stderr


def test_directional_conductances_that_would_underflow_are_bad_input(cli, scenarios_dir, tmp_path):
    text = (scenarios_dir / "one-way-against.toml").read_text().replace("sigma_backward = 0.01",
                                                                       "sigma_backward = 1e-300")
    path = tmp_path / "s.toml"
    path.write_text(text)
    res = cli("plan", str(path), "-o", str(tmp_path / "o"))
    assert res.returncode == 2 and "[field] sigma_backward:" in res.stderr and "1e-300" in res.stderr
    assert not (tmp_path / "o").exists()
