"""The pure scenario layer: typed, validated on assignment, short reprs, and its JSON Schema."""

from __future__ import annotations

import ast
import json
import tomllib
from pathlib import Path

import hpfvva
import jsonschema
import pytest

ROOT = Path(__file__).resolve().parents[2]
BUNDLED = sorted((ROOT / "scenarios").rglob("*.toml")) + [hpfvva.quickstart_scenario()]


def test_the_scenario_package_imports_no_core():
    # Nothing in hpfvva/scenario imports the compiled core or the modules that use it.
    folder = Path(hpfvva.__file__).with_name("scenario")
    for src in folder.glob("*.py"):
        for node in ast.walk(ast.parse(src.read_text())):
            if isinstance(node, ast.ImportFrom):
                names = [node.module or ""] + [a.name for a in node.names]
                assert not any(n.split(".")[-1] in ("_core", "translate", "planning", "simulation") for n in names), src
            if isinstance(node, ast.Import):
                assert not any("_core" in a.name for a in node.names), src


def test_assignment_is_validated_like_the_file():
    sc = hpfvva.load_scenario(ROOT / "scenarios" / "quickstart.toml")
    with pytest.raises(ValueError, match="greater than 0"):
        sc.controller.k_u = -1.0
    with pytest.raises(ValueError, match="valid number"):
        sc.simulation.t_end = "long"
    with pytest.raises(ValueError, match="finite"):
        sc.field.speed = float("nan")
    sc.controller.k_u = 3.0  # a valid value is kept and reaches the core
    assert hpfvva.translate.controller_settings(sc, sc.flights[0],
                                                hpfvva.translate.model(sc, sc.flights[0])).k_u == 3.0


@pytest.mark.parametrize("path", BUNDLED, ids=lambda p: p.stem)
def test_every_bundled_scenario_validates_against_the_schema(path):
    schema = hpfvva.scenario_schema()
    jsonschema.validate(tomllib.loads(path.read_text()), schema)


def test_schema_rejects_what_the_loader_rejects():
    schema = hpfvva.scenario_schema()
    raw = tomllib.loads((ROOT / "scenarios" / "quickstart.toml").read_text())
    raw["world"]["resoluton"] = 0.1
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(raw, schema)
    assert schema["$defs"]["Controller"]["properties"]["k_u"]["default"] == 1.0  # the core's default


def test_schema_command(cli, tmp_path):
    res = cli("schema")
    assert res.returncode == 0 and json.loads(res.stdout)["title"] == "hpfvva scenario"
    res = cli("schema", "-o", str(tmp_path / "s.json"))
    assert res.returncode == 0 and json.loads((tmp_path / "s.json").read_text())["type"] == "object"


def test_reprs_are_short():
    sc = hpfvva.load_scenario(ROOT / "scenarios" / "quickstart.toml")
    r = hpfvva.run(sc)
    p = hpfvva.plan(hpfvva.load_scenario(ROOT / "scenarios" / "maze-2d.toml"))
    for obj in (sc, sc.world, sc.field, r, r.runs[0], p, p.field):
        assert len(repr(obj)) < 200, repr(obj)
    assert "converged" in repr(r) and "quickstart" in repr(sc)


def test_assignment_is_checked_against_the_rest_of_the_scenario():
    sc = hpfvva.load_scenario(ROOT / "scenarios" / "maze-2d.toml")
    goal = sc.field.goal.copy()
    with pytest.raises(hpfvva.ScenarioError, match=r"\[field\] goal: must have 2 entries, got 3"):
        sc.field.goal = [1.0, 2.0, 3.0]
    assert (sc.field.goal == goal).all()  # the refused value is not kept
    with pytest.raises(hpfvva.ScenarioError, match=r"\[world\] lower: must have 3 entries"):
        sc.world.dims = 3
    assert sc.world.dims == 2
    # What needs the core (a goal inside an obstacle) is checked when the scenario is used.
    sc.field.goal = [5.0, 2.2]  # inside the second wall of the maze
    with pytest.raises(hpfvva.ScenarioError, match=r"\[field\] goal: lies inside an obstacle"):
        hpfvva.plan(sc)


def test_one_top_level_package():
    from importlib.metadata import distribution

    files = distribution("hpfvva").files
    top = {f.parts[0] for f in files if not f.parts[0].endswith(".dist-info") and f.parts[0] not in ("..", "bin")}
    assert top == {"hpfvva", "hpfvva_entry"}, top  # the package and the command's import-free entry point
