"""Writes two-routes-wind.npz, the wind of the two-route scenarios (two-routes-*.toml): a tailwind band (+x) along
the north route around the block and a headwind band (-x) along the south route, calm at the start and the goal.

    python scenarios/wind/make_two_routes.py
"""

from pathlib import Path

import numpy as np

LOWER, UPPER, SPACING = np.array([0.0, 0.0]), np.array([20.0, 12.0]), 0.25
PEAK = 0.5  # half the airspeed of the scenarios' vehicle


def smoothstep(a: np.ndarray, lo: float, hi: float) -> np.ndarray:
    s = np.clip((a - lo) / (hi - lo), 0.0, 1.0)
    return s * s * (3.0 - 2.0 * s)


def wind(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    band = smoothstep(x, 3.5, 6.0) * (1.0 - smoothstep(x, 14.0, 16.5))  # the length of the block
    return PEAK * band * np.tanh((y - 6.75) / 0.75)  # north (+y) of the block's centre line: +x


def main() -> None:
    axes = [np.arange(LOWER[k], UPPER[k] + SPACING / 2, SPACING) for k in range(2)]
    x, y = np.meshgrid(*axes, indexing="ij")
    wx = wind(x, y)
    out = Path(__file__).with_name("two-routes-wind.npz")
    np.savez_compressed(out, lower=LOWER, upper=UPPER, spacing=np.array(SPACING), wx=wx, wy=np.zeros_like(wx),
                        wz=np.zeros_like(wx))
    print(f"{out}: {wx.shape[0]} x {wx.shape[1]} nodes, |w| <= {np.abs(wx).max():.3g}")


if __name__ == "__main__":
    main()
