"""Numbers in docs come from code: the tables the tools write from fresh runs match what the committed docs say,
statuses exactly, distances and times to 2% (the docs round to three figures)."""

from __future__ import annotations

import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))

import turn_speed_table  # noqa: E402


def test_turn_speed_table_is_a_fresh_run():
    doc = turn_speed_table.parse(turn_speed_table.committed(turn_speed_table.DOC.read_text()))
    fresh = turn_speed_table.rows()
    assert [r[0].split(" ")[0] for r in doc] == [r[0].split(" ")[0] for r in fresh]
    for (label, status, dist, arrival), (_, f_status, f_dist, f_arrival) in zip(doc, fresh, strict=True):
        assert status == f_status, label
        assert dist == pytest.approx(f_dist, rel=0.02), label
        assert (arrival is None) == (f_arrival is None), label
        if arrival is not None:
            assert arrival == pytest.approx(f_arrival, rel=0.02), label


import paper_table  # noqa: E402


def test_the_comparison_catches_a_drifted_number():
    doc = paper_table.committed(paper_table.DOC.read_text())
    row = next(line for line in doc.splitlines() if line.startswith("| 25-29 |"))
    value = paper_table.numbers(row)[-1]  # the distance from the target
    drifted = doc.replace(row, row.replace(f"{value:.3g}", f"{value * 1.05:.3g}"), 1)
    assert drifted != doc
    assert paper_table.agree(drifted, doc)  # 5% off is caught
    near = doc.replace(row, row.replace(f"{value:.3g}", f"{value * 1.005:.3g}"), 1)
    assert not paper_table.agree(near, doc)  # 0.5% is within the tolerance


import doc_images as paper_figures  # noqa: E402
import paper_prose  # noqa: E402


def test_paper_figures_are_written_by_the_tool():
    shown = set(re.findall(r"img/paper/([\w.-]+\.png)", (ROOT / "docs" / "paper.md").read_text()))
    assert shown == set(paper_figures.FIGURES), "docs/paper.md shows figures tools/doc_images.py does not write"
    assert {p.name for p in paper_figures.OUT.glob("*.png")} == set(paper_figures.FIGURES)


def test_every_image_in_docs_is_written_by_one_script_from_a_run():
    # issue 31: docs/img holds exactly what tools/doc_images.py writes, every doc shows only those, and each image
    # drawn from a run says which run (its scenario and status)
    held = {str(p.relative_to(paper_figures.IMG)) for p in paper_figures.IMG.rglob("*.png")}
    assert held == paper_figures.written(), "docs/img differs from what tools/doc_images.py writes"
    pages = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
    shown = {m for page in pages for m in re.findall(r"img/([\w./-]+\.png)", page.read_text())}
    assert shown <= paper_figures.written(), sorted(shown - paper_figures.written())
    for name, (scenario, _) in paper_figures.OTHER.items():
        drawn = paper_figures.read(paper_figures.IMG / name)
        assert drawn is not None and drawn["scenario"] == scenario, name
        assert drawn["status"] in ("converged", "reached", "timeout", "stalled", "trapped"), name




import printed_gains  # noqa: E402


def test_paper_page_agrees_with_fresh_runs():
    """docs/paper.md's table, its figures, its printed-gains table and its prose against fresh runs, each bundled
    paper scenario flown once for all four (tools/paper_prose.flown is the one cache)."""
    doc = paper_table.committed(paper_table.DOC.read_text())
    bad = paper_table.agree(doc, paper_table.table(paper_table.rows()))
    assert not bad, "docs/paper.md's table differs from a fresh run (python tools/paper_table.py):\n" + "\n".join(bad)
    for name, (scenario, _) in paper_figures.FIGURES.items():
        drawn = paper_figures.read(paper_figures.OUT / name)
        assert drawn is not None, f"{name} carries no {paper_figures.KEY} (python tools/doc_images.py)"
        assert drawn["scenario"] == scenario
        now = paper_figures.provenance(paper_prose.summary(f"{scenario}.toml"), scenario)
        assert drawn["status"] == now["status"], name
        assert drawn["final_distance"] == pytest.approx(now["final_distance"], rel=0.02, abs=1e-12), name
        if now["kinematic_deviation"] is not None:
            for k in ("max", "mean"):
                assert drawn["kinematic_deviation"][k] == pytest.approx(now["kinematic_deviation"][k], rel=0.02), name
    printed = paper_table.doc_blocks.committed(printed_gains.DOC.read_text(), printed_gains.START, printed_gains.END)
    bad = paper_table.agree(printed, printed_gains.table())
    assert not bad, "docs/paper.md's printed-gains table differs from a fresh run (python tools/printed_gains.py):\n" \
        + "\n".join(bad)
    text = paper_prose.DOC.read_text()
    keys = {k for _, k in paper_prose.marked(text)}
    assert len(keys) >= 30
    values = paper_prose.fresh(keys & set(paper_prose.MEASURES))
    bad = paper_prose.disagree(text, values)
    assert not bad, "docs/paper.md's prose differs from a fresh run (python tools/paper_prose.py):\n" + "\n".join(bad)
    # The check can fail: a number 5% off, a status changed and a marker without a measure are each caught.
    said, _ = next((s, k) for s, k in paper_prose.marked(text) if k == "fig45.dev_max")
    off = text.replace(f"{said}<!--=fig45.dev_max-->", f"{float(said) * 1.05:.3g}<!--=fig45.dev_max-->")
    assert any(b.startswith("fig45.dev_max") for b in paper_prose.disagree(off, values))
    flipped = text.replace("`trapped`<!--=", "`converged`<!--=", 1) if "`trapped`<!--=" in text else \
        text.replace("`stalled`<!--=fig25p.status", "`converged`<!--=fig25p.status")
    assert paper_prose.disagree(flipped, values)
    assert paper_prose.disagree(text + "\n1.0<!--=no.such-->\n", values)


def test_the_tailsitter_s_figures_are_a_fresh_run():
    pytest.importorskip("casadi")
    import tailsitter_figures

    assert tailsitter_figures.block(tailsitter_figures.figures()) == tailsitter_figures.committed()


def test_the_solver_floor_table_is_a_fresh_run(tmp_path):
    """docs/benchmarks.md's table from bench/solver_floor.py: the counts it reports (CG iterations, levels, deep
    unknowns, flat cells at 129^3 and 65^3, certified and with the floor) are what a plan gives now; times are
    the machine's and stay the run's."""
    import hpfvva

    sys.path.insert(0, str(ROOT / "bench"))
    import solver_floor

    text = (ROOT / "docs" / "benchmarks.md").read_text()
    a, b = solver_floor.MARKS
    table = text[text.index(a) + len(a): text.index(b)]
    row = re.search(r"\| hpfvva, certified \(default\) \| [\d.]+ \| (\d+) \((\d+) certificate\) \| (\d+) \| "
                    r"([\d,]+) \| \d+ \| (\d+) \|", table)
    line = re.search(r"certified [\d.]+ s \((\d+) levels, ([\d,]+) deep unknowns; the floor [\d.]+ s, "
                     r"([\d,]+)\)", table)
    assert row and line, "the table is not bench/solver_floor.py's"

    def summary(resolution: float, certify: bool) -> dict:
        return hpfvva.plan(hpfvva.load_scenario(solver_floor.scenario(resolution, "multigrid", certify,
                                                                      tmp_path))).summary()

    s = summary(0.5, True)
    sv = s["solver"]
    assert (sv["iterations"], sv["certificate_iterations"], sv["levels"], sv["deep_unknowns"], s["flat_cells"]) == (
        int(row[1]), int(row[2]), int(row[3]), int(row[4].replace(",", "")), int(row[5]))
    c, f = summary(1.0, True)["solver"], summary(1.0, False)["solver"]
    assert (c["levels"], c["deep_unknowns"], f["deep_unknowns"]) == (
        int(line[1]), int(line[2].replace(",", "")), int(line[3].replace(",", "")))


def test_the_replans_first_iterates_are_a_fresh_run():
    """docs/benchmarks.md's CG iterations from three first iterates of a replan (bench/replan_first_iterates.py):
    counts of iterations, the same on any machine."""
    sys.path.insert(0, str(ROOT / "bench"))
    import replan_first_iterates

    text = " ".join((ROOT / "docs" / "benchmarks.md").read_text().split())
    m = re.search(r"from the last field (\d+\.\d+), extrapolated in time (\d+\.\d+), the last change moved "
                  r"with the sphere (\d+\.\d+)", text)
    assert m, "the first-iterate sentence is not in docs/benchmarks.md"
    got = replan_first_iterates.measure()
    assert [round(got[k]["mean"], 2) for k in ("previous", "extrapolated", "shifted")] == [float(x) for x in m.groups()]
    assert got["shifted"]["mean"] < got["previous"]["mean"]


def test_the_ompl_table_s_hpfvva_row_is_a_fresh_run():
    """docs/benchmarks.md's table from bench/ompl_compare.py: hpfvva's row (instances solved, the median and largest
    route over the optimum) is what planning the same instances gives now, to the table's three decimals. OMPL's
    rows depend on their time budgets (RRT* and PRM* use all of it) and stay the run's; their instance counts are
    checked."""
    import numpy as np
    from hpfvva.movingai_bench import plan_goal
    from hpfvva.scenario.maps import read_movingai, read_scen

    text = (ROOT / "docs" / "benchmarks.md").read_text()
    block = text[text.index("<!-- ompl_compare -->"): text.index("<!-- /ompl_compare -->")]
    cmd = re.search(r"`python bench/ompl_compare.py (\S+) (\S+) --every (\d+) ", block)
    row = re.search(r"\| hpfvva \(shortened route\) \| (\d+) of (\d+) \| ([\d.]+) \| ([\d.]+) \| [\d.]+ \| [\d.]+ \| "
                    r"[\d.]+ \|", block)
    assert cmd and row, "the table is not bench/ompl_compare.py's"
    map_file, scen_file, every = ROOT / cmd[1], ROOT / cmd[2], int(cmd[3])
    chosen = list(enumerate(read_scen(scen_file)))[::every]
    height = read_movingai(map_file, 1.0).state.shape[0]
    rows = [r for i, s in chosen for r in plan_goal(map_file, 0.25, height, s["goal"], [(i, s)])]
    ratios = np.array([r["ratio"] for r in rows if r["ratio"] is not None])
    assert (int(row[1]), int(row[2])) == (len(ratios), len(chosen))
    assert (row[3], row[4]) == (f"{np.median(ratios):.3f}", f"{ratios.max():.3f}")
    ompl = re.findall(r"\| OMPL [^|]+ \| (\d+) of (\d+) \|", block)
    assert len(ompl) == 6 and all(int(m) == len(chosen) and int(n) <= int(m) for n, m in ompl)
    # the bound that keeps the margin, computed again (a visibility graph: deterministic)
    sys.path.insert(0, str(ROOT / "bench"))
    import ompl_compare

    pairs = [((s["start"][0] + 0.5, height - s["start"][1] - 0.5), (s["goal"][0] + 0.5, height - s["goal"][1] - 0.5))
             for _, s in chosen]
    free = read_movingai(map_file, 1.0).state != 1
    for k, (label, clearance) in enumerate(ompl_compare.BOUNDS):
        bound = re.search(re.escape(f"| {label} | ") + r"(\d+) of (\d+) \| ([\d.]+) \| ([\d.]+) \|", block)
        assert bound, label
        found = ompl_compare.shortest_any_class(free, pairs, clearance, paths=True)
        b = np.array([length / s["optimal"] for (length, _), (_, s) in zip(found, chosen, strict=True)])
        assert (bound[3], bound[4]) == (f"{np.median(b):.3f}", f"{b.max():.3f}"), label
        ratios = np.array([r["ratio"] for r in rows])
        if k == 0:  # no valid route is shorter than the bound without clearance: hpfvva's neither
            assert np.all(ratios >= b - 1e-9)
        else:  # the margin's bound (an independent algorithm, over every class): the geometric route (at the
            # margin, in the path's class) is never shorter, and equals it to the buffer's chords where the bound's
            # path lies in the route's class (no occupied cell between the two)
            assert np.all(ratios >= b * (1 - 1e-9))
            centres = np.array([(c + 0.5, height - r - 0.5) for r, c in np.argwhere(~free)])
            same = 0
            for row, (length, path), (_, s) in zip(rows, found, chosen, strict=True):
                goal = path[-1]
                route = row["route"] if np.allclose(row["route"][-1], goal) else np.vstack([row["route"], goal])
                assert row["route_geometric"] and row["route_clearance"] >= clearance * (1 - 1e-9)
                if not np.any(ompl_compare.winding(np.concatenate([route, path[::-1]]), centres)):
                    same += 1
                    assert row["ratio"] <= length / s["optimal"] * (1 + 3e-3), (row["instance"], row["ratio"])
            assert same >= len(rows) // 2


def test_the_route_maps_table_s_hpfvva_medians_are_a_fresh_run():
    """docs/benchmarks.md's table from bench/route_maps.py: the instances are drawn again (the same seed, map after
    map) and hpfvva's median is planned again on the small maps (at most 64 x 64 cells; the large ones take
    seconds a plan), to the table's three decimals. PRM*'s column depends on its time budget and stays the run's."""
    import numpy as np
    from hpfvva.movingai_bench import plan_goal
    from hpfvva.scenario.maps import read_movingai

    sys.path.insert(0, str(ROOT / "bench"))
    import route_maps

    text = (ROOT / "docs" / "benchmarks.md").read_text()
    a, b = route_maps.MARKS
    block = text[text.index(a) + len(a): text.index(b)]
    per_map = re.search(r"--per-map (\d+)", block)
    assert per_map, "the table is not bench/route_maps.py's"
    rows = dict(re.findall(r"^\| ([\w-]+) \| [^|]+ \| \d+ x \d+ \| \d+ \| ([\d.]+)", block, re.M))
    names = [route_maps.OFFICIAL[0], *route_maps.THEIRS, *route_maps.MORE]
    assert sorted(rows) == sorted(n.removesuffix(".map") for n in names)
    # the last column, every route's least clearance from the map's cells: the margin held on every map
    clear = re.findall(r"^\| [\w-]+ \| .* \| ([\d.]+|-) \|$", block, re.M)  # -: a map with no occupied cell
    assert len(clear) == len(names) and all(float(c) >= 0.1767 for c in clear if c != "-"), clear
    assert sum(c != "-" for c in clear) >= len(names) - 1
    rng = np.random.default_rng(33)
    checked = 0
    for name in names:
        insts = route_maps.instances(name, int(per_map[1]), rng)  # every map's draws, in order: the rng's state
        state = read_movingai(route_maps.MAPS / name, 1.0).state
        if state.size > 64 * 64:
            continue
        got = [plan_goal(route_maps.MAPS / name, 0.25, state.shape[0], s["goal"], [(k, s)])[0]["ratio"]
               for k, s in enumerate(insts)]
        assert rows[name.removesuffix(".map")] == f"{np.median(got):.3f}", name
        checked += 1
    assert checked >= 4
    # the bound over every class keeping the margin: no route of hpfvva's median lies below it, and where it is
    # quick to compute (the maze's and the empty room's few vertices) it is computed again
    from hpfvva.scenario.maps import OCCUPIED
    from ompl_compare import shortest_any_class

    bounds = dict(re.findall(r"^\| ([\w-]+) \| (?:[^|]+\|){5} ([\d.]+) \|", block, re.M))
    assert {"random-32-32-10", "maze-32-32-2", "room-32-32-4", "empty-48-48"} <= set(bounds), bounds
    assert all(float(rows[k]) >= float(v) - 5e-4 for k, v in bounds.items()), (rows, bounds)
    rng = np.random.default_rng(33)
    for name in names:
        insts = route_maps.instances(name, int(per_map[1]), rng)
        if name.removesuffix(".map") not in ("maze-32-32-2", "empty-48-48"):
            continue
        free = read_movingai(route_maps.MAPS / name, 1.0).state != OCCUPIED
        h = free.shape[0]
        pairs = [((i["start"][0] + 0.5, h - i["start"][1] - 0.5), (i["goal"][0] + 0.5, h - i["goal"][1] - 0.5))
                 for i in insts]
        got = shortest_any_class(free, pairs, route_maps.MARGIN)
        ratios = [x / i["optimal"] for x, i in zip(got, insts, strict=True)]
        assert bounds[name.removesuffix(".map")] == f"{np.median(ratios):.3f}", name
