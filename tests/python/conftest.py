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


@pytest.fixture
def cli():
    return run_cli


@pytest.fixture
def scenarios_dir() -> Path:
    return SCENARIOS
