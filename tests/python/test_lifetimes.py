"""Issue 32: no process outlives the command that started it (a batch's children, a sweep's pool workers), an
interrupted batch writes nothing after it says so, and signals during the imports or an OctoMap read are answered
as documented. Each test starts the real command and signals it as a user (or the system) would."""

from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path

import pytest
from conftest import ROOT, SCENARIOS, hpfvva_exe
from test_reliability import edited

QUICK = ROOT / "python" / "hpfvva" / "data" / "quickstart.toml"


def _children(pid: int) -> set[int]:
    """Every descendant of pid (from /proc/PID/task/*/children, recursively)."""
    out: set[int] = set()
    unvisited = [pid]
    while unvisited:
        p = unvisited.pop()
        for task in Path(f"/proc/{p}/task").glob("*"):
            try:
                kids = {int(k) for k in (task / "children").read_text().split()}
            except OSError:
                continue
            unvisited += list(kids - out)
            out |= kids
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().split(")")[-1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _wait_for(cond, timeout: float, step: float = 0.05):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        got = cond()
        if got:
            return got
        time.sleep(step)
    return None


def _long(tmp_path: Path, name: str) -> Path:
    """The quick start flown for 20 minutes of its time at rtol 1e-12 (4.5 million steps, 20 s of integration)."""
    return edited(tmp_path, QUICK, {"name": name, "simulation.t_end": 1200.0, "simulation.rtol": 1e-12,
                                    "simulation.atol": 1e-14, "expect": None}, f"{name}.toml")


def _start(*args: str, **kw) -> subprocess.Popen:
    return subprocess.Popen([hpfvva_exe(), *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            stdin=subprocess.DEVNULL, **kw)


def _running_children(proc: subprocess.Popen, n: int) -> set[int]:
    kids = _wait_for(lambda: (k := _children(proc.pid)) and len(k) >= n and k, 60)
    assert kids, "the command never started its children"
    return kids


def test_kill_9_of_a_batch_ends_its_children_and_none_writes_afterwards(tmp_path):
    files = [str(_long(tmp_path, f"long{i}")) for i in range(2)]
    out = tmp_path / "b"
    proc = _start("batch", *files, "--jobs", "2", "--no-plots", "--no-view", "-o", str(out))
    kids = _running_children(proc, 2)
    time.sleep(1.0)  # the children are past their imports, flying
    proc.kill()
    proc.communicate()
    assert _wait_for(lambda: not any(_alive(k) for k in kids), 10), "a child outlived its batch"
    time.sleep(1.0)
    assert not (out / "long0").exists() and not (out / "long1").exists()


def test_sigint_to_a_batch_stops_its_children_before_it_says_so(tmp_path):
    fast = str(edited(tmp_path, SCENARIOS / "paper" / "fig25-29-spherical-target.toml", {"name": "fast"}, "a.toml"))
    files = [fast, str(_long(tmp_path, "long0"))]
    out = tmp_path / "b"
    proc = _start("batch", *files, "--jobs", "2", "--no-plots", "--no-view", "-o", str(out))
    assert _wait_for(lambda: (out / "fast").is_dir(), 90), "the fast scenario never finished"
    time.sleep(2.0)  # its child has printed its row and exited: the batch has it
    kids = _children(proc.pid)
    assert kids
    proc.send_signal(signal.SIGINT)  # to the batch alone (kill -INT), not to its process group
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 1
    lines = err.strip().splitlines()
    assert "interrupted; 1 of 2 scenarios had finished" in lines[-1] and "stopped and wrote nothing" in lines[-1], err
    assert "Traceback" not in err
    assert not any(_alive(k) for k in kids)  # stopped before the line was printed
    time.sleep(1.0)
    assert (out / "fast" / "summary.json").is_file() and not (out / "long0").exists()
    assert not (out / "batch.json").exists() and not list(out.glob(".long0.tmp-*"))


def test_kill_9_of_a_sweep_ends_its_workers_and_frees_the_pipe(tmp_path):
    src = _long(tmp_path, "sweep")
    proc = _start("sweep", str(src), "--vary", "controller.k_u=6,7,8,9", "--jobs", "2", "--no-plots",
                  "--no-progress", "-o", str(tmp_path / "sw"))
    kids = _running_children(proc, 2)
    time.sleep(1.0)
    proc.kill()
    t0 = time.monotonic()
    proc.communicate(timeout=30)  # EOF on stdout and stderr: no worker holds them any more
    assert time.monotonic() - t0 < 15
    assert _wait_for(lambda: not any(_alive(k) for k in kids), 10), "a pool worker outlived its sweep"
    assert not (tmp_path / "sw").exists()


def test_ctrl_c_while_the_command_is_still_importing_is_one_line():
    proc = _start("run", str(QUICK), "-o", "/nonexistent-never-written")
    time.sleep(0.15)  # well inside the 0.8 s of imports
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 1 and "Traceback" not in err, err
    assert err.strip().splitlines() == ["hpfvva: interrupted; no output was written"]


def test_sigusr1_during_an_octomap_read_dumps_the_stacks_and_the_map_still_reads(tmp_path):
    # The documented stack dump (faulthandler on SIGUSR1) goes to the terminal while OctoMap reads its tree: the
    # read's own error capture never touches file descriptor 2, so the dump cannot be mistaken for a read error.
    proc = _start("plan", str(SCENARIOS / "geb079-octomap.toml"), "-o", str(tmp_path / "o"), "--no-plots",
                  "--no-view")

    def usr1_caught() -> bool:
        try:
            caught = next(line for line in Path(f"/proc/{proc.pid}/status").read_text().splitlines()
                          if line.startswith("SigCgt:"))
        except (OSError, StopIteration):
            return False
        return bool(int(caught.split()[1], 16) & (1 << (signal.SIGUSR1 - 1)))

    assert _wait_for(usr1_caught, 60, 0.002), "faulthandler never registered SIGUSR1"
    sent = 0
    while proc.poll() is None and sent < 40:
        os.kill(proc.pid, signal.SIGUSR1)
        sent += 1
        time.sleep(0.02)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err[-2000:]
    assert "Thread 0x" in err and "could not read" not in err


def test_an_interrupt_while_the_work_thread_writes_leaves_no_temporary_folder(tmp_path):
    """The CLI's interrupt (cancel) races the abandoned work thread, which goes on writing into its temporary
    folder and may be about to begin one: neither may leave a sibling behind (CI once found `.o.tmp-*` after a
    SIGTERM at 2.7 s)."""
    import threading

    from hpfvva.outputs import folder

    out = tmp_path / "o"
    started = threading.Event()
    errors: list[BaseException] = []

    def writer():
        try:
            with folder.output_folder(out) as tmp:
                started.set()
                for i in range(100000):  # files keep appearing until the folder is taken away
                    (tmp / f"f{i}.csv").write_text("x" * 64)
        except BaseException as exc:  # OutputError once its folder is gone
            errors.append(exc)

    def beginner():
        try:
            with folder.output_folder(out):
                pass
        except BaseException as exc:  # KeyboardInterrupt: cancel() came first
            errors.append(exc)

    try:
        t = threading.Thread(target=writer)
        t.start()
        assert started.wait(10)
        time.sleep(0.05)
        folder.cancel(out)
        left = sorted(p.name for p in tmp_path.iterdir())  # what os._exit would leave, the writer still running
        late = threading.Thread(target=beginner)  # a folder begun after the interrupt
        late.start()
        t.join(30)
        late.join(30)
        assert left == [], left
        assert not t.is_alive() and not late.is_alive()
        assert sorted(p.name for p in tmp_path.iterdir()) == []
        assert len(errors) == 2 and isinstance(errors[1], KeyboardInterrupt), errors
    finally:
        folder._cancelled.clear()  # this process's later tests write folders


def test_a_ctrl_c_inside_a_compiled_module_s_initialisation_is_the_same_one_line(monkeypatch, capsys):
    # pybind11 turns a KeyboardInterrupt raised while hpfvva._core initialises into "ImportError: initialization
    # failed" with the interrupt as its cause (seen once in a fresh clone's run of the test above): the entry point
    # answers it as the Ctrl-C it is; any other ImportError still propagates
    import builtins

    import hpfvva_entry

    real = builtins.__import__

    def failing(cause):
        def imp(name, *args, **kwargs):
            if name == "hpfvva.cli.main":
                if cause is None:
                    raise ImportError("no module")
                raise ImportError("initialization failed") from cause
            return real(name, *args, **kwargs)
        return imp

    monkeypatch.setattr(builtins, "__import__", failing(KeyboardInterrupt()))
    with pytest.raises(SystemExit) as exc:
        hpfvva_entry.main()
    assert exc.value.code == 1
    assert capsys.readouterr().err.strip().splitlines() == ["hpfvva: interrupted; no output was written"]
    monkeypatch.setattr(builtins, "__import__", failing(None))
    with pytest.raises(ImportError, match="no module"):
        hpfvva_entry.main()
