"""Issue 34: the certificate that decides a multigrid solve's deep remainder (docs/planner.md, "Certified depth").

Its claim, |W - x| <= bound at every node for any x, is checked against the direct extended-range solve (CHOLMOD,
W to its own relative accuracy at every depth) on random worlds and random iterates, also iterates the
multigrid solver never produced; and the planner's certified fields against the direct plan to the accuracy the
docs state (levels x 1e-3 relative), with flat_cells 0 and the same paths."""

from __future__ import annotations

import hpfvva
import numpy as np
import pytest
from conftest import SCENARIOS
from hpfvva import _core
from hypothesis import given, seed, settings
from hypothesis import strategies as st

SETTINGS = {"deadline": None, "derandomize": False}


def _world(dims: int, n: int, boxes: list[tuple[int, int, int, int]], open_boundary: bool):
    """A grid with box obstacles (Dirichlet 0), a goal node pair (Dirichlet 1) and, closed, its rim Dirichlet 0."""
    g = _core.geometry.Grid.from_box(dims, [0.0] * 3, [float(n - 1)] * dims + [0.0] * (3 - dims), 1.0)
    assert tuple(g.shape) == (n,) * dims
    kind = np.zeros((n,) * dims, dtype=np.uint8)
    for a0, a1, b0, b1 in boxes:
        sl = (slice(a0, a1), slice(b0, b1)) + (slice(None),) * (dims - 2)
        kind[sl] = 1
    if not open_boundary:
        for ax in range(dims):
            kind[(slice(None),) * ax + (0,)] = 1
            kind[(slice(None),) * ax + (-1,)] = 1
    goal = (n - 3,) * dims
    kind[goal] = 2
    kind[(n - 4,) + goal[1:]] = 2
    return g, kind


def _truth(g, kind: np.ndarray, open_boundary: bool) -> np.ndarray:
    ln_w = _core.planner.solve_laplacian(g, (kind != 0).astype(np.uint8), (kind == 2).astype(float),
                                         open_boundary, True)
    return np.exp(np.asarray(ln_w).reshape(kind.shape))


boxes = st.lists(st.tuples(st.integers(2, 10), st.integers(3, 14), st.integers(0, 10), st.integers(2, 17)),
                 max_size=5)


@seed(3401)
@settings(max_examples=15, **SETTINGS)
@given(dims=st.sampled_from([2, 3]), walls=boxes, open_boundary=st.booleans(),
       tolerance=st.sampled_from([1e-4, 1e-8, 1e-10]), noise=st.sampled_from([0.0, 1e-14, 1e-8, 1e-3]),
       certificate_tolerance=st.sampled_from([0.3, 1e-2, 1e-6]), seed_=st.integers(0, 2**16))
def test_the_bound_holds_for_any_iterate(dims, walls, open_boundary, tolerance, noise, certificate_tolerance, seed_):
    n = 18 if dims == 3 else 40
    g, kind = _world(dims, n, walls, open_boundary)
    free = kind == 0
    try:
        w = _truth(g, kind, open_boundary)
    except (RuntimeError, ValueError):
        return  # an open pocket touching no Dirichlet node: singular (the planner calls it unreached)
    if open_boundary and not np.all(w[free] > 0):
        return
    mg = _core.planner.MultigridSolver(g, tolerance, 500)
    mg.set_operator((kind != 0).astype(np.uint8), open_boundary)
    values = (kind == 2).astype(float)
    x = mg.solve(values)
    rng = np.random.default_rng(seed_)
    x = x + noise * rng.standard_normal(x.shape) * np.where(rng.random(x.shape) < 0.5, 1.0, x)  # absolute, relative
    cert = mg.certify(values, x, certificate_tolerance)
    if cert["bound"] is None:
        return  # no certificate: the planner falls back to the floor (tested below)
    xd = np.where(kind != 0, values, x)
    err = np.abs(w - xd)[free]
    bound = cert["bound"][free]
    # the claim, with the truth's own rounding (CHOLMOD's extended-range W: ~1e-13 relative) as the only slack
    assert np.all(err <= bound + 1e-12 * w[free]), float(np.max((err - bound) / np.maximum(w[free], 1e-300)))
    assert cert["scale"] > 0
    resolved = cert["resolved"][free]
    # a resolved node is known to 1e-3 relative and has a true rise to a neighbour
    assert np.all(err[resolved] <= 1e-3 * w[free][resolved] * (1 + 1e-9) + 1e-12 * w[free][resolved])


def test_a_wrong_iterate_is_not_certified_as_right():
    # The certificate is about the iterate it is given: an x with one node off by 10% of its value gets a
    # bound at least that large there (or none at all), and that node is not resolved.
    g, kind = _world(2, 40, [(5, 30, 10, 12), (10, 36, 20, 22)], False)
    mg = _core.planner.MultigridSolver(g, 1e-10, 500)
    mg.set_operator((kind != 0).astype(np.uint8))
    values = (kind == 2).astype(float)
    x = mg.solve(values)
    w = _truth(g, kind, False)
    k = (20, 15)
    assert kind[k] == 0 and w[k] > 1e-12
    x[k] *= 1.1
    rough = mg.certify(values, x, 1e-2)  # a rough g needs more repair than its budget: none (plan() tries 1e-6)
    assert rough["bound"] is None or rough["bound"][k] >= abs(w[k] - x[k])
    cert = mg.certify(values, x, 1e-6)
    assert cert["bound"] is not None
    assert cert["bound"][k] >= abs(w[k] - x[k]) and not cert["resolved"][k]
    assert cert["resolved"][kind == 0].mean() > 0.5  # the rest still resolved


def _plans(name: str, certify: bool | str = True):
    sc = hpfvva.load_scenario(SCENARIOS / name)
    sc.solver.method = "direct"
    direct = hpfvva.plan(sc)
    sc.solver.method = "multigrid"
    sc.solver.certify = certify
    certified = hpfvva.plan(sc)
    sc.solver.certify = False
    floor = hpfvva.plan(sc)
    return direct, certified, floor


@pytest.mark.parametrize("name", ["room-3d.toml", "weighted-detour.toml"])
def test_a_certified_plan_is_the_direct_plan_to_the_stated_accuracy(name):
    direct, certified, floor = _plans(name, "always")
    sd, sc_, sf = direct.summary(), certified.summary(), floor.summary()
    assert sf["solver"]["certified"] is False and sf["solver"]["certificate_iterations"] == 0
    if sf["solver"]["deep_unknowns"] == 0:  # nothing below the floor: no certificate is made
        assert sc_["solver"]["certified"] is False and sc_["solver"]["certificate_iterations"] == 0
    else:
        assert sc_["solver"]["certified"] is True and sc_["solver"]["certificate_iterations"] > 0
    assert sd["solver"]["certified"] is None  # no multigrid, no certificate
    assert sc_["flat_cells"] == sf["flat_cells"] == 0 and sc_["status"] == sd["status"] == "reached"
    free = direct.field.kind == 0
    a, b = direct.field.log_attraction[free], certified.field.log_attraction[free]
    assert np.all(np.isfinite(a)) and np.all(np.isfinite(b))
    # docs/planner.md: a node resolved at level k is known to k x 1e-3 relative (the direct levels add nothing)
    assert np.max(np.abs(np.expm1(b - a))) <= sc_["solver"]["levels"] * 1e-3
    assert sc_["path_length"] == pytest.approx(sd["path_length"], rel=1e-3)
    # the certificate leaves less to re-solve than the floor did
    assert sc_["solver"]["deep_unknowns"] < sf["solver"]["deep_unknowns"] or sf["solver"]["deep_unknowns"] == 0


def test_the_bench_city_at_2_m_is_the_direct_plan_with_a_remainder_under_half_the_floor_s(tmp_path):
    # bench/worlds.py's city (seed 3) on a 33^3 grid: W down to ~1e-17, most of it below the floor's 1e-7.
    import sys

    import tomli_w
    from conftest import ROOT

    sys.path.insert(0, str(ROOT / "bench"))
    from worlds import city

    raw = city(10.0, 3, 2.0)
    raw.pop("sensing")
    raw["solver"] = {"method": "direct"}
    path = tmp_path / "city.toml"
    path.write_text(tomli_w.dumps(raw))
    sc = hpfvva.load_scenario(path)
    direct = hpfvva.plan(sc)
    sc.solver.method = "multigrid"
    sc.solver.certify = "always"  # its floor remainder is one the direct solve takes: auto would not certify
    certified = hpfvva.plan(sc)
    sc.solver.certify = False
    floor = hpfvva.plan(sc)
    s, f = certified.summary(), floor.summary()
    assert s["solver"]["certified"] is True and s["flat_cells"] == 0 and s["status"] == "reached"
    assert s["solver"]["deep_unknowns"] * 2 < f["solver"]["deep_unknowns"]
    free = direct.field.kind == 0
    a, b = direct.field.log_attraction[free], certified.field.log_attraction[free]
    assert np.min(a) < np.log(1e-12)
    assert np.max(np.abs(np.expm1(b - a))) <= s["solver"]["levels"] * 1e-3
    assert s["path_length"] == pytest.approx(direct.summary()["path_length"], rel=1e-3)


def test_by_default_a_remainder_the_direct_solve_takes_gets_no_certificate(tmp_path):
    # The certificate costs a CG solve; a floor remainder small enough for the direct solve costs less, so the
    # default certifies only where the floor would need a multigrid level (the 33^3 city's does not).
    direct, certified, floor = _plans("room-3d.toml")
    s, f = certified.summary()["solver"], floor.summary()["solver"]
    assert s["certified"] is False and s["certificate_iterations"] == 0
    assert s["deep_unknowns"] == f["deep_unknowns"] and s["iterations"] == f["iterations"]


def test_a_maze_deeper_than_double_precision_has_no_certificate_and_falls_back_to_the_floor():
    # maze-2d's W falls to 1e-114: g, which bounds the error, would have to be positive over the whole maze, far
    # below what one solve (or a double) holds. No certificate is claimed, and the floor decides as before.
    direct, certified, floor = _plans("maze-2d.toml", "always")
    s = certified.summary()["solver"]
    assert s["certified"] is False and s["certificate_iterations"] > 0
    assert s["deep_unknowns"] == floor.summary()["solver"]["deep_unknowns"]
    assert certified.summary()["flat_cells"] == 0
    a, b = direct.field.log_attraction, certified.field.log_attraction
    ok = np.isfinite(a)
    assert np.max(np.abs(a[ok] - b[ok])) < 1e-4


@pytest.mark.parametrize(("value", "got"), [('"sometimes"', "'sometimes'"), ("1", "1"), ('"true"', "'true'")])
def test_certify_is_true_false_or_always(tmp_path, cli, value, got):
    text = (SCENARIOS / "room-3d.toml").read_text() + f'\n[solver]\nmethod = "multigrid"\ncertify = {value}\n'
    path = tmp_path / "bad.toml"
    path.write_text(text)
    r = cli("plan", str(path), "-o", str(tmp_path / "out"))
    assert r.returncode == 2
    assert r.stderr.strip() == f'hpfvva: {path}: [solver] certify: must be true, false or "always", got {got}'
    assert not (tmp_path / "out").exists() and list(tmp_path.iterdir()) == [path]
