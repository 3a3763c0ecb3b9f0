"""The shipped type stubs of the compiled module are what pybind11-stubgen makes of the module now."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

SHIPPED = Path(__file__).resolve().parents[2] / "python" / "hpfvva" / "_core"


def test_stubs_are_current(tmp_path):
    subprocess.run([sys.executable, "-m", "pybind11_stubgen", "hpfvva._core", "-o", str(tmp_path)], check=True,
                   capture_output=True)
    made = tmp_path / "hpfvva" / "_core"
    names = sorted(p.name for p in made.glob("*.pyi"))
    assert names == sorted(p.name for p in SHIPPED.glob("*.pyi")), "run tools/gen_stubs.sh"
    for name in names:
        assert (made / name).read_text() == (SHIPPED / name).read_text(), f"{name} is stale: run tools/gen_stubs.sh"
