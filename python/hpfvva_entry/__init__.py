"""The `hpfvva` command's entry point, outside the hpfvva package so that importing it takes no time: a Ctrl-C
while the package and its libraries load (about 0.8 s) ends the command with its one line, not a traceback.
SIGTERM (`kill PID`, `timeout`, a CI job's cancel) is answered as Ctrl-C is: no output folder swapped in, no
temporary one left, one line, exit 1."""

import signal
import sys


def _terminate(signum, frame):
    raise KeyboardInterrupt


def main() -> int | None:
    if signal.getsignal(signal.SIGTERM) == signal.SIG_DFL:  # an ignored SIGTERM stays ignored
        signal.signal(signal.SIGTERM, _terminate)
    try:
        from hpfvva.cli.main import cli

        return cli()
    except KeyboardInterrupt:  # before any output folder is begun (the runs' own Ctrl-C is answered in the CLI)
        _interrupted()
    except ImportError as exc:
        # a Ctrl-C while a compiled module initialises (hpfvva._core, numpy's) reaches here as that module's
        # "initialization failed", the KeyboardInterrupt as its cause
        if _from_interrupt(exc):
            _interrupted()
        raise


def _from_interrupt(exc: BaseException) -> bool:
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return True
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return False


def _interrupted() -> None:
    sys.stderr.write("hpfvva: interrupted; no output was written\n")
    sys.stderr.flush()
    raise SystemExit(1) from None
