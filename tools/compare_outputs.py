"""Compare two folders of hpfvva outputs (a batch's, or one run's) file by file: CSV and NPZ byte for byte (NPZ by
array), JSON key by key with the keys that hold timings or memory left out. Prints each difference; exit 1 when
there is one. Usage: python tools/compare_outputs.py OLD NEW"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

TIMING = {"solve_seconds", "wall_seconds", "seconds", "replan_seconds", "cold_solve_seconds", "assemble", "factor",
          "triangular", "path", "peak_memory_mib", "timings", "output"}


def strip(v, key=None):
    if isinstance(v, dict):
        return {k: strip(x, k) for k, x in v.items() if k not in TIMING}
    if isinstance(v, list):
        return [strip(x) for x in v]
    return v


def diff(a, b, where=""):
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                out.append(f"{where}.{k}: only in {'new' if k in b else 'old'}")
            else:
                out += diff(a[k], b[k], f"{where}.{k}")
        return out
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        return [d for i, (x, y) in enumerate(zip(a, b, strict=True)) for d in diff(x, y, f"{where}[{i}]")]
    return [] if a == b else [f"{where}: {a!r} != {b!r}"[:300]]


def main(old: Path, new: Path) -> int:
    bad = 0
    for f in sorted(old.rglob("*")):
        if f.is_dir() or f.suffix not in (".csv", ".json", ".npz"):
            continue
        rel = f.relative_to(old)
        g = new / rel
        if not g.exists():
            print(f"{rel}: missing in new")
            bad += 1
            continue
        if f.suffix == ".json":
            d = diff(strip(json.loads(f.read_text())), strip(json.loads(g.read_text())))
        elif f.suffix == ".npz":
            a, b = np.load(f), np.load(g)
            d = [k for k in set(a.files) | set(b.files)
                 if k not in a.files or k not in b.files or a[k].tobytes() != b[k].tobytes()]
        else:
            if rel.name in ("batch.csv",):
                continue
            d = [] if f.read_bytes() == g.read_bytes() else ["bytes differ"]
        for line in d[:5]:
            print(f"{rel}: {line}")
        bad += bool(d)
    print(f"{bad} files differ")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1]), Path(sys.argv[2])))
