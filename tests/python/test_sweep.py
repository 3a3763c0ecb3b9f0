"""Sweeps (contract v2, "Sweeps and Monte Carlo"): every row equals the same run flown alone by hpfvva.run (which
solves its own field), rows do not depend on the number of workers or on Dask, a field is solved once, a dead
worker is a failed row, and the command line writes sweep.csv, sweep.json and the plots."""

from __future__ import annotations

import json
import math
import os

import hpfvva
import numpy as np
import pandas as pd
import pytest
from hpfvva import sweeps as sweep_mod
from hpfvva.sweeps import parse_values, set_key, sweep, wilson
from hypothesis import given, settings
from hypothesis import strategies as st

OUTCOMES = ["status", "final_distance", "t_final", "arrival_time", "min_clearance", "max_abs_control"]


@pytest.fixture(scope="module")
def quickstart():
    sc = hpfvva.load_scenario(hpfvva.quickstart_scenario())
    sc.simulation.t_end = 15.0  # enough to arrive (12 s), half the time
    return sc


def alone(sc, **values):
    """The run of one row, flown by hpfvva.run on its own copy: the field solved again, nothing shared."""
    one = hpfvva.load_scenario(sc.path)
    one.simulation.t_end = sc.simulation.t_end
    for key, value in values.items():
        set_key(one, key, value)
    return hpfvva.run(one).summary()


def test_rows_equal_runs_flown_alone_and_the_field_is_solved_once(quickstart):
    df = sweep(quickstart, {"controller.k_u": [2.0, 8.0], "controller.k_lambda": [4.0, 8.0]}, jobs=1, progress=False)
    assert df.attrs["fields_solved"] == 1
    assert list(df.columns[:3]) == ["controller.k_u", "controller.k_lambda", "seed"]
    assert list(zip(df["controller.k_u"], df["controller.k_lambda"], strict=True)) == [
        (2.0, 4.0), (2.0, 8.0), (8.0, 4.0), (8.0, 8.0)]  # the product, in the order given
    assert quickstart.controller.k_u == hpfvva.load_scenario(quickstart.path).controller.k_u  # caller's unchanged
    for _, row in df.iloc[[0, 3]].iterrows():
        s = alone(quickstart, **{"controller.k_u": row["controller.k_u"], "controller.k_lambda":
                                 row["controller.k_lambda"]})
        assert row["status"] == s["status"]
        assert row["final_distance"] == pytest.approx(s["final_distance"], rel=1e-9, abs=1e-12)
        assert row["arrival_time"] == pytest.approx(s["arrival_time"], rel=1e-9)
        assert row["max_abs_control"] == pytest.approx(max(s["max_abs_control"].values()), rel=1e-9)


def test_a_key_that_changes_the_field_replans_once_per_distinct_field(quickstart):
    df = sweep(quickstart, {"field.goal": [[5.2, 1.0, 0.8], [5.2, 1.2, 0.8]], "field.speed": [0.4, 0.5]}, jobs=1,
               progress=False)
    assert df.attrs["fields_solved"] == 2  # speed shapes only the reference, not the potential
    row = df.iloc[3]
    s = alone(quickstart, **{"field.goal": [5.2, 1.2, 0.8], "field.speed": 0.5})
    assert row["final_distance"] == pytest.approx(s["final_distance"], rel=1e-9, abs=1e-12)


def test_rows_do_not_depend_on_the_number_of_workers(quickstart):
    vary = {"controller.k_u": [2.0, 4.0, 6.0, 8.0]}
    one = sweep(quickstart, vary, jobs=1, progress=False)
    two = sweep(quickstart, vary, jobs=2, progress=False)
    pd.testing.assert_frame_equal(one.drop(columns="wall_seconds"), two.drop(columns="wall_seconds"))


def test_seeds_set_the_noise_seed_and_match_the_bundled_seed(scenarios_dir):
    sc = hpfvva.load_scenario(scenarios_dir / "paper" / "fig38-42-spiral-noise.toml")
    df = sweep(sc, seeds=[41, 42], jobs=2, progress=False)
    assert list(df["seed"]) == [41, 42]
    bundled = hpfvva.run(hpfvva.load_scenario(sc.path)).summary()  # seed 42 in the file
    assert df.iloc[1]["final_distance"] == pytest.approx(bundled["final_distance"], rel=1e-9)
    assert df.iloc[0]["final_distance"] != pytest.approx(df.iloc[1]["final_distance"], rel=1e-6)
    # issue 31: the sweep's figures pass the figure audit; the histogram has units
    from hpfvva.figure_audit import audit
    from hpfvva.plotting import finish

    for name, fig in sweep_mod.figures(df, []):
        finish(fig)
        assert audit(fig, name) == []
        if name == "final_distance.png":
            assert fig.axes[0].get_xlabel().startswith("final distance [m]")


def test_a_worker_that_dies_is_a_failed_row_and_the_sweep_goes_on(quickstart, monkeypatch):
    real = sweep_mod.simulation.run

    def dies_on_4(sc, plans=None):
        if sc.controller.k_u == 4.0:
            os._exit(9)  # a crash: the process is gone, no Python exception
        return real(sc, plans)

    monkeypatch.setattr(sweep_mod.simulation, "run", dies_on_4)  # forked workers inherit it
    df = sweep(quickstart, {"controller.k_u": [2.0, 4.0, 8.0]}, jobs=2, progress=False)
    assert list(df["status"]) == ["converged", "failed", "converged"]
    assert "worker process died" in df.iloc[1]["message"]


def test_a_run_that_raises_is_a_failed_row(quickstart, monkeypatch):
    real = sweep_mod.simulation.run

    def raises(sc, plans=None):
        if sc.controller.k_u == 4.0:
            raise MemoryError
        return real(sc, plans)

    monkeypatch.setattr(sweep_mod.simulation, "run", raises)
    df = sweep(quickstart, {"controller.k_u": [4.0, 8.0]}, jobs=1, progress=False)
    assert list(df["status"]) == ["failed", "converged"] and df.iloc[0]["message"] == "out of memory"


def test_dask_local_cluster_gives_the_same_rows(quickstart):
    distributed = pytest.importorskip("distributed")
    vary = {"controller.k_u": [2.0, 8.0]}
    local = sweep(quickstart, vary, jobs=1, progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cl, \
            distributed.Client(cl) as client:
        remote = sweep(quickstart, vary, client=client, progress=False)
        # the field was solved here, once, and shipped: the workers never planned
        assert remote.attrs["fields_solved"] == 1
    pd.testing.assert_frame_equal(local.drop(columns="wall_seconds"), remote.drop(columns="wall_seconds"))


def test_fleet_rows_carry_each_vehicle(scenarios_dir):
    sc = hpfvva.load_scenario(scenarios_dir / "antipodal" / "antipodal-02-spherical.toml")
    names = [v.name for v in sc.vehicles]
    df = sweep(sc, {f"vehicles.{names[0]}.controller.k_u": [sc.vehicles[0].controller.k_u or 8.0]}, jobs=1,
               progress=False)
    assert "min_separation" in df
    for n in names:
        assert f"{n}.status" in df and f"{n}.final_distance" in df
    s = hpfvva.run(hpfvva.load_scenario(sc.path)).summary()
    assert df.iloc[0]["status"] == s["status"]
    assert df.iloc[0]["min_separation"] == pytest.approx(s["min_separation"], rel=1e-9)


# ---- the command line ------------------------------------------------------------------------------------------


def test_cli_sweep_writes_csv_json_and_plots(cli, tmp_path, scenarios_dir):
    out = tmp_path / "sw"
    res = cli("sweep", str(scenarios_dir / "paper" / "fig38-42-spiral-noise.toml"), "--vary",
              "controller.k_u=1.5,2", "--seeds", "3", "-o", str(out), "--jobs", "2", "--no-progress")
    assert res.returncode == 0, res.stderr
    df = pd.read_csv(out / "sweep.csv")
    assert len(df) == 6 and list(df["seed"]) == [0, 1, 2, 0, 1, 2]
    summary = json.loads((out / "sweep.json").read_text())
    assert summary["runs"] == 6 and sum(summary["overall"]["status"].values()) == 6
    by = summary["by_value"]["controller.k_u"]
    assert [b["value"] for b in by] == [1.5, 2]
    for b in by:
        ok = b["status"].get("converged", 0)
        assert b["success_rate"] == pytest.approx(ok / 3)
        lo, hi = b["success_ci95"]
        assert lo <= b["success_rate"] <= hi
    names = {p.name for p in out.iterdir()}
    assert {"outcomes-controller.k_u.png", "status-controller.k_u.png", "success-controller.k_u.png",
            "final_distance.png"} <= names
    assert "nan" not in (out / "sweep.csv").read_text().lower()


def test_records_come_as_runs_finish_not_after_the_last(quickstart, monkeypatch):
    # issue 32: a sweep streams its rows. The first record is handed over when one run has been flown, not all.
    flown = []
    real = sweep_mod.simulation.run

    def counted(sc, plans=None):
        flown.append(sc.controller.k_u)
        return real(sc, plans)

    monkeypatch.setattr(sweep_mod.simulation, "run", counted)
    runs = sweep_mod.SweepRuns(quickstart, {"controller.k_u": [2.0, 4.0, 8.0]})
    records = runs.records(jobs=1, progress=False)
    first = next(records)
    assert first["controller.k_u"] == 2.0 and flown == [2.0]
    assert [r["controller.k_u"] for r in records] == [4.0, 8.0] and flown == [2.0, 4.0, 8.0]


def test_rows_finished_out_of_order_are_handed_over_in_the_product_order():
    pairs = [(2, {"v": 2}), (0, {"v": 0}), (3, {"v": 3}), (1, {"v": 1}), (4, {"v": 4})]
    seen = []
    for i, row in sweep_mod._in_order(iter(pairs)):
        seen.append((i, row["v"]))
    assert seen == [(0, 0), (1, 1), (2, 2), (3, 3), (4, 4)]
    # each as soon as every earlier one has come: 0 at the second pair, 1 to 3 at the fourth
    gen = sweep_mod._in_order(iter(pairs))
    assert next(gen)[0] == 0


def test_the_streamed_sweep_csv_is_what_the_dataframe_writes(cli, tmp_path, quickstart):
    src = tmp_path / "q.toml"
    src.write_text(quickstart.path.read_text().replace("t_end = 30.0", "t_end = 15.0"))
    out = tmp_path / "sw"
    res = cli("sweep", str(src), "--vary", "controller.k_u=2,8", "--vary", "field.speed=0.4,0.5", "-o", str(out),
              "--jobs", "2", "--no-progress", "--no-plots")
    assert res.returncode == 0, res.stderr
    df = sweep(hpfvva.load_scenario(src), {"controller.k_u": [2, 8], "field.speed": [0.4, 0.5]}, jobs=1,
               progress=False)
    streamed = pd.read_csv(out / "sweep.csv", keep_default_na=False)
    written = pd.read_csv(__import__("io").StringIO(df.to_csv(index=False, na_rep="")), keep_default_na=False)
    assert list(streamed.columns) == list(written.columns)
    pd.testing.assert_frame_equal(streamed.drop(columns="wall_seconds"), written.drop(columns="wall_seconds"))
    summary = json.loads((out / "sweep.json").read_text())
    assert summary == json.loads(json.dumps(sweep_mod.summarize(df, ["controller.k_u", "field.speed"])))


@pytest.mark.parametrize(("args", "says"), [
    (["--vary", "controller.nope=1,2"], "--vary controller.nope: unknown key 'controller.nope'"),
    (["--vary", "controller.k_u"], "expected KEY=VALUES"),
    (["--vary", "controller.k_u=x,y"], "must be a number"),
    (["--vary", "vehicles.a.controller.k_u=1"], "the scenario has no [[vehicles]]"),
    (["--vary", "simulation.noise.seed=1"], "no [simulation.noise] table"),
    (["--seeds", "0"], "--seeds: must be at least 1"),
])
def test_cli_sweep_bad_input_is_one_line_exit_2(cli, tmp_path, args, says):
    out = tmp_path / "sw"
    res = cli("sweep", str(hpfvva.quickstart_scenario()), *args, "-o", str(out), "--no-progress")
    assert res.returncode == 2, res.stderr
    assert len(res.stderr.strip().splitlines()) == 1 and says in res.stderr, res.stderr
    assert not out.exists()


# ---- properties -----------------------------------------------------------------------------------------------


@given(a=st.floats(-1e6, 1e6), b=st.floats(-1e6, 1e6), n=st.integers(1, 50))
def test_ranges_give_n_values_from_a_to_b(a, b, n):
    v = parse_values(f"{a!r}:{b!r}:{n}")
    assert len(v) == n and v[0] == pytest.approx(a)
    if n > 1:
        assert v[-1] == pytest.approx(b)


@given(items=st.lists(st.one_of(st.integers(-1000, 1000), st.floats(allow_nan=False, allow_infinity=False)),
                      min_size=1, max_size=8))
def test_comma_lists_keep_their_numbers_in_order(items):
    v = parse_values(",".join(repr(x) for x in items))
    assert v == pytest.approx(items)


@settings(max_examples=80, deadline=None)
@given(key=st.text(alphabet="abcdefghijklmnopqrstuvwxyz_.", min_size=1, max_size=30),
       value=st.one_of(st.floats(allow_nan=False), st.integers(), st.text(max_size=5), st.booleans()))
def test_any_key_and_value_is_applied_or_refused_with_a_scenario_error(quickstart, key, value):
    sc = hpfvva.load_scenario(quickstart.path)
    try:
        set_key(sc, key, value)
    except hpfvva.ScenarioError as exc:
        assert str(exc).startswith(f"{sc.path}: --vary {key}:")


def test_wilson_interval_against_its_closed_form():
    for k, n in ((0, 10), (7, 10), (77, 100), (100, 100)):
        z = 1.959963984540054
        p = k / n
        centre = (p + z * z / (2 * n)) / (1 + z * z / n)
        half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
        lo, hi = wilson(k, n)
        assert lo == pytest.approx(max(0.0, centre - half), abs=1e-9)
        assert hi == pytest.approx(min(1.0, centre + half), abs=1e-9)
    assert np.isnan(wilson(0, 0)[0])
