"""Reading a [wind] file (contract v2, "Wind"): an npz of a node-centred lattice, arrays lower, upper, spacing
(a number or one per axis) and wx, wy, wz (one axis per lattice axis, x first). Every problem is one WindFileError
line; the caller names the scenario file, table and key."""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np

from .images import regular_file
from .model import WindData

MAX_WIND_NODES = 20_000_000
KEYS = ("lower", "upper", "spacing", "wx", "wy", "wz")


class WindFileError(Exception):
    """A problem with a wind file, in one line."""


def read_wind(file: Path) -> WindData:
    regular_file(file, "wind file", WindFileError)
    try:
        with np.load(file, allow_pickle=False) as z:
            missing = [k for k in KEYS if k not in z.files]
            if missing:
                raise WindFileError(f"wind file {file} lacks the array{'s' if len(missing) > 1 else ''} "
                                    f"{', '.join(missing)} (it needs {', '.join(KEYS)})")
            raw = {k: z[k] for k in KEYS}
    except WindFileError:
        raise
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise WindFileError(f"cannot read wind file {file} (an .npz of {', '.join(KEYS)}): {exc}") from None
    for k, a in raw.items():
        if a.dtype.kind not in "iuf":
            raise WindFileError(f"wind file {file}: {k} must hold numbers, got dtype {a.dtype}")
    lower = np.atleast_1d(raw["lower"]).astype(float)
    upper = np.atleast_1d(raw["upper"]).astype(float)
    d = lower.size
    if lower.ndim != 1 or upper.shape != lower.shape or d not in (2, 3):
        raise WindFileError(f"wind file {file}: lower and upper must have 2 or 3 entries each, got "
                            f"{lower.size} and {upper.size}")
    given = np.atleast_1d(raw["spacing"]).astype(float)
    spacing = np.broadcast_to(given.ravel(), (d,)).copy() if given.ndim == 1 and given.size in (1, d) else None
    if spacing is None:
        raise WindFileError(f"wind file {file}: spacing must be one number or {d} in a row, got an array of shape "
                             f"{np.shape(raw['spacing'])}")
    for name, v in (("lower", lower), ("upper", upper), ("spacing", spacing)):
        if not np.all(np.isfinite(v)):
            raise WindFileError(f"wind file {file}: {name} must be finite, got {v.tolist()}")
    if not np.all(spacing > 0):
        raise WindFileError(f"wind file {file}: spacing must be positive, got {spacing.tolist()}")
    if not np.all(upper > lower):
        raise WindFileError(f"wind file {file}: upper must exceed lower on every axis")
    nodes = (upper - lower) / spacing
    shape = tuple(int(round(n)) + 1 for n in nodes)
    if not np.allclose(nodes, np.round(nodes), rtol=0, atol=1e-6):
        raise WindFileError(f"wind file {file}: (upper - lower) / spacing must be whole numbers of cells, got "
                            f"{', '.join(f'{n:g}' for n in nodes)}")
    if int(np.prod(shape)) > MAX_WIND_NODES:
        raise WindFileError(f"wind file {file}: {' x '.join(map(str, shape))} nodes, more than the "
                            f"{MAX_WIND_NODES:,} this tool reads")
    w = []
    for k in ("wx", "wy", "wz"):
        a = raw[k].astype(float)
        if a.shape != shape:
            raise WindFileError(f"wind file {file}: {k} has shape {a.shape}, but lower, upper and spacing give "
                                f"{shape} nodes")
        bad = ~np.isfinite(a)
        if bad.any():
            idx = tuple(int(i) for i in np.argwhere(bad)[0])
            where = lower + spacing * np.array(idx)
            raise WindFileError(f"wind file {file}: {k} holds {int(bad.sum())} non-finite value"
                                f"{'s' if bad.sum() > 1 else ''}, the first at node {idx} "
                                f"({', '.join(f'{x:g}' for x in where)})")
        w.append(np.ascontiguousarray(a))
    return WindData(lower, upper, spacing, tuple(w))
