"""The antipodal-circle test of the multi-agent collision-avoidance literature: N vehicles evenly on a circle,
each flying to the point opposite, every one avoiding the others; N = 2, 4, 8, 16, spherical and fixed-wing
models (the scenarios of tools/make_antipodal.py). Printed per run: the overall status, how many vehicles
arrived, their arrival times (first and last), the minimum separation over every pair against the radii sum,
and the wall time.

    python bench/antipodal.py            # every N
    python bench/antipodal.py 2 4        # some
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import hpfvva
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tools"))
from make_antipodal import RADIUS, write  # noqa: E402


def main() -> None:
    sizes = tuple(int(a) for a in sys.argv[1:]) or (2, 4, 8, 16)
    print(f"{'scenario':>28} {'status':>10} {'arrived':>8} {'first':>7} {'last':>7} {'min sep':>8} {'radii sum':>9} "
          f"{'wall s':>7}")
    with tempfile.TemporaryDirectory() as tmp:
        for path in write(Path(tmp), sizes, dense=False):
            sc = hpfvva.load_scenario(path)
            t0 = time.perf_counter()
            res = hpfvva.run(sc)
            wall = time.perf_counter() - t0
            times = [r.arrival_time for r in res.runs]
            arrived = [t for t in times if t is not None]
            first = f"{min(arrived):7.2f}" if arrived else "      -"
            last = f"{max(arrived):7.2f}" if arrived else "      -"
            print(f"{path.stem:>28} {res.summary()['status']:>10} {len(arrived):>3}/{len(times):<4} {first} {last} "
                  f"{float(np.min(res.separation)):8.3f} {2 * RADIUS:9.3f} {wall:7.1f}")


if __name__ == "__main__":
    main()
