"""Issue 11: [solver] method = "multigrid" (HYPRE PFMG-PCG) gives the direct solve's field and path (eq. (1), (3)
and (4)), keeps flat_cells 0 on the deep maze (its unresolved remainder re-solved), reports what it used; bad
[solver] input is one line naming the key; under mpiexec -n 2 the solve is split over the ranks, the result is one
rank's and only rank 0 writes."""

from __future__ import annotations

import json
import math
import os
import subprocess

import hpfvva
import numpy as np
import pytest
from conftest import SCENARIOS, hpfvva_exe
from hypothesis import given, settings
from hypothesis import strategies as st


def _plan(name: str, method: str) -> hpfvva.Plan:
    sc = hpfvva.load_scenario(SCENARIOS / name)
    sc.solver.method = method
    return hpfvva.plan(sc)


@pytest.mark.parametrize("name", ["maze-2d.toml", "room-3d.toml", "weighted-detour.toml"])
def test_multigrid_gives_the_direct_field_and_path(name):
    direct, mg = _plan(name, "direct"), _plan(name, "multigrid")
    sd, sm = direct.summary(), mg.summary()
    assert sd["solver"]["method"] == "direct" and sm["solver"]["method"] == "multigrid"
    assert sm["solver"]["iterations"] > 0 and sm["solver"]["relative_residual"] <= 1e-10
    assert sd["solver"]["iterations"] is None
    assert sm["solver"]["peak_memory_mib"] > 0 and sm["solver"]["ranks"] == 1
    assert sm["status"] == sd["status"] == "reached"
    assert sm["flat_cells"] == 0
    a, b = direct.field.log_attraction, mg.field.log_attraction
    ok = np.isfinite(a)
    assert np.array_equal(ok, np.isfinite(b))
    # ln W to the solver's tolerance (relative accuracy of W, also 10^-114 deep in the maze)
    assert np.max(np.abs(a[ok] - b[ok])) < 1e-4
    assert sm["path_length"] == pytest.approx(sd["path_length"], rel=1e-5)


def test_the_maze_remainder_is_resolved_again(scenarios_dir):
    s = _plan("maze-2d.toml", "multigrid").summary()
    # 1 - V falls to 10^-114 at the start: far below what a 1e-10 solve resolves; the remainder is solved again
    assert s["solver"]["levels"] >= 2 and s["solver"]["deep_unknowns"] > 0
    assert s["solver"]["min_log_attraction"] < np.log(1e-100)


def test_auto_keeps_the_direct_solver_for_small_problems():
    assert _plan("room-3d.toml", "auto").summary()["solver"]["method"] == "direct"


@pytest.mark.parametrize(("table", "message"), [
    ('[solver]\nmethod = "amg"\n', "[solver] method"),
    ('[solver]\nmethod = "multigrid"\ntolerance = 0.5\n', "[solver] tolerance: must lie in (0, 0.001), got 0.5"),
])
def test_bad_solver_input_is_one_line(tmp_path, cli, table, message):
    src = (SCENARIOS / "maze-2d.toml").read_text()
    path = tmp_path / "bad.toml"
    path.write_text(src + "\n" + table)
    r = cli("plan", str(path), "-o", str(tmp_path / "out"))
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and "Traceback" not in r.stderr
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("name", ["one-way-band.toml", "one-way-against.toml"])
def test_the_eq3_iteration_by_multigrid_is_the_direct_one(name):
    direct, mg = _plan(name, "direct"), _plan(name, "multigrid")
    sd, sm = direct.summary(), mg.summary()
    assert sm["solver"]["method"] == "multigrid" and sm["solver"]["iterations"] > 0
    for key in ("status", "iterations", "backward_nodes", "region_nodes"):
        assert sm["directional"][key] == sd["directional"][key], key
    assert sm["status"] == sd["status"] and sm["flat_cells"] == 0
    assert sm["path_length"] == pytest.approx(sd["path_length"], rel=1e-4)


def test_auto_takes_multigrid_for_a_large_3d_grid():
    sc = hpfvva.load_scenario(SCENARIOS / "room-3d.toml")
    sc.world.resolution = 0.05  # 600,000 unknowns
    s = hpfvva.plan(sc).summary()
    assert s["solver"]["method"] == "multigrid" and s["status"] == "reached" and s["flat_cells"] == 0
    assert s["solver"]["unknowns"] > 150_000


MPI_ENV = {"OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1",
           "OMPI_MCA_rmaps_base_oversubscribe": "1"}


def _mpiexec(ranks: int, *args: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, **MPI_ENV)
    return subprocess.run(["mpiexec", "-n", str(ranks), hpfvva_exe(), *args], capture_output=True, text=True,
                          env=env, timeout=600)


def test_mpiexec_splits_the_plan_over_two_ranks_and_only_rank_0_writes(tmp_path, cli):
    path = tmp_path / "room.toml"
    path.write_text((SCENARIOS / "room-3d.toml").read_text() + '\n[solver]\nmethod = "multigrid"\n')
    one = cli("plan", str(path), "-o", str(tmp_path / "one"), "--no-plots")
    two = _mpiexec(2, "plan", str(path), "-o", str(tmp_path / "two"), "--no-plots")
    assert one.returncode == 0 and two.returncode == 0, two.stderr
    assert len(two.stdout.strip().splitlines()) == len(one.stdout.strip().splitlines())  # rank 0 alone speaks
    assert sorted(p.name for p in tmp_path.iterdir()) == ["one", "room.toml", "two"]
    assert sorted(p.name for p in (tmp_path / "two").iterdir()) == sorted(p.name for p in (tmp_path / "one").iterdir())
    s1, s2 = (json.loads((tmp_path / d / "summary.json").read_text()) for d in ("one", "two"))
    assert s1["solver"]["ranks"] == 1 and s2["solver"]["ranks"] == 2
    # each rank classified its own slab only, and the gathered node kinds are the whole grid's
    assert s1["solver"]["classification_ranks"] == 1 and s2["solver"]["classification_ranks"] == 2
    assert s2["status"] == s1["status"] == "reached" and s2["flat_cells"] == 0
    assert s2["path_length"] == pytest.approx(s1["path_length"], rel=1e-5)
    f1, f2 = (np.load(tmp_path / d / "field.npz") for d in ("one", "two"))
    assert np.array_equal(f1["kind"], f2["kind"])
    a, b = f1["log_attraction"], f2["log_attraction"]
    ok = np.isfinite(a)
    assert np.array_equal(ok, np.isfinite(b)) and np.max(np.abs(a[ok] - b[ok])) < 1e-5


@pytest.mark.parametrize("name", ["turtlebot3-turned"])
def test_a_map_classified_in_slabs_over_two_ranks_is_the_whole_maps(tmp_path, cli, name):
    # A ROS map turned by its yaw (2-D image cells): each rank marks the nodes of its own slab, cells that cross the
    # slabs' seam included; the kinds gathered are one process's, node for node. (Voxel maps, as an OctoMap's
    # leaves become: the C++ test Geometry.SlabMarkingIsTheWholeMasksSlab.)
    text = (SCENARIOS / f"{name}.toml").read_text().replace('file = "maps/', f'file = "{SCENARIOS}/maps/')
    path = tmp_path / f"{name}.toml"
    path.write_text(text + '\n[solver]\nmethod = "multigrid"\n')
    one = cli("plan", str(path), "-o", str(tmp_path / "one"), "--no-plots")
    two = _mpiexec(2, "plan", str(path), "-o", str(tmp_path / "two"), "--no-plots")
    assert one.returncode == 0 and two.returncode == 0, two.stderr
    s1, s2 = (json.loads((tmp_path / d / "summary.json").read_text()) for d in ("one", "two"))
    assert (s1["solver"]["classification_ranks"], s2["solver"]["classification_ranks"]) == (1, 2)
    f1, f2 = (np.load(tmp_path / d / "field.npz") for d in ("one", "two"))
    assert np.array_equal(f1["kind"], f2["kind"]) and (f1["kind"] == 1).any()
    assert [s1[k] for k in ("cells", "free_cells", "reachable_cells", "goal_cells")] == \
        [s2[k] for k in ("cells", "free_cells", "reachable_cells", "goal_cells")]


def test_mpiexec_runs_the_replanning_flight_on_two_ranks(tmp_path, cli):
    # The avoiding vehicle's replans are collective multigrid solves: every rank flies the same run.
    path = tmp_path / "head-on.toml"
    path.write_text((SCENARIOS / "paper" / "fig21-24-head-on.toml").read_text()
                    + '\n[solver]\nmethod = "multigrid"\n')
    one = cli("run", str(path), "-o", str(tmp_path / "one"), "--no-plots")
    two = _mpiexec(2, "run", str(path), "-o", str(tmp_path / "two"), "--no-plots")
    assert one.returncode == 0 and two.returncode == 0, two.stderr
    s1, s2 = (json.loads((tmp_path / d / "summary.json").read_text()) for d in ("one", "two"))
    r1, r2 = s1["replanning"]["a"], s2["replanning"]["a"]
    assert r1["method"] == r2["method"] == "multigrid" and r1["replans"] == r2["replans"] > 20
    assert r2["replan_seconds"] > 0 and r2["cold_solve_seconds"] > 0 and r2["symbolic_analyses"] == 0
    assert r1["ranks"] == 1 and r2["ranks"] == 2
    assert s2["status"] == s1["status"] == "converged"
    assert s1["solver"]["ranks"] == 1 and s2["solver"]["ranks"] == 2 and s2["solver"]["method"] == "multigrid"
    assert s2["solver"]["iterations"] > 0 and s2["solver"]["peak_memory_mib"] > 0
    assert s2["min_separation"] == pytest.approx(s1["min_separation"], abs=1e-3)


SMALL_CITY = """name = "small-city"
[world]
dims = 3
lower = [0.0, 0.0, 0.0]
upper = [16.0, 16.0, 8.0]
resolution = 0.5
[[world.obstacles]]
shape = "box"
min = [4.0, 3.0, 0.0]
max = [7.0, 9.0, 6.0]
[[world.obstacles]]
shape = "box"
min = [9.0, 8.0, 0.0]
max = [12.0, 13.0, 7.0]
[field]
type = "harmonic"
goal = [14.0, 14.0, 3.0]
goal_radius = 1.0
speed = 1.5
[vehicle]
model = "spherical"
position = [2.0, 2.0, 3.0]
state = { v = 0.05, theta = 0.7853981633974483 }
[controller]
k_u = 4.0
k_lambda = 4.0
[sensing]
range = 3.0
rate = 5.0
[simulation]
t_end = 8.0
output_dt = 0.05
"""


def test_mpiexec_flies_the_sensing_run_on_two_ranks(tmp_path, cli):
    # A sensing vehicle's replans are collective multigrid solves on the map it has seen: every rank senses and
    # flies the same run, and the outputs are one rank's (docs/sensing.md: two ranks took the 65^3 city of
    # bench/sensing.py from 0.305 - 0.330 s a replan to 0.183 - 0.225 s on a 2-core Xeon).
    path = tmp_path / "small-city.toml"
    path.write_text(SMALL_CITY)
    one = cli("run", str(path), "-o", str(tmp_path / "one"), "--no-plots")
    two = _mpiexec(2, "run", str(path), "-o", str(tmp_path / "two"), "--no-plots")
    assert one.returncode == 0 and two.returncode == 0, two.stderr
    s1, s2 = (json.loads((tmp_path / d / "summary.json").read_text()) for d in ("one", "two"))
    e1, e2 = s1["sensing"], s2["sensing"]
    assert e1["replan_method"] == e2["replan_method"] == "multigrid"
    assert e2["replans"] == e1["replans"] > 5 and e2["known_fraction"] == e1["known_fraction"] > 0.01
    assert e2["replan_seconds"] > 0 and e2["replan_ranks"] == 2 and e1["replan_ranks"] == 1
    assert s2["status"] == s1["status"]
    assert e2["path_length"] == pytest.approx(e1["path_length"], rel=1e-6)
    k1, k2 = (np.load(tmp_path / d / "known_map.npz") for d in ("one", "two"))
    assert all(np.array_equal(k1[name], k2[name]) for name in ("state", "seen_time", "truth"))  # the same map
    assert np.max(np.abs(k1["flown"] - k2["flown"])) < 1e-5  # the same flight, to the solver's tolerance


def test_batch_under_mpiexec_is_refused_in_one_line(tmp_path, cli):
    r = cli("batch", str(SCENARIOS / "maze-2d.toml"), "-o", str(tmp_path / "b"), env={"OMPI_COMM_WORLD_SIZE": "2"})
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "mpiexec" in r.stderr
    assert not (tmp_path / "b").exists()


def test_a_deep_maze_too_large_for_auto_to_solve_directly_keeps_flat_cells_0(tmp_path):
    # 32 walls on 600^2 cells (361,201 nodes: auto takes multigrid); 1 - V falls to 10^-1327 at the start. The
    # first solve resolves the goal's corridors; the remainder goes to the direct extended-range solve.
    from test_planner_api import maze_scenario

    sc = maze_scenario(tmp_path, 32, 600)
    s = hpfvva.plan(sc).summary()
    assert s["solver"]["method"] == "multigrid" and s["solver"]["levels"] >= 3
    assert s["flat_cells"] == 0 and s["status"] == "reached"
    assert s["solver"]["min_log_attraction"] < math.log(1e-300) * 4


def _four_rooms(path, method: str):
    """Four walls across x, each with one small window in alternating corners (the world of test_multigrid.cpp's
    LargeThreeDimensionalRemainder... test, with the default margin): 1 - V falls to about 10^-46 in the first
    room."""
    walls = []
    for wall in range(1, 5):
        lo = 0.25 if wall % 2 else 3.25
        x0, x1 = wall - 0.1, wall + 0.1
        for a, b in (([x0, -1.0, -1.0], [x1, lo, 5.0]), ([x0, lo + 0.5, -1.0], [x1, 5.0, 5.0]),
                     ([x0, lo, -1.0], [x1, lo + 0.5, lo]), ([x0, lo, lo + 0.5], [x1, lo + 0.5, 5.0])):
            walls.append(f'[[world.obstacles]]\nshape = "box"\nmin = {a}\nmax = {b}\n')
    path.write_text('name = "four-rooms"\ncommand = "plan"\n[world]\ndims = 3\nlower = [0.0, 0.0, 0.0]\n'
                    'upper = [5.0, 4.0, 4.0]\nresolution = 0.125\n' + "".join(walls)
                    + '[field]\ntype = "harmonic"\ngoal = [4.6, 2.0, 2.0]\ngoal_radius = 0.25\n'
                    '[vehicle]\nmodel = "spherical"\nposition = [0.5, 2.0, 2.0]\n'
                    f'[solver]\nmethod = "{method}"\n')
    return path


def test_a_large_3d_remainder_is_solved_by_multigrid_on_one_and_two_ranks(tmp_path, cli):
    # The remainder (W below 10^3 x tolerance after the first solve) is too large for a quick 3-D factor: multigrid
    # levels on its bounding box, then the direct solve. The field is the direct plan's, on one rank and on two.
    outs = {}
    for tag, method, ranks in (("direct", "direct", 1), ("one", "multigrid", 1), ("two", "multigrid", 2)):
        path = _four_rooms(tmp_path / f"{tag}.toml", method)
        args = ("plan", str(path), "-o", str(tmp_path / tag), "--no-plots")
        r = cli(*args) if ranks == 1 else _mpiexec(ranks, *args)
        assert r.returncode == 0, r.stderr
        outs[tag] = (json.loads((tmp_path / tag / "summary.json").read_text()),
                     np.load(tmp_path / tag / "field.npz")["log_attraction"])
    (sd, fd), (s1, f1), (s2, f2) = outs["direct"], outs["one"], outs["two"]
    assert s1["solver"]["deep_multigrid_levels"] >= 1 and s2["solver"]["deep_multigrid_levels"] >= 1
    assert sd["solver"]["deep_multigrid_levels"] == 0
    assert s1["solver"]["levels"] > 1 + s1["solver"]["deep_multigrid_levels"]  # the direct solve finished it
    assert s2["solver"]["ranks"] == 2
    assert sd["flat_cells"] == s1["flat_cells"] == s2["flat_cells"] == 0
    assert s1["status"] == s2["status"] == sd["status"] == "reached"
    assert sd["solver"]["min_log_attraction"] < math.log(1e-20)
    ok = np.isfinite(fd)
    assert np.array_equal(ok, np.isfinite(f1)) and np.array_equal(ok, np.isfinite(f2))
    assert np.max(np.abs(f1[ok] - fd[ok])) < 1e-3  # a level's floor: 10^3 x its tolerance
    assert np.max(np.abs(f2[ok] - f1[ok])) < 1e-5
    assert s1["path_length"] == pytest.approx(sd["path_length"], rel=1e-4)


def test_an_iterated_field_reports_the_level_counts_of_its_last_solve(tmp_path, cli):
    # The drift field iterates eq. (1) with a conductivity; every iterate of the four-rooms world has a deep
    # remainder. The summary's level counts describe the final field's solve (deep_multigrid_levels a part of
    # levels, as for a single solve), while the CG iterations add up over the iterates.
    path = _four_rooms(tmp_path / "drift.toml", "multigrid")
    path.write_text(path.read_text().replace('type = "harmonic"', 'type = "drift"\ndrift_gain = 1.0')
                    + "[wind]\nmean = [0.0, 0.3, 0.0]\n")
    r = cli("plan", str(path), "-o", str(tmp_path / "out"), "--no-plots")
    assert r.returncode == 0, r.stderr
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["drift"]["iterations"] >= 3 and s["status"] == "reached" and s["flat_cells"] == 0
    solver = s["solver"]
    assert 1 <= solver["deep_multigrid_levels"] <= solver["levels"] - 1
    assert solver["iterations"] > s["drift"]["iterations"] * 10  # every iterate's CG iterations, added up


@settings(max_examples=60, deadline=None, derandomize=True)
@given(value=st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10, 10), st.text(max_size=5),
                       st.booleans()),
       method=st.sampled_from(["auto", "direct", "multigrid", "amg", "", "Multigrid"]))
def test_any_solver_table_is_accepted_or_refused_naming_its_key(tmp_path_factory, value, method):
    import tomli_w

    doc = {"solver": {"method": method, "tolerance": value}}
    path = tmp_path_factory.mktemp("solver") / "s.toml"
    path.write_text((SCENARIOS / "maze-2d.toml").read_text() + "\n" + tomli_w.dumps(doc))
    good_method = method in ("auto", "direct", "multigrid")
    good_tolerance = (isinstance(value, float | int) and not isinstance(value, bool) and math.isfinite(value)
                      and 0 < value < 1e-3)
    try:
        sc = hpfvva.load_scenario(path)
    except hpfvva.ScenarioError as exc:
        assert not (good_method and good_tolerance), str(exc)
        line = str(exc)
        assert "\n" not in line and str(path) in line
        assert ("[solver] method" in line) if not good_method else ("[solver] tolerance" in line), line
        return
    assert good_method and good_tolerance
    assert sc.solver.method == method and sc.solver.tolerance == value


@pytest.mark.parametrize("dims", [2, 3])
def test_the_bound_multigrid_solver_reproduces_a_harmonic_quadratic(dims):
    # The discrete Laplacian is exact on quadratics, so with a harmonic quadratic's values on the boundary the
    # discrete solution is that quadratic at every node: a closed form the solver cannot influence.
    from hpfvva import _core

    upper = [1.0, 0.75, 0.5 if dims == 3 else 0.0]
    g = _core.geometry.Grid.from_box(dims, [0.0, 0.0, 0.0], upper, 1.0 / 32)
    axes = np.meshgrid(*[np.asarray(g.lower)[k] + g.spacing * np.arange(n) for k, n in enumerate(g.shape[:dims])],
                       indexing="ij")
    x, y = axes[0], axes[1]
    z = axes[2] if dims == 3 else 0.0 * x
    u = 1.0 + x * x - y * y + 0.5 * x * y - 0.3 * z + (z * z - x * x - 0.7 * y * z if dims == 3 else 0.0)
    boundary = np.zeros(u.shape, bool)
    for k in range(dims):
        index = [slice(None)] * dims
        for end in (0, -1):
            index[k] = end
            boundary[tuple(index)] = True
    mg = _core.planner.MultigridSolver(g, 1e-12, 200)
    mg.set_operator(boundary.astype(np.uint8))
    w = mg.solve(np.where(boundary, u, 0.0)).reshape(u.shape)
    assert 0 < mg.iterations < 40 and mg.relative_residual <= 1e-12 and mg.ranks == 1
    assert np.max(np.abs(w - u)) < 1e-9
    with pytest.raises(ValueError, match="one entry per grid node"):
        mg.solve(np.zeros(7))
    stingy = _core.planner.MultigridSolver(g, 1e-12, 1)
    stingy.set_operator(boundary.astype(np.uint8))
    with pytest.raises(RuntimeError, match="did not reach the relative residual"):
        stingy.solve(np.where(boundary, u, 0.0))
