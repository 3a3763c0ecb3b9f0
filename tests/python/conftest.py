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
    """The `hpfvva` command with args, in a process of its own: forked from this one (the libraries already
    imported: a command costs its work, not its 0.7 s of imports), or started afresh where fork is unsafe (MPI
    started in this process) or HPFVVA_TEST_EXEC=1 asks for it. Either way the command runs as from the shell:
    its own stdout, stderr, exit status, signal handlers and Python's default warning filters."""
    if os.environ.get("HPFVVA_TEST_EXEC") == "1" or _mpi_started():
        full_env = dict(os.environ)
        full_env.update(env or {})
        return subprocess.run([hpfvva_exe(), *args], capture_output=True, text=True, cwd=cwd, env=full_env,
                              timeout=600)
    return _forked_cli(list(args), cwd, env or {})


def _mpi_started() -> bool:
    if "hpfvva._core" not in sys.modules:
        return False
    try:
        import ctypes

        lib = ctypes.CDLL("libmpi.so.40", mode=4)  # RTLD_NOLOAD: only if this process has it loaded
    except OSError:
        return False
    flag = ctypes.c_int(0)
    lib.MPI_Initialized(ctypes.byref(flag))
    return bool(flag.value)


def _forked_cli(args: list[str], cwd: Path | None, env: dict) -> subprocess.CompletedProcess:
    import selectors
    import signal
    import time

    import hpfvva.cli.main  # noqa: F401 - imported here once, inherited by every fork

    r_out, w_out = os.pipe()
    r_err, w_err = os.pipe()
    pid = os.fork()
    if pid == 0:  # the command, as from the shell
        code = 1
        try:
            os.dup2(w_out, 1)
            os.dup2(w_err, 2)
            for fd in (r_out, w_out, r_err, w_err):
                os.close(fd)
            devnull = os.open(os.devnull, os.O_RDONLY)
            os.dup2(devnull, 0)
            if cwd is not None:
                os.chdir(cwd)
            os.environ.update({k: str(v) for k, v in env.items()})
            sys.stdin = open(0, closefd=False)  # noqa: SIM115
            sys.stdout = sys.__stdout__ = open(1, "w", closefd=False, buffering=1)  # noqa: SIM115
            sys.stderr = sys.__stderr__ = open(2, "w", closefd=False, buffering=1)  # noqa: SIM115
            import warnings

            warnings.resetwarnings()  # Python's defaults, not the test run's errors
            for category in (DeprecationWarning, PendingDeprecationWarning, ImportWarning, ResourceWarning):
                warnings.simplefilter("ignore", category)
            signal.signal(signal.SIGINT, signal.default_int_handler)
            signal.signal(signal.SIGTERM, signal.SIG_DFL)
            sys.argv = ["hpfvva", *args]
            from hpfvva_entry import main

            try:
                main()
                code = 0
            except SystemExit as exc:
                code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
        except BaseException:  # noqa: BLE001 - what the shell would see: the traceback and status 1
            import traceback

            traceback.print_exc()
            code = 1
        finally:
            try:
                sys.stdout.flush()
                sys.stderr.flush()
            finally:
                os._exit(code)
    os.close(w_out)
    os.close(w_err)
    chunks: dict[int, list[bytes]] = {r_out: [], r_err: []}
    sel = selectors.DefaultSelector()
    for fd in chunks:
        sel.register(fd, selectors.EVENT_READ)
    deadline = time.monotonic() + 600
    open_fds = set(chunks)
    while open_fds:
        left = deadline - time.monotonic()
        if left <= 0:
            os.kill(pid, signal.SIGKILL)
            break
        for key, _ in sel.select(timeout=min(left, 1.0)):
            data = os.read(key.fd, 65536)
            if data:
                chunks[key.fd].append(data)
            else:
                sel.unregister(key.fd)
                open_fds.discard(key.fd)
    sel.close()
    _, status = os.waitpid(pid, 0)
    for fd in (r_out, r_err):
        os.close(fd)
    code = os.waitstatus_to_exitcode(status)
    out, err = (b"".join(chunks[fd]).decode("utf-8", "replace") for fd in (r_out, r_err))
    return subprocess.CompletedProcess([hpfvva_exe(), *args], code, out, err)


def assert_bad_input(path: Path, needles: list[str]) -> None:
    """Loading the scenario at `path` is refused in one line that starts with the file and holds every needle."""
    import hpfvva

    with pytest.raises(hpfvva.ScenarioError) as err:
        hpfvva.load_scenario(path)
    msg = str(err.value)
    assert "\n" not in msg and msg.startswith(str(path)), msg
    for needle in needles:
        assert needle in msg, msg


@pytest.fixture
def cli():
    return run_cli


@pytest.fixture
def scenarios_dir() -> Path:
    return SCENARIOS
