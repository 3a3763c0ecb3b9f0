"""hpfvva: harmonic potential field planning and virtual-velocity-attractor control of UAVs.

The pipeline, one module a stage: scenario (the typed description) -> translate (to the core's settings)
-> planning (eq. 1-4) / simulation (eq. 5-18) -> outputs.

    >>> import hpfvva
    >>> sc = hpfvva.load_scenario("scenarios/maze-2d.toml")
    >>> p = hpfvva.plan(sc)
    >>> p.status, p.summary()["flat_cells"]
    >>> p.field.sample([[0.5, 0.5]])["reference_velocity"]
"""

from dataclasses import dataclass

from . import translate
from .errors import ScenarioError
from .expect import check_expectations
from .planning import Field, Plan, plan
from .plants import ModelPlant, Plant, SampledController, SampledPlant
from .results import PlanResult, SimulationResult
from .scenario import Scenario, json_schema, parse_scenario, read_scenario
from .simulation import FlightLoop, Run, RunResult, run
from .sweeps import sweep
from .translate import Prepared, prepare


def __getattr__(name: str):
    """__version__, read from the installed metadata when first asked for (importlib.metadata scans every installed
    distribution: not at every command's start)."""
    if name == "__version__":
        from importlib.metadata import PackageNotFoundError, version

        try:
            return version("hpfvva")
        except PackageNotFoundError:  # pragma: no cover - running from a source tree without installing
            return "0+unknown"
    raise AttributeError(f"module 'hpfvva' has no attribute {name!r}")


def load_scenario(path) -> Scenario:
    """Read and validate a scenario file, the checks that need the core included (ScenarioError: one line
    naming the file, the table and the key)."""
    sc = read_scenario(path)
    translate.check(sc)
    return sc


def scenario_schema() -> dict:
    """The JSON Schema of the scenario format, with the core's defaults filled in."""
    return json_schema(translate.defaults())


@dataclass(frozen=True)
class ModelParameter:
    name: str
    default: float
    meaning: str


@dataclass(frozen=True)
class ModelInfo:
    """A built-in vehicle model of the core (eq. 5): its local states, controls and parameters."""

    name: str
    description: str
    states: tuple[str, ...]
    controls: tuple[str, ...]
    params: tuple[ModelParameter, ...]


def models() -> list[ModelInfo]:
    """Every built-in vehicle model (what `[vehicle] model` names)."""
    from . import _core

    return [ModelInfo(d.name, d.description, tuple(d.states), tuple(d.controls),
                      tuple(ModelParameter(p.name, float(p.default), p.meaning) for p in d.params))
            for d in _core.control.list_models()]


def mpi_world() -> tuple[int, int]:
    """Start MPI (under mpiexec) in this thread and return (rank, size): the multigrid solves are split over the
    ranks; every rank runs the same command."""
    from . import _core

    return tuple(_core.planner.mpi_world())


def quickstart_scenario():
    """Path of the bundled quick-start scenario (what `hpfvva run` flies without arguments)."""
    from pathlib import Path

    return Path(__file__).with_name("data") / "quickstart.toml"


__all__ = [
    "Field", "FlightLoop", "ModelInfo", "ModelParameter", "ModelPlant", "Plan", "PlanResult", "Plant", "Prepared",
    "Run", "RunResult", "SampledController", "SampledPlant", "Scenario", "ScenarioError", "SimulationResult",
    "check_expectations",
    "load_scenario", "models", "mpi_world", "parse_scenario", "plan", "prepare", "quickstart_scenario", "run",
    "scenario_schema", "sweep",
]
