"""Contract v3, "Models a user writes" (issue 30): `[vehicle] model = "FILE.py:NAME"`, a CasADi model compiled into
a shared library and flown by the core. The built-in models written again as files (examples/models/) fly bundled
scenarios to the built-in's trajectory; the cache compiles once; bad model files are one line, exit 2."""

from __future__ import annotations

import os
from pathlib import Path

import hpfvva
import numpy as np
import pytest
from conftest import ROOT, SCENARIOS

pytest.importorskip("casadi")

EXAMPLES = ROOT / "examples" / "models"
AS_FILE = {"fixed_wing": f"{EXAMPLES / 'fixed_wing.py'}:FixedWing",
           "fixed_wing_aero": f"{EXAMPLES / 'fixed_wing_aero.py'}:FixedWingAero",
           "spherical": f"{EXAMPLES / 'spherical.py'}:Spherical"}


@pytest.fixture(autouse=True)
def _cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("HPFVVA_CACHE", str(tmp_path_factory.getbasetemp() / "hpfvva-cache"))


def _fly(path: Path, as_file: bool, t_end: float, rtol: float = 1e-12) -> list[np.ndarray]:
    sc = hpfvva.load_scenario(path)
    for f in sc.flights:
        if as_file:
            f.vehicle.model = AS_FILE[f.vehicle.model]
    sc.simulation.t_end = min(sc.simulation.t_end, t_end)
    sc.simulation.rtol, sc.simulation.atol = rtol, rtol * 1e-2
    res = hpfvva.run(sc)
    return [np.column_stack([r.t, r.position, r.local_state, r.control]) for r in res.runs]


@pytest.mark.parametrize("name", ["paper/fig14-20-fixed-wing-line", "paper/fig21-24-head-on", "fixed-wing-loiter",
                                  "paper/fig25-29-spherical-target", "paper/fig46-matched-start", "quickstart"])
def test_a_built_in_written_as_a_file_flies_the_built_in_s_trajectory(name):
    # Each column of (t, P, lambda, u) within 1e-9 of its largest value, at rtol 1e-12 (at rtol 1e-10 the two
    # differ by up to 6e-9 on the line: CasADi's generated code and Eigen's AutoDiff round differently, and the
    # integrator's steps follow; docs/user-models.md).
    built, user = _fly(SCENARIOS / f"{name}.toml", False, 12.0), _fly(SCENARIOS / f"{name}.toml", True, 12.0)
    for a, b in zip(built, user, strict=True):
        assert a.shape == b.shape
        scale = np.maximum(np.max(np.abs(a), axis=0), 1e-300)
        assert np.max(np.abs(a - b) / scale) < 1e-9


def test_the_aero_fixed_wing_as_a_file_agrees_with_the_built_in():
    from hpfvva._core import control
    from hpfvva.user_models import make

    built = control.make_model("fixed_wing_aero", {"mass": 2.0, "C_D": 0.03})
    user = make(EXAMPLES / "fixed_wing_aero.py", "FixedWingAero", {"mass": 2.0, "C_D": 0.03})
    rng = np.random.default_rng(2)
    for _ in range(10):
        lam, u = np.array([rng.uniform(0.5, 2), *rng.uniform(-0.5, 0.5, 2)]), rng.normal(size=3)
        assert np.allclose(user.local_dynamics(lam, u), built.local_dynamics(lam, u), rtol=1e-13, atol=1e-14)
        assert np.allclose(user.actuation_jacobian(lam, u), built.actuation_jacobian(lam, u), rtol=1e-13, atol=1e-14)
        assert np.allclose(user.state_jacobian(lam), built.state_jacobian(lam), rtol=1e-13, atol=1e-14)
    assert user.stall_speed == built.stall_speed == 0.3 and user.name == "FixedWingAero"


def test_a_second_run_compiles_nothing(tmp_path, monkeypatch):
    import subprocess

    from hpfvva import user_models

    monkeypatch.setenv("HPFVVA_CACHE", str(tmp_path / "cache"))
    calls = []
    real = subprocess.run
    monkeypatch.setattr(user_models.subprocess, "run", lambda *a, **k: calls.append(a) or real(*a, **k))
    src = tmp_path / "m.py"
    src.write_text((EXAMPLES / "fixed_wing.py").read_text())
    user_models.make(src, "FixedWing", {})
    user_models.make(src, "FixedWing", {"mass": 3.0})  # params are inputs of the library: the same one
    assert len(calls) == 1
    libs = list((tmp_path / "cache" / "models").glob("*/model.so"))
    assert len(libs) == 1
    src.write_text(src.read_text() + "\n# changed\n")
    user_models.make(src, "FixedWing", {})
    assert len(calls) == 2 and len(list((tmp_path / "cache" / "models").glob("*/model.so"))) == 2


BAD = {
    "does not import": ("raise RuntimeError('boom')\n", "does not import"),
    "no such name": ("class Other:\n    pass\n", "defines no 'Craft'"),
    "twice": ("class Craft:\n    states = ['v', 'v']\n    controls = ['u']\n"
              "    def G(self, l, p): return [l[0], 0, 0]\n    def F(self, l, u, p): return [u[0], u[0]]\n",
              "names 'v' twice"),
    "shape": ("class Craft:\n    states = ['v']\n    controls = ['u']\n    def G(self, l, p): return [l[0], 0]\n"
              "    def F(self, l, u, p): return [u[0]]\n", "G gives 2 x 1; it must give 3 entries"),
    "not casadi": ("import math\nclass Craft:\n    states = ['v']\n    controls = ['u']\n"
                   "    def G(self, l, p): return [math.cos(l[0]), 0, 0]\n    def F(self, l, u, p): return [u[0]]\n",
                   "holds NaN or infinity as a constant"),
    "state and control": ("class Craft:\n    states = ['v']\n    controls = ['v']\n"
                          "    def G(self, l, p): return [l, 0, 0]\n    def F(self, l, u, p): return [u[0]]\n",
                          "as a state and as a control"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_a_bad_model_file_is_one_line_naming_it(cli, tmp_path, case):
    source, needle = BAD[case]
    (tmp_path / "craft.py").write_text(source)
    text = (SCENARIOS / "paper" / "fig25-29-spherical-target.toml").read_text().replace(
        'model = "spherical"', 'model = "craft.py:Craft"')
    path = tmp_path / "s.toml"
    path.write_text(text)
    r = cli("run", str(path), "-o", str(tmp_path / "o"), env={"HPFVVA_CACHE": str(tmp_path / "cache")})
    lines = [x for x in r.stderr.splitlines() if x.strip()]
    assert r.returncode == 2 and len(lines) == 1, r.stderr
    assert "craft.py" in lines[0] and needle in lines[0] and "[vehicle] model" in lines[0], lines[0]
    assert not (tmp_path / "o").exists()


def test_params_out_of_their_bounds_and_unknown_ones_are_one_line(cli, tmp_path):
    base = (SCENARIOS / "paper" / "fig14-20-fixed-wing-line.toml").read_text().replace(
        'model = "fixed_wing"', f'model = "{AS_FILE["fixed_wing"]}"')
    for params, needle in (("{ mass = -1.0, g = 9.81 }", "params.mass"), ("{ mass = 1.0, wing = 2.0 }", "params.wing")):
        path = tmp_path / "s.toml"
        path.write_text(base.replace("params = { mass = 1.0, g = 9.81 }", f"params = {params}"))
        r = cli("run", str(path), "-o", str(tmp_path / "o"), env={"HPFVVA_CACHE": str(tmp_path / "cache")})
        lines = [x for x in r.stderr.splitlines() if x.strip()]
        assert r.returncode == 2 and len(lines) == 1 and needle in lines[0], r.stderr


def test_a_compile_failure_gives_the_compiler_s_first_error(tmp_path, monkeypatch):
    from hpfvva import user_models

    monkeypatch.setenv("HPFVVA_CACHE", str(tmp_path / "cache"))
    monkeypatch.setenv("CC", str(tmp_path / "cc"))
    (tmp_path / "cc").write_text("#!/bin/sh\necho 'model.c:1:1: error: this compiler refuses' >&2\nexit 1\n")
    os.chmod(tmp_path / "cc", 0o755)
    with pytest.raises(user_models.ModelFileError, match="does not compile: model.c:1:1: error: this compiler"):
        user_models.make(EXAMPLES / "fixed_wing.py", "FixedWing", {})
    assert not list((tmp_path / "cache").rglob("model.so"))  # nothing half-written


def test_models_lists_a_file_s_models(cli):
    r = cli("models", str(EXAMPLES / "fixed_wing.py"))
    assert r.returncode == 0, r.stderr
    assert "FixedWing" in r.stdout and "states (lambda): v, gamma, psi" in r.stdout and "mass = 1" in r.stdout
