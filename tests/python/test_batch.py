"""`hpfvva batch`: parallel runs, the table, CSV/JSON, exit status."""

from __future__ import annotations

import csv
import json
import shutil


def test_batch_table_and_exit_status(cli, scenarios_dir, tmp_path):
    src = tmp_path / "sc"
    src.mkdir()
    shutil.copy(scenarios_dir / "paper" / "fig47-48-underactuated.toml", src)
    shutil.copy(scenarios_dir / "paper" / "fig25-29-printed-stalls.toml", src / "sub.toml")
    out = tmp_path / "out"
    res = cli("batch", str(src), "-o", str(out), "--jobs", "2", "--check", "--no-plots")
    assert res.returncode == 0, res.stdout + res.stderr
    assert "fig47-48-underactuated" in res.stdout and "trapped" in res.stdout
    rows = json.loads((out / "batch.json").read_text())["scenarios"]
    assert {r["status"] for r in rows} == {"trapped", "stalled"}
    with open(out / "batch.csv") as fh:
        table = list(csv.DictReader(fh))
    assert len(table) == 2 and all(r["expect"] == "met" for r in table)
    assert (out / "fig47-48-underactuated" / "summary.json").exists()

    # A scenario without [expect]: fine, unless --check (strict) asks every scenario to state one.
    (src / "sub.toml").write_text((src / "sub.toml").read_text().split("[expect]")[0])
    assert cli("batch", str(src), "-o", str(out), "--no-plots").returncode == 0
    res = cli("batch", str(src), "-o", str(out), "--check", "--no-plots")
    assert res.returncode == 1 and "no [expect] table" in res.stderr

    # An expectation that fails: exit 1.
    (src / "sub.toml").write_text((src / "sub.toml").read_text() + '\n[expect]\nstatus = "converged"\n')
    res = cli("batch", str(src), "-o", str(out), "--no-plots")
    assert res.returncode == 1
    assert "expected converged, got stalled" in res.stderr

    # Bad input in one file: reported in its row, exit 2, the others still run.
    (src / "bad.toml").write_text("[world]\ndims = 4\n")
    res = cli("batch", str(src), "-o", str(out), "--no-plots")
    assert res.returncode == 2
    assert "bad_input" in res.stdout and "trapped" in res.stdout
    assert "bad.toml: [world]" in res.stderr


def test_report_is_one_self_contained_page(cli, scenarios_dir, tmp_path):
    src = tmp_path / "sc"
    src.mkdir()
    shutil.copy(scenarios_dir / "paper" / "fig47-48-underactuated.toml", src)
    shutil.copy(scenarios_dir / "one-way-forward.toml", src)
    out = tmp_path / "out"
    assert cli("batch", str(src), "-o", str(out)).returncode == 0
    res = cli("report", str(out))
    assert res.returncode == 0, res.stderr
    page = (out / "report.html").read_text()
    assert "fig47-48-underactuated" in page and "one-way-forward" in page
    pngs = list((out / "fig47-48-underactuated").glob("*.png")) + list((out / "one-way-forward").glob("*.png"))
    assert page.count("data:image/png;base64,") == len(pngs) >= 7
    assert "src=\"http" not in page and "<link" not in page  # nothing outside the file
    bad = cli("report", str(tmp_path / "nothing"))
    assert bad.returncode == 2 and "batch.json" in bad.stderr
