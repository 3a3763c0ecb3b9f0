"""The `hpfvva` command line."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import click


def _env_rank() -> int:
    """This process's rank under mpiexec, from the launcher's environment (0 without mpiexec)."""
    for name in ("OMPI_COMM_WORLD_RANK", "PMI_RANK", "PMIX_RANK"):
        value = os.environ.get(name)
        if value and value.isdigit():
            return int(value)
    return 0


def _fail(message: str, code: int = 2) -> None:
    if _env_rank() == 0:  # under mpiexec every rank fails alike: the line is printed once
        click.echo(f"hpfvva: {message}", err=True)
    sys.exit(code)


def _interruptible(work, out_of, stop=None):
    """Run work() on a worker thread (the core releases the GIL), so that Ctrl-C is answered within a second:
    one line, exit 1, and no output folder swapped in (out_of() names the folder being written, if any). stop():
    ends what work() started elsewhere (a batch's children) and returns the line to print instead."""
    import threading

    box: dict = {}
    done = threading.Event()

    def target():
        try:
            box["value"] = work()
        except BaseException as exc:  # handed to the main thread
            box["error"] = exc
        finally:
            done.set()
        if "jsbsim" in sys.modules:
            # JSBSim keeps a per-thread logger that holds a Python object; a thread's C++ thread_local destructors
            # run after Python has let go of it, and one racing the interpreter's shutdown drops that object on a
            # finalized interpreter (a segmentation fault at exit, seen under load). The worker never exits: a
            # daemon thread parked here is ended with the process, its destructors not run.
            threading.Event().wait()

    t = threading.Thread(target=target, daemon=True, name="hpfvva-work")
    t.start()
    try:
        while not done.wait(0.1):
            pass
    except KeyboardInterrupt:
        from hpfvva.outputs import cancel

        cancel(out_of())
        line = stop() if stop is not None else "no output was written"
        click.echo(f"hpfvva: interrupted; {line}", err=True)
        sys.stderr.flush()
        os._exit(1)
    if "error" in box:
        raise box["error"]
    return box["value"]


def _mpi_size() -> int:
    """The number of ranks mpiexec started (1 without mpiexec), from the launcher's environment."""
    size = os.environ.get("OMPI_COMM_WORLD_SIZE") or os.environ.get("PMI_SIZE") or os.environ.get("PMIX_SIZE")
    return int(size) if size and size.isdigit() else 1


def _share_cores() -> None:
    """Under mpiexec: the ranks on one node share its cores, so each rank's threads (OMP_NUM_THREADS: OpenBLAS and
    libgomp read it; Debian's HYPRE has no OpenMP) get its share, unless the user set OMP_NUM_THREADS. Before the
    core is loaded (they read it then)."""
    size = _mpi_size()
    if size > 1:
        local = os.environ.get("OMPI_COMM_WORLD_LOCAL_SIZE") or os.environ.get("MPI_LOCALNRANKS") or str(size)
        per_rank = max(1, (os.cpu_count() or 1) // max(1, int(local) if local.isdigit() else size))
        os.environ.setdefault("OMP_NUM_THREADS", str(per_rank))


def _mpi_rank() -> int:
    """Under `mpiexec -n N` (N > 1): start MPI in the main thread and return this process's rank (every rank runs
    the same command; the multigrid solves are split over them). Otherwise 0, and MPI is left alone."""
    if _mpi_size() <= 1:
        return 0
    import hpfvva

    rank, _ = hpfvva.mpi_world()
    if rank != 0:  # only rank 0 writes and speaks
        devnull = open(os.devnull, "w")  # noqa: SIM115 - for the life of the process
        sys.stdout = sys.stderr = devnull
    return rank


def _solve_and_write(scenario: Path, solve, out: str | None, no_plots: bool, **write_options):
    """Load SCENARIO, solve it (hpfvva.plan or hpfvva.run), write its outputs: bad input exits 2 with one
    line, a solver failure or a refused output exits 1 with one line. Under mpiexec only rank 0 writes."""
    import hpfvva
    from hpfvva.errors import OutputError
    from hpfvva.outputs import check_target

    where: dict = {}
    rank = _mpi_rank()

    def checked():
        sc = hpfvva.load_scenario(scenario)
        target = where["out"] = _out_dir(out, sc.title)
        check_target(target)  # a -o that cannot be a folder is refused before anything is solved (on every rank)
        return sc, target

    def work():
        sc, target = checked() if _mpi_size() <= 1 else _agreed(checked)
        result = solve(sc)
        if rank == 0:
            result.write(target, plots=not no_plots, **write_options)
        return sc, result, target

    try:
        return _interruptible(work, lambda: where.get("out"))
    except hpfvva.ScenarioError as exc:
        _fail(str(exc))
    except OutputError as exc:
        _fail(str(exc), 2 if exc.bad_input else 1)
    except MemoryError:
        _fail(f"{scenario}: out of memory", 1)
    except RuntimeError as exc:
        _fail(f"{scenario}: solver failure: {exc}", 1)


def _agreed(checked):
    """Under mpiexec: every rank runs checked() and the scenario's checks (its memory among them: a node may have
    less), then all agree before the collective solve. When any rank refused, every rank raises the lowest such
    rank's refusal (a rank that refused alone would leave the others waiting in the solve for good)."""
    import hpfvva
    from hpfvva import _core, translate
    from hpfvva.errors import OutputError

    got, mine = None, None
    try:
        got = checked()
        translate.check(got[0])
    except hpfvva.ScenarioError as exc:
        mine = f"2{exc}"
    except OutputError as exc:
        mine = f"{2 if exc.bad_input else 1}{exc}"
    except MemoryError:
        mine = "1out of memory"
    rank, size = hpfvva.mpi_world()
    first, message = _core.planner.mpi_first_refusal(mine is not None, mine or "")
    if first < 0:
        return got
    code, text = int(message[0]), message[1:]
    if first != rank:
        text = f"rank {first} of {size} refused: {text}"
    raise OutputError(text, bad_input=code == 2)


def _warn(summary: dict) -> None:
    """What is not bad input but must be said (a wind as fast as the vehicle), one line each on stderr."""
    for w in summary.get("warnings") or []:
        click.echo(f"hpfvva: warning: {w}", err=True)


def _check_expectations(sc, summary: dict) -> None:
    """--check: one line per [expect] entry not met, then exit 1."""
    import hpfvva

    failures = hpfvva.check_expectations(sc.expect.entries(), summary)
    for f in failures:
        click.echo(f"  expectation not met: {f}", err=True)
    if failures:
        sys.exit(1)


def _finite(param, value):
    """click's FloatRange lets nan and inf through (every comparison with nan is false)."""
    import math

    if value is not None and not math.isfinite(value):
        raise click.BadParameter(f"{value} is not a finite number of seconds", param=param)
    return value


def _dask_address(address: str) -> None:
    """A Dask scheduler's address: tcp://HOST:PORT or tls://HOST:PORT (or HOST:PORT); exit 2 with one line else."""
    from urllib.parse import urlsplit

    text = address if "://" in address else f"tcp://{address}"
    try:
        parts = urlsplit(text)
        port = parts.port
    except ValueError:
        port, parts = None, None
    if parts is None or parts.scheme not in ("tcp", "tls") or not parts.hostname or port is None \
            or not 0 < port < 65536 or parts.path not in ("", "/"):
        _fail(f"--dask {address}: a Dask scheduler's address is tcp://HOST:PORT (its port, 8786 by default; "
              "http:// is the dashboard, not the scheduler)")


DASK_DEADLINE = 15.0  # seconds for a scheduler to answer --dask (its own connect timeout is 10 s)


def _dask_client(Client, address: str):
    """A Client of the scheduler at ADDRESS, or an OutputError (exit 2) in one line: nothing listening, or a service
    that is not a Dask scheduler (it may never answer the handshake, or answer bytes Dask reads as an absurd frame
    length), within DASK_DEADLINE seconds."""
    import threading

    from hpfvva.errors import OutputError

    box: dict = {}

    def connect():
        try:
            box["client"] = Client(address, timeout="10s")
        except BaseException as exc:  # noqa: BLE001 - handed to the caller
            box["error"] = exc

    t = threading.Thread(target=connect, daemon=True, name="hpfvva-dask-connect")
    t.start()
    t.join(DASK_DEADLINE)
    if t.is_alive():
        raise OutputError(f"--dask {address}: no Dask scheduler answered there within {DASK_DEADLINE:g} s (is it "
                          "a Dask scheduler's port? http:// is its dashboard)", bad_input=True)
    exc = box.get("error")
    if exc is not None:
        why = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        if isinstance(exc, MemoryError) or "EiB" in why or "PiB" in why:
            why = "what it sent is not Dask's protocol"
        raise OutputError(f"--dask {address}: cannot reach a Dask scheduler there: {why}", bad_input=True)
    return box["client"]


def _out_dir(out: str | None, name: str) -> Path:
    if out is not None and not out.strip():
        _fail("-o/--out: an empty folder name (leave -o out for results/<name>/)")
    return Path(out) if out else Path("results") / name


class _OneLineErrors(click.Group):
    """Usage errors (an unknown option, a bad choice) as one line, exit 2, like every other bad input."""

    def main(self, *args, **kwargs):
        import warnings

        kwargs.pop("standalone_mode", None)
        try:
            # numpy's floating-point RuntimeWarnings (an overflow while absurd input is checked) are never the
            # command's message: the checks answer such input with their one line, and outputs are checked finite.
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                return super().main(*args, standalone_mode=False, **kwargs)
        except click.UsageError as exc:
            if type(exc).__name__ == "NoArgsIsHelpError":  # bare `hpfvva`: the help, as click prints it
                click.echo(exc.format_message())
                sys.exit(2)
            cmd = exc.ctx.command_path if exc.ctx is not None else "hpfvva"
            if _env_rank() == 0:
                click.echo(f"{cmd}: {exc.format_message()} (see '{cmd} --help')", err=True)
            sys.exit(2)
        except click.ClickException as exc:
            click.echo(f"hpfvva: {exc.format_message()}", err=True)
            sys.exit(exc.exit_code)
        except click.Abort:
            click.echo("hpfvva: aborted", err=True)
            sys.exit(1)


@click.group(cls=_OneLineErrors, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="hpfvva")
def cli() -> None:
    """Harmonic potential field planning and virtual-velocity-attractor control of UAVs."""
    import faulthandler
    import signal

    # `kill -USR1 <pid>` prints every thread's Python stack to stderr (it needs no GIL): for a run that hangs.
    # Only with a real stderr (not a test runner's in-memory capture).
    err = sys.__stderr__
    if err is not None:
        try:
            faulthandler.register(signal.SIGUSR1, file=err, all_threads=True)
        except (OSError, ValueError):
            pass
    _share_cores()


@cli.command("plan")
@click.argument("scenario", type=click.Path(path_type=Path))
@click.option("-o", "--out", type=click.Path(file_okay=False), help="Output folder (default results/<name>/).")
@click.option("--check", is_flag=True, help="Compare the outcome with [expect] (exit 1 on a miss).")
@click.option("--no-plots", is_flag=True, help="Skip plan.png.")
@click.option("--no-view", is_flag=True, help="Skip view.html, the interactive 3-D view.")
def plan_cmd(scenario: Path, out: str | None, check: bool, no_plots: bool, no_view: bool) -> None:
    """Solve the harmonic planner of SCENARIO: field.npz, path.csv, plan.png, summary.json."""
    import hpfvva

    sc, p, target = _solve_and_write(scenario, hpfvva.plan, out, no_plots, view=not no_view)
    s = p.summary()
    clearance = "n/a" if s["min_clearance"] is None else f"{s['min_clearance']:.4g}"
    sv = s["solver"]
    how = sv["method"] + (f", {sv['iterations']} CG iterations" if sv["iterations"] is not None else "") + (
        f", {sv['ranks']} ranks" if sv["ranks"] > 1 else "")
    click.echo(f"{sc.title}: {s['status']}  path length {s['path_length']:.4g}  min clearance {clearance}  "
               f"flat cells {s['flat_cells']}  solve {s['solve_seconds']:.3g} s ({how})  -> {target}")
    if s["message"]:
        click.echo(f"  {s['message']}")
    d = s.get("directional")
    if d:
        period = f", period {d['cycle_period']}" if d["cycle_period"] else ""
        click.echo(f"  directional iteration (eq. 3): {d['status']}{period} after {d['iterations']} iterations; "
                   f"{d['backward_nodes']} of {d['region_nodes']} region nodes against the direction, "
                   f"last change {d['changed_nodes']} nodes, {d['final_change']:.3g} in W")
        if d.get("changed_box"):
            lo, hi = ("(" + ", ".join(f"{v:.4g}" for v in b) + ")" for b in d["changed_box"])
            click.echo(f"  the pattern still moves: the last iteration flipped {d['changed_nodes']} region nodes "
                       f"within {lo} .. {hi}; the path is traced on the last field")
    dr = s.get("drift")
    if dr:
        click.echo(f"  drift iteration: {dr['status']} after {dr['iterations']} iterations (last change "
                   f"{dr['final_change']:.3g} in ln sigma; sigma in [{dr['sigma_min']:.3g}, {dr['sigma_max']:.3g}])")
    _warn(s)
    if check:
        _check_expectations(sc, s)


@cli.command("sweep")
@click.argument("scenario", type=click.Path(path_type=Path))
@click.option("--vary", "vary", multiple=True, metavar="KEY=VALUES",
              help="A dotted key and its values: a:b:n (n values from a to b) or a comma list. Repeat for a product.")
@click.option("--seeds", type=int, default=None, help="Fly every combination with noise seeds 0 .. N-1.")
@click.option("-o", "--out", type=click.Path(file_okay=False), help="Output folder (default results/<name>-sweep/).")
@click.option("--jobs", type=int, default=None, help="Worker processes (default: every core).")
@click.option("--dask", "dask_address", default=None, metavar="ADDRESS",
              help="Run on the Dask cluster whose scheduler is at ADDRESS (e.g. tcp://host:8786).")
@click.option("--no-plots", is_flag=True, help="Skip the plots.")
@click.option("--no-progress", is_flag=True, help="No progress bar.")
def sweep_cmd(scenario: Path, vary: tuple[str, ...], seeds: int | None, out: str | None, jobs: int | None,
              dask_address: str | None, no_plots: bool, no_progress: bool) -> None:
    """Fly SCENARIO over every combination of the varied keys and seeds: sweep.csv, sweep.json, plots."""
    import hpfvva
    from hpfvva.errors import OutputError
    from hpfvva.outputs import check_target
    from hpfvva.sweeps import SweepRuns, parse_values, stream_sweep

    values: dict = {}
    for item in vary:
        key, sep, text = item.partition("=")
        if not sep or not key.strip():
            _fail(f"--vary {item!r}: expected KEY=VALUES, e.g. controller.k_u=1:8:8 or controller.k_u=1,2,4")
        try:
            values[key.strip()] = parse_values(text)
        except ValueError as exc:
            _fail(f"--vary {item!r}: {exc}")
    if seeds is not None and seeds < 1:
        _fail(f"--seeds: must be at least 1, got {seeds}")
    if jobs is not None and jobs < 1:
        _fail(f"--jobs: must be at least 1, got {jobs}")
    client = None
    where: dict = {}

    def work():
        nonlocal client
        sc = hpfvva.load_scenario(scenario)
        target = where["out"] = Path(out) if out else Path("results") / f"{sc.title}-sweep"
        check_target(target)
        if dask_address:
            _dask_address(dask_address)
            try:
                from distributed import Client
            except ImportError:
                _fail("--dask needs Dask: pip install 'hpfvva[dask]'")
            client = _dask_client(Client, dask_address)
        runs = SweepRuns(sc, values, range(seeds) if seeds else None)
        df = stream_sweep(runs, target, jobs=jobs, client=client, progress=not no_progress, plots=not no_plots)
        return sc, df, target

    try:
        sc, df, target = _interruptible(work, lambda: where.get("out"))
    except hpfvva.ScenarioError as exc:
        _fail(str(exc))
    except OutputError as exc:
        _fail(str(exc), 2 if exc.bad_input else 1)
    finally:
        if client is not None:
            client.close()
    counts = ", ".join(f"{k} {v}" for k, v in df["status"].value_counts().items())
    click.echo(f"{sc.title}: {len(df)} runs ({counts}), {df.attrs['fields_solved']} field(s) solved  -> {target}")


@cli.command("export")
@click.argument("out", type=click.Path(path_type=Path))
@click.option("--format", "fmt", required=True, type=click.Choice(["qgc", "mavlink", "geojson", "kml", "csv"]),
              help="qgc (QGroundControl .plan), mavlink (QGC WPL 110), geojson (RFC 7946), kml, csv (x, y, z).")
@click.option("-o", "--out-file", "file", type=click.Path(dir_okay=False, path_type=Path),
              help="The file to write (default OUT/mission.<ext>, OUT/waypoints.csv for csv).")
@click.option("--tolerance", type=float, default=None,
              help="Simplify the route to within this distance of it (default: the grid spacing; 0 keeps every point).")
@click.option("--vehicle", default=None, help="The vehicle to export (required with several).")
@click.option("--allow-failed", is_flag=True,
              help="Export a route that did not reach its goal (refused by default: exit 1).")
@click.option("--route", "route_kind", type=click.Choice(["path", "shortened"]), default="path", show_default=True,
              help="The harmonic path (or flown trajectory) as it is, or shortened within its homotopy class.")
@click.option("--autopilot", type=click.Choice(["px4", "ardupilot"]), default="px4", show_default=True,
              help="The flight stack: ardupilot's WPL files start with the home item, PX4's with the take-off.")
def export_cmd(out: Path, fmt: str, file: Path | None, tolerance: float | None, vehicle: str | None,
               allow_failed: bool, autopilot: str, route_kind: str) -> None:
    """Export the route of a plan or run folder OUT as a mission: waypoints simplified within the tolerance, no
    segment between them entering an obstacle (checked on the planner's grid), in geodetic coordinates from
    [world] origin."""
    from hpfvva.export import ExportError, export

    try:
        done = export(out, fmt, file, tolerance, vehicle, allow_failed, autopilot, route_kind)
    except ExportError as exc:
        _fail(str(exc), 2 if exc.bad_input else 1)
    who = f" ({done['vehicle']})" if done["vehicle"] else ""
    click.echo(f"{out}{who}: {done['waypoints']} waypoints from {done['route_points']} {done['source']} points "
               f"(tolerance {done['tolerance']:.4g}) -> {done['file']}")
    if done.get("route_note"):
        click.echo(f"  the route keeps the margin in the grid's sense only (every point's nearest node free): "
                   f"{done['route_note']}")
    if not done["checked"]:
        click.echo("  segments not checked against obstacles: the folder has no planner grid (field.npz); the "
                   "field is not a planner field")


@cli.command("run")
@click.argument("scenario", type=click.Path(path_type=Path), required=False)
@click.option("-o", "--out", type=click.Path(file_okay=False), help="Output folder (default results/<name>/).")
@click.option("--check", is_flag=True, help="Compare the outcome with [expect] (exit 1 on a miss).")
@click.option("--no-plots", is_flag=True, help="Skip the PNG plots.")
@click.option("--animate", is_flag=True, help="Also write animation.gif, a top view of the flight.")
@click.option("--no-view", is_flag=True, help="Skip view.html, the interactive 3-D view.")
def run_cmd(scenario: Path | None, out: str | None, check: bool, no_plots: bool, animate: bool,
            no_view: bool) -> None:
    """Fly SCENARIO (default: the bundled quick-start scenario) with the VVA controller."""
    import hpfvva

    if scenario is None:
        scenario = hpfvva.quickstart_scenario()
    sc, result, target = _solve_and_write(scenario, hpfvva.run, out, no_plots, animate=animate,
                                          view=not no_view)
    s = result.summary()
    controls = ", ".join(f"{k} {v:.3g}" for k, v in s["max_abs_control"].items())
    click.echo(f"{sc.title}: {s['status']}  final distance {s['final_distance']:.4g}  t {s['t_final']:g}  "
               f"integration {s['integrator']['wall_seconds'] * 1e3:.1f} ms ({s['integrator']['steps']} steps)  "
               f"-> {target}")
    click.echo(f"  max |u|: {controls}")
    arrival = "never" if s["arrival_time"] is None else f"{s['arrival_time']:.4g}"
    click.echo(f"  arrival time {arrival}, control effort {s['control_effort']:.4g}")
    _warn(s)
    if s.get("barrier"):
        b = s["barrier"]
        how = "given" if not b["barrier_gain_chosen"] else "chosen after the run"
        if b["gain_rule"].startswith("none"):  # a sampled controller: no K, eq. (45) does not apply
            click.echo(f"  barrier: sampled hold (no K: eq. (45) is for the continuous barrier), largest |Q| "
                       f"{b['max_abs_Q']:.3g}; {b['switches']} holds and releases, held inward "
                       f"{b['held_inward_seconds']:.3g} s")
        else:
            click.echo(f"  barrier: K = {b['barrier_gain']:.3g} ({how}), largest |Q| met in this run "
                       f"{b['max_abs_Q']:.3g}, eq. (45) {'held' if b['eq45_condition_held'] else 'did NOT hold'}; "
                       f"{b['switches']} holds and releases, held inward {b['held_inward_seconds']:.3g} s")
    if s.get("min_separation") is not None:
        def replans(v: dict) -> str:
            how = (f"multigrid, {v['iterations'] / max(v['replans'], 1):.1f} CG iterations each"
                   if v["method"] == "multigrid" else f"direct, {v['symbolic_analyses']} symbolic analysis")
            return (f"{v['replans']} replans ({how}), mean {v['replan_seconds']:.2g} s against a cold solve of "
                    f"{v['cold_solve_seconds']:.2g} s")

        click.echo(f"  min separation {s['min_separation']:.4g}; "
                   + ", ".join(f"{k}: {replans(v)}" for k, v in s["replanning"].items()))
    if s["message"]:
        click.echo(f"  {s['message']}")
    if check:
        _check_expectations(sc, s)


@cli.command("batch")
@click.argument("paths", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option("-o", "--out", type=click.Path(file_okay=False), default="results/batch", show_default=True,
              help="Output folder: one sub-folder per scenario, plus batch.csv and batch.json.")
@click.option("-j", "--jobs", type=click.IntRange(min=1), default=None, help="Parallel processes (default: cores).")
@click.option("--check", is_flag=True, help="Strict: a scenario without an [expect] table also fails.")
@click.option("--no-plots", is_flag=True, help="Skip the PNG plots (and view.html).")
@click.option("--no-view", is_flag=True, help="Skip view.html, the interactive 3-D view.")
@click.option("--audit-figures", is_flag=True,
              help="Fail a scenario whose figures have a defect: mathtext printed literally, text outside the figure "
                   "or over other text, a legend over the data.")
@click.option("--timeout", type=click.FloatRange(min=0, min_open=True), default=None,
              callback=lambda c, p, v: _finite(p, v),
              help="Seconds one scenario may take; past it, its row is failed (default: no limit).")
def batch_cmd(paths: tuple[Path, ...], out: str, jobs: int | None, check: bool, no_plots: bool, no_view: bool,
              audit_figures: bool, timeout: float | None) -> None:
    """Run scenario files and folders (every *.toml below), each in a child process, --jobs at a time; print
    and write the table."""
    import concurrent.futures as cf

    from hpfvva import batch
    from hpfvva.errors import OutputError
    from hpfvva.outputs import check_target

    if _mpi_size() > 1:
        _fail("batch does not run under mpiexec (every rank would run every scenario): run the batch without "
              "mpiexec, and mpiexec for one large plan or run")
    files = batch.collect(list(paths))
    missing = [p for p in files if not p.exists()]
    if missing:
        _fail(f"{missing[0]}: no such scenario file or folder")
    if not files:
        _fail("no scenario files (*.toml) found in " + ", ".join(map(str, paths)))
    root = Path(out)
    try:
        check_target(root)
        root.mkdir(parents=True, exist_ok=True)
    except OutputError as exc:
        _fail(str(exc))
    except OSError as exc:
        _fail(f"{root}: cannot create the output folder: {exc.strerror}")
    names = batch.folders(files)
    jobs = jobs or os.cpu_count() or 1
    rows: dict[str, dict] = {}

    def work():
        with cf.ThreadPoolExecutor(max_workers=min(jobs, len(files))) as pool:
            futures = {pool.submit(batch.run_child, str(p), str(root / name), not no_plots, timeout, not no_view,
                                   audit_figures): str(p) for p, name in zip(files, names, strict=True)}
            with click.progressbar(length=len(files), label="scenarios", file=sys.stderr) as bar:
                for fut in cf.as_completed(futures):
                    rows[futures[fut]] = fut.result()
                    bar.update(1)

    def stop() -> str:
        from hpfvva.outputs.folder import remove_stale

        done = len(rows)  # before the stop: the stopped children's rows are not finished ones
        batch.CHILDREN.stop()  # every child killed and waited for: none writes after the line below
        for name in names:
            remove_stale(root / name)
        return (f"{done} of {len(files)} scenarios had finished (their folders are in {root}); the others were "
                "stopped and wrote nothing, and no batch table was written")

    _interruptible(work, lambda: None, stop)
    ordered = [rows[str(p)] for p in files]
    for r, name in zip(ordered, names, strict=True):
        r["folder"] = name
    click.echo(batch.format_table(ordered))
    for r in ordered:
        for f in r["failures"]:
            click.echo(f"  {r['name']}: {f.splitlines()[0]}", err=True)
    try:
        batch.write_tables(ordered, root)
    except OSError as exc:
        _fail(f"{root}: writing the batch table failed: {exc.strerror}", 1)
    bad = sum(r["status"] in ("bad_input", "error", "failed") for r in ordered)
    unmet = sum(r["expect"] == "NOT met" or (check and r["expect"] == "none") for r in ordered)
    if check:
        for r in ordered:
            if r["expect"] == "none":
                click.echo(f"  {r['name']}: no [expect] table (--check requires one)", err=True)
    click.echo(f"{len(ordered)} scenarios, {unmet} with expectations not met, {bad} bad input, failed or errors "
               f"-> {out}")
    if bad:
        sys.exit(2 if all(r["status"] == "bad_input" for r in ordered if r["status"] in
                          ("bad_input", "error", "failed")) else 1)
    if unmet:
        sys.exit(1)


@cli.group("map")
def map_group() -> None:
    """Maps made by other tools (ROS map_server YAML, MovingAI .map, OctoMap .bt and .ot)."""


@map_group.command("info")
@click.argument("file", type=click.Path(path_type=Path))
@click.option("--resolution-map", type=float, default=None, help="MovingAI: the length of one map cell (default 1).")
@click.option("--json", "as_json", is_flag=True, help="Print the facts as one JSON object.")
def map_info_cmd(file: Path, resolution_map: float | None, as_json: bool) -> None:
    """Print MAP's bounds, resolution, the counts and areas of its free, occupied and unknown cells, and five free
    points (contract v3)."""
    import json
    import math

    from hpfvva.map_info import format_info, info
    from hpfvva.scenario.maps import MapError

    if resolution_map is not None and not (math.isfinite(resolution_map) and resolution_map > 0):
        _fail(f"--resolution-map: must be a positive number, got {resolution_map:g}")
    try:
        if not file.exists():
            raise MapError(f"map {file}: no such file")
        d = info(file, resolution_map)
    except MapError as exc:
        _fail(str(exc))
    except MemoryError:
        _fail(f"map {file}: out of memory", 1)
    click.echo(json.dumps(d) if as_json else format_info(d))
    for note in d["notes"]:
        click.echo(f"hpfvva: warning: {note}", err=True)


@cli.group("bench")
def bench_group() -> None:
    """The benchmarks of the planning field, on their own instances."""


@bench_group.command("movingai")
@click.argument("map_file", metavar="MAP.map", type=click.Path(path_type=Path))
@click.argument("scen_file", metavar="SCEN.scen", type=click.Path(path_type=Path))
@click.option("-o", "--out", type=click.Path(file_okay=False), help="Output folder (default results/movingai-<map>/).")
@click.option("--buckets", default=None, metavar="A:B", help="Keep the buckets A to B, inclusive.")
@click.option("--jobs", type=int, default=1, show_default=True, help="Worker processes (goals are shared out).")
@click.option("--resolution", type=float, default=0.25, show_default=True,
              help="The planner's grid spacing, in map cells.")
@click.option("--no-progress", is_flag=True, help="No progress bar.")
def bench_movingai_cmd(map_file: Path, scen_file: Path, out: str | None, buckets: str | None, jobs: int,
                       resolution: float, no_progress: bool) -> None:
    """Plan every instance of a MovingAI .scen on its map (one field per goal): OUT/movingai.csv, and a table by
    bucket of the shortened route's length over the optimal one (contract v3)."""
    import math
    import re
    import time

    import hpfvva
    from hpfvva.errors import OutputError
    from hpfvva.movingai_bench import by_bucket, format_table, run, write
    from hpfvva.outputs import check_target
    from hpfvva.scenario.maps import MapError

    span = None
    if buckets is not None:
        m = re.fullmatch(r"\s*(\d+)\s*:\s*(\d+)\s*", buckets)
        if not m or int(m.group(1)) > int(m.group(2)):
            _fail(f"--buckets {buckets!r}: expected A:B with A <= B, e.g. 0:20")
        span = (int(m.group(1)), int(m.group(2)))
    if jobs < 1:
        _fail(f"--jobs: must be at least 1, got {jobs}")
    if not (math.isfinite(resolution) and 0.01 <= resolution <= 4.0):
        _fail(f"--resolution: must lie in [0.01, 4] map cells, got {resolution:g}")
    for f, what in ((map_file, "map"), (scen_file, "scenario file")):
        if not f.is_file():
            _fail(f"{f}: no such {what}")
    target = Path(out) if out else Path("results") / f"movingai-{map_file.stem}"
    try:
        check_target(target)
    except OutputError as exc:
        _fail(str(exc))
    where = {"out": target}

    def work():
        t0 = time.perf_counter()
        rows = run(map_file, scen_file, span, jobs, resolution, progress=not no_progress)
        if not rows:
            raise MapError(f"scenario {scen_file}: no instance in buckets {buckets}")
        meta = {"map": str(map_file), "scen": str(scen_file), "resolution": resolution, "instances": len(rows),
                "seconds": time.perf_counter() - t0}
        write(rows, target, meta)
        return rows

    try:
        rows = _interruptible(work, lambda: where["out"])
    except (MapError, hpfvva.ScenarioError) as exc:
        _fail(str(exc))
    except OutputError as exc:
        _fail(str(exc), 2 if exc.bad_input else 1)
    click.echo(format_table(by_bucket(rows)))
    reached = sum(r["status"] == "reached" for r in rows)
    click.echo(f"{len(rows)} instances, {reached} reached -> {target}")


@cli.command("report")
@click.argument("out", type=click.Path(file_okay=False, path_type=Path))
def report_cmd(out: Path) -> None:
    """Write OUT/report.html: the table and every plot of a batch (or of one run) in one self-contained page."""
    import hpfvva
    from hpfvva.report import build_report

    try:
        target = build_report(out)
    except hpfvva.ScenarioError as exc:
        _fail(str(exc))
    except OSError as exc:  # a read-only or full folder: the page cannot be written there
        _fail(f"{out}: cannot write report.html: {exc.strerror or exc}", 1)
    click.echo(f"report -> {target}")


@cli.command("models")
@click.argument("file", required=False, type=click.Path(path_type=Path))
def models_cmd(file: Path | None) -> None:
    """List every vehicle model with its states, controls and parameters; with FILE.py, the models a user wrote in it
    (contract v3, "Models a user writes")."""
    import hpfvva
    from hpfvva.translate import scenario_params

    if file is not None:
        from hpfvva import user_models

        try:
            names = user_models.classes(file)
            if not names:
                _fail(f"{file}: defines no model (a class with states, controls, G and F)")
            for name in names:
                um = user_models.read(file, name)
                doc = (type(um.instance).__doc__ or "").strip()
                click.echo(f"{file}:{name}: {doc.splitlines()[0] if doc else 'a model a user wrote'}")
                click.echo(f"  states (lambda): {', '.join(um.states)}")
                click.echo(f"  controls (u):    {', '.join(um.controls)}")
                if um.params:
                    shown = []
                    for k, (d, lo, hi) in um.params.items():
                        bounds = "" if (lo, hi) == (-float("inf"), float("inf")) else f" in [{lo:g}, {hi:g}]"
                        shown.append(f"{k} = {d:g}{bounds}")
                    click.echo("  params:          " + ", ".join(shown))
                for line in user_models.describe_traits(um):
                    click.echo(f"  {line}")
        except user_models.ModelFileError as exc:
            _fail(str(exc))
        return
    for d in hpfvva.models():
        click.echo(f"{d.name}: {d.description}")
        click.echo(f"  states (lambda): {', '.join(d.states)}")
        click.echo(f"  controls (u):    {', '.join(d.controls)}")
        if d.params:
            shown = scenario_params(d.name, d.params)
            click.echo("  params:          " + ", ".join(f"{n} = {v} ({m})" for n, v, m in shown))
        if d.name == "spherical":
            click.echo("  params:          actuation = 3 x m matrix B (default eq. (57): "
                       "[[1,0,0,1,0,0],[0,1,1,0,1,0],[0,1,0,1,0,1]])")


@cli.command("schema")
@click.option("-o", "--out", type=click.Path(dir_okay=False, path_type=Path),
              help="Write to this file (default: stdout).")
def schema_cmd(out: Path | None) -> None:
    """Print the JSON Schema of the scenario format (for editors with TOML schema support)."""
    import json

    import hpfvva
    from hpfvva.outputs import atomic_write_bytes

    text = json.dumps(hpfvva.scenario_schema(), indent=2) + "\n"
    if out is None:
        click.echo(text, nl=False)
        return
    try:
        atomic_write_bytes(out, text.encode())
    except OSError as exc:
        _fail(f"{out}: cannot write: {exc.strerror}")
    click.echo(f"schema -> {out}")


def main() -> None:  # pragma: no cover
    cli()


if __name__ == "__main__":  # pragma: no cover
    main()
