"""hpfvva: harmonic potential field planning and virtual-velocity-attractor control of UAVs.

The pipeline, one module a stage: scenario (the typed description) -> translate (to the core's settings)
-> planning (eq. 1-4) / simulation (eq. 5-18) -> outputs.

    >>> import hpfvva
    >>> sc = hpfvva.load_scenario("scenarios/maze-2d.toml")
    >>> p = hpfvva.plan(sc)
    >>> p.status, p.summary()["flat_cells"]
    >>> p.field.sample([[0.5, 0.5]])["reference_velocity"]
"""

from importlib.metadata import PackageNotFoundError, version

from . import translate
from .errors import ScenarioError
from .expect import check_expectations
from .planning import Field, Plan, plan
from .scenario import Scenario, json_schema, parse_scenario, read_scenario
from .simulation import Run, RunResult, run
from .sweeps import sweep

try:
    __version__ = version("hpfvva")
except PackageNotFoundError:  # pragma: no cover - running from a source tree without installing
    __version__ = "0+unknown"


def load_scenario(path) -> Scenario:
    """Read and validate a scenario file, the checks that need the core included (ScenarioError: one line
    naming the file, the table and the key)."""
    sc = read_scenario(path)
    translate.check(sc)
    return sc


def scenario_schema() -> dict:
    """The JSON Schema of the scenario format, with the core's defaults filled in."""
    return json_schema(translate.defaults())


def quickstart_scenario():
    """Path of the bundled quick-start scenario (what `hpfvva run` flies without arguments)."""
    from pathlib import Path

    return Path(__file__).with_name("data") / "quickstart.toml"


__all__ = [
    "Field", "Plan", "Run", "RunResult", "Scenario", "ScenarioError", "check_expectations", "load_scenario",
    "parse_scenario", "plan", "quickstart_scenario", "run", "scenario_schema", "sweep",
]
