from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "scenarios"


def hpfvva_exe() -> str:
    exe = Path(sys.executable).with_name("hpfvva")
    return str(exe) if exe.exists() else "hpfvva"


def run_cli(*args: str, cwd: Path | None = None, env: dict | None = None) -> subprocess.CompletedProcess:
    full_env = dict(os.environ)
    full_env.update(env or {})
    return subprocess.run([hpfvva_exe(), *args], capture_output=True, text=True, cwd=cwd, env=full_env, timeout=600)


def assert_bad_input(path: Path, needles: list[str]) -> None:
    """Loading the scenario at `path` is refused in one line that starts with the file and holds every needle."""
    import hpfvva

    with pytest.raises(hpfvva.ScenarioError) as err:
        hpfvva.load_scenario(path)
    msg = str(err.value)
    assert "\n" not in msg and msg.startswith(str(path)), msg
    for needle in needles:
        assert needle in msg, msg


@pytest.fixture
def cli():
    return run_cli


@pytest.fixture
def scenarios_dir() -> Path:
    return SCENARIOS
