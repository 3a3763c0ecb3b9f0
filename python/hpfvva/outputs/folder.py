"""Output folders that are complete and consistent, or absent: everything is written into a temporary sibling
`.<OUT's name>.tmp-*` and swapped into place at the end (an atomic exchange where the system has one), so that
a kill at any moment leaves either the old folder or the new one, and a new run never leaves an earlier run's
files beside its own. A temporary sibling left by a kill is removed by the next run into OUT."""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import errno
import os
import shutil
import tempfile
import threading
from collections.abc import Iterator
from pathlib import Path

from ..errors import OutputError
from .files import _UMASK

# Taken around the final swap; cancel() takes it too, so that an interrupted process never swaps in a folder
# it is removing.
_COMMIT = threading.Lock()
_cancelled = threading.Event()
_RENAME_EXCHANGE = 2
_AT_FDCWD = -100
_libc = None


def _exchange(a: Path, b: Path) -> bool:
    """Atomically swap two paths (Linux renameat2 RENAME_EXCHANGE); False where unsupported."""
    global _libc
    try:
        if _libc is None:
            _libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        fn = _libc.renameat2
    except (OSError, AttributeError):
        return False
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    if fn(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP):
        return False
    raise OSError(err, os.strerror(err), str(a))


def _prefix(out: Path) -> str:
    return f".{out.name}.tmp-"


def remove_stale(out: Path) -> None:
    """Temporary siblings of OUT left by a killed run, or being written by this process's abandoned work thread:
    each is first renamed (the writer's next file then fails to open) and then removed, again while files appear
    in it."""
    with contextlib.suppress(FileNotFoundError):
        for p in out.parent.iterdir():
            if not p.name.startswith(_prefix(out)):
                continue
            dead = p.with_name(p.name + "x")
            try:
                os.rename(p, dead)
            except OSError:
                dead = p
            for _ in range(20):
                shutil.rmtree(dead, ignore_errors=True)
                if not os.path.lexists(dead):
                    break


# a folder holding one of these is an hpfvva output
MARKERS = ("summary.json", "batch.json", "sweep.json", "movingai.json")


def follow_link(out: Path) -> Path:
    """OUT as a symbolic link is followed: the output is written beside and swapped into the link's target (a
    link to a link, to its end; a dangling link, to the folder it names). The link itself stays as it is."""
    out = Path(out)
    try:
        return Path(os.path.realpath(out)) if out.is_symlink() else out
    except OSError:  # a name too long for the file system: check_target says so in its line
        return out


def check_target(out: Path) -> None:
    """OUT must be a folder this tool may fill: OutputError(bad_input=True) when it cannot be one."""
    out = follow_link(out)
    name_max = 255
    with contextlib.suppress(OSError, ValueError, AttributeError):
        name_max = os.pathconf(next((str(p) for p in out.parents if p.exists()), "/"), "PC_NAME_MAX")
    for part in out.parts:  # the folder's own name also carries the temporary sibling's prefix and suffix
        if len(os.fsencode(part)) + (len(_prefix(out)) + 8 if part == out.name else 0) > name_max:
            raise OutputError(f"{out}: the name {part[:24]}... is longer than this file system allows "
                              f"({name_max} bytes)", bad_input=True)
    if out.exists() and not out.is_dir():
        raise OutputError(f"{out}: exists and is not a folder", bad_input=True)
    parent = out.parent
    for p in (parent, *parent.parents):
        if p.exists():
            if not p.is_dir():
                raise OutputError(f"{out}: cannot be a folder ({p} is a file)", bad_input=True)
            if not os.access(p, os.W_OK | os.X_OK) and p == parent:
                raise OutputError(f"{out}: no permission to write in {p}", bad_input=True)
            break
    if out.is_dir() and any(out.iterdir()) and not any((out / m).exists() for m in MARKERS):
        raise OutputError(f"{out}: exists and holds files that are not an hpfvva output (no summary.json); "
                          "choose another -o", bad_input=True)


@contextlib.contextmanager
def output_folder(out: Path) -> Iterator[Path]:
    """Yield a fresh temporary sibling of OUT to write into; on success it becomes OUT."""
    out = Path(os.path.abspath(follow_link(out)))
    check_target(out)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        with _COMMIT:  # after cancel() no temporary folder is begun
            if _cancelled.is_set():
                raise KeyboardInterrupt
            remove_stale(out)
            tmp = Path(tempfile.mkdtemp(prefix=_prefix(out), dir=out.parent))
    except OSError as exc:
        raise OutputError(f"{out}: cannot create the output folder: {exc.strerror}", bad_input=True) from None
    try:
        yield tmp
        os.chmod(tmp, 0o777 & ~_UMASK)
        with _COMMIT:
            if _cancelled.is_set():
                raise KeyboardInterrupt
            _commit(tmp, out)
    except OSError as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        raise OutputError(f"{out}: writing failed: {exc.strerror or exc}") from None
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def _commit(tmp: Path, out: Path) -> None:
    if out.exists():
        if not _exchange(tmp, out):
            old = Path(tempfile.mkdtemp(prefix=_prefix(out), dir=out.parent))
            os.rename(out, old / "old")
            os.rename(tmp, out)
            tmp = old
        shutil.rmtree(tmp, ignore_errors=True)  # the old folder now
    else:
        os.rename(tmp, out)


def cancel(out: Path | None, timeout: float = 1.0) -> None:
    """After an interrupt: no folder is swapped in from now on, and OUT's temporary siblings are removed."""
    got = _COMMIT.acquire(timeout=timeout)
    try:
        _cancelled.set()
    finally:
        if got:
            _COMMIT.release()
    if out is not None:
        remove_stale(Path(os.path.abspath(follow_link(out))))

