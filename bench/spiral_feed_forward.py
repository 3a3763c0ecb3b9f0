"""Field tracking on the search spiral of figs. 34-37 (scenarios/paper/fig34-37-spiral-search.toml), with and
without the feed-forward of the reference's derivative along the motion ([controller] feed_forward).

The field's own integral curves are Archimedean: the radius grows by `spacing` per turn. A vehicle that lags
the field grows faster. Printed per run: the radius growth per turn over the second half of the run (a
least-squares slope of rho against the unwrapped polar angle, times 2 pi), the heading lag to the field
(mean over the second half and at the end, degrees) and the status.

    python bench/spiral_feed_forward.py
"""

from __future__ import annotations

import sys
from pathlib import Path

import hpfvva
import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def growth_per_turn(run: hpfvva.Run, centre: np.ndarray) -> float:
    p = run.position[:, :2] - centre
    t = run.t
    late = t >= 0.5 * t[-1]
    angle = np.unwrap(np.arctan2(p[:, 1], p[:, 0]))[late]
    rho = np.hypot(p[:, 0], p[:, 1])[late]
    slope = np.polyfit(angle, rho, 1)[0]
    return float(abs(slope) * 2 * np.pi)


def measure(feed_forward: bool, path: Path) -> dict:
    sc = hpfvva.load_scenario(path)
    sc.controller.feed_forward = feed_forward
    res = hpfvva.run(sc)
    run = res.runs[0]
    tr = run.summary()["tracking"]
    return {"feed_forward": feed_forward, "status": run.status,
            "growth_per_turn": growth_per_turn(run, np.asarray(sc.field.center, dtype=float)),
            "spacing": float(sc.field.spacing), "lag_mean": tr["lag_deg_mean_second_half"],
            "lag_final": tr["lag_deg_final"]}


def main() -> None:
    path = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "scenarios/paper/fig34-37-spiral-search.toml"
    print(f"{path.name}: radius growth per turn (the field's own: spacing) and heading lag")
    print(f"{'feed_forward':>12} {'status':>10} {'growth/turn':>12} {'spacing':>8} {'lag mean 2nd half':>18} "
          f"{'lag final':>10}")
    for ff in (False, True):
        m = measure(ff, path)
        print(f"{str(m['feed_forward']):>12} {m['status']:>10} {m['growth_per_turn']:12.3f} {m['spacing']:8.3f} "
              f"{m['lag_mean']:18.3f} {m['lag_final']:10.3f}")


if __name__ == "__main__":
    main()
