"""Writes fitness.png, the intensity map of the figs. 43-46 scenarios (bright = fit for motion).

    python scenarios/paper/maps/make_fitness_map.py

Dark blobs (low fitness) on a bright field, and one black (beta = 0) block that must never be entered.
"""

from pathlib import Path

import numpy as np
from PIL import Image

n = 200
y, x = np.mgrid[0:n, 0:n] / (n - 1) * 10.0  # row 0 at y = 10 after the flip below
y = 10.0 - y
fit = np.ones((n, n))
for cx, cy, r, depth in [(3.0, 3.5, 1.6, 0.97), (6.5, 6.0, 1.8, 0.97), (6.8, 2.2, 1.2, 0.9), (2.8, 7.5, 1.3, 0.9),
                         (5.0, 4.8, 0.9, 0.95)]:
    fit *= 1.0 - depth * np.exp(-((x - cx) ** 2 + (y - cy) ** 2) / (2 * (r / 2) ** 2))
fit[(x > 4.2) & (x < 5.8) & (y > 7.6) & (y < 9.2)] = 0.0
Image.fromarray(np.round(np.clip(fit, 0, 1) * 255).astype(np.uint8)).save(Path(__file__).with_name("fitness.png"))
