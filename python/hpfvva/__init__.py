"""hpfvva: harmonic potential field planning and virtual-velocity-attractor control of UAVs.

    >>> import hpfvva
    >>> sc = hpfvva.load_scenario("scenarios/maze-2d.toml")
    >>> p = hpfvva.plan(sc)
    >>> p.status, p.summary()["flat_cells"]
    >>> p.field.sample([[0.5, 0.5]])["reference_velocity"]
"""

from . import _core
from .errors import ScenarioError
from .expect import check_expectations
from .planning import Field, Plan, plan
from .scenario import Scenario, load_scenario
from .simulation import Run, RunResult, run

__version__ = "0.1.0"


def quickstart_scenario():
    """Path of the bundled quick-start scenario (what `hpfvva run` flies without arguments)."""
    from pathlib import Path

    return Path(__file__).with_name("data") / "quickstart.toml"

__all__ = [
    "Field", "Plan", "Run", "RunResult", "Scenario", "ScenarioError", "check_expectations", "load_scenario", "plan",
    "quickstart_scenario", "run", "_core",
]
