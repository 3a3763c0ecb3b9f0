"""No process outlives the command that started it (issue 32): a batch's children and a sweep's pool workers are
killed by the kernel when their parent ends, however it ends (PR_SET_PDEATHSIG), and a batch stops its children
itself, waiting for them, before it says it was interrupted."""

from __future__ import annotations

import contextlib
import ctypes
import os
import signal
import subprocess
import threading

PARENT_ENV = "HPFVVA_PARENT_PID"  # a batch child's parent, for the check after PR_SET_PDEATHSIG
_PR_SET_PDEATHSIG = 1


def die_with_parent(parent_pid: int | None = None) -> bool:
    """Ask the kernel to SIGKILL this process when its parent thread ends (Linux prctl PR_SET_PDEATHSIG); then, if
    the parent named is already gone (it ended before the request was made), end now. False where the system has
    no prctl (the caller then relies on its parent's own clean-up)."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        ok = libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0) == 0
    except (OSError, AttributeError):
        ok = False
    if parent_pid is not None and os.getppid() != parent_pid:
        os._exit(1)  # re-parented already: the command that started this one has ended
    return ok


def worker_init() -> None:
    """A pool worker: killed with its parent, and deaf to the terminal's Ctrl-C (the parent answers it, and stops
    the pool)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # the pool's own terminate() ends it (not the command's handler)
    die_with_parent(os.getppid())


class Children:
    """The child processes a command has running, so that an interrupt can stop every one of them (SIGKILL to its
    process group) and wait for it before the command says what was written. Once stopped, no new child starts."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._live: set[subprocess.Popen] = set()
        self.stopped = False

    def start(self, args: list[str], **kw) -> subprocess.Popen | None:
        """Popen(args) in a process group of its own (the terminal's Ctrl-C reaches only the parent, which stops
        it); None once stopped."""
        with self._lock:
            if self.stopped:
                return None
            env = dict(kw.pop("env", None) or os.environ, **{PARENT_ENV: str(os.getpid())})
            proc = subprocess.Popen(args, start_new_session=True, env=env, **kw)
            self._live.add(proc)
            return proc

    def done(self, proc: subprocess.Popen) -> None:
        with self._lock:
            self._live.discard(proc)

    def stop(self) -> None:
        """Kill every running child and wait for each (after this, none can write anything)."""
        with self._lock:
            self.stopped = True
            live = list(self._live)
        for proc in live:
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(proc.pid, signal.SIGKILL)
        for proc in live:
            with contextlib.suppress(Exception):
                proc.wait(timeout=10)
