"""The `hpfvva` command line."""

from __future__ import annotations

import sys
from pathlib import Path

import click


def _fail(message: str, code: int = 2) -> None:
    click.echo(f"hpfvva: {message}", err=True)
    sys.exit(code)


def _out_dir(out: str | None, name: str) -> Path:
    return Path(out) if out else Path("results") / name


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="hpfvva")
def cli() -> None:
    """Harmonic potential field planning and virtual-velocity-attractor control of UAVs."""


@cli.command("plan")
@click.argument("scenario", type=click.Path(dir_okay=False, path_type=Path))
@click.option("-o", "--out", type=click.Path(file_okay=False), help="Output folder (default results/<name>/).")
@click.option("--check", is_flag=True, help="Compare the outcome with [expect] (exit 1 on a miss).")
@click.option("--no-plots", is_flag=True, help="Skip plan.png.")
def plan_cmd(scenario: Path, out: str | None, check: bool, no_plots: bool) -> None:
    """Solve the harmonic planner of SCENARIO: field.npz, path.csv, plan.png, summary.json."""
    import hpfvva

    try:
        sc = hpfvva.load_scenario(scenario)
        p = hpfvva.plan(sc)
    except hpfvva.ScenarioError as exc:
        _fail(str(exc))
    except RuntimeError as exc:
        _fail(f"{scenario}: solver failure: {exc}", 1)
    target = _out_dir(out, sc.name)
    p.write(target, plots=not no_plots)
    s = p.summary()
    clearance = "n/a" if s["min_clearance"] is None else f"{s['min_clearance']:.4g}"
    click.echo(f"{sc.name}: {s['status']}  path length {s['path_length']:.4g}  min clearance {clearance}  "
               f"flat cells {s['flat_cells']}  solve {s['solve_seconds']:.3g} s  -> {target}")
    if s["message"]:
        click.echo(f"  {s['message']}")
    if check:
        failures = hpfvva.check_expectations(sc.expect, s)
        for f in failures:
            click.echo(f"  expectation not met: {f}", err=True)
        if failures:
            sys.exit(1)


def main() -> None:  # pragma: no cover
    cli()


if __name__ == "__main__":  # pragma: no cover
    main()
