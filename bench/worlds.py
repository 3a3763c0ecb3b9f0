"""The benchmark worlds shared by bench/ scripts.

city: a 64 m cube of 60 random buildings (numpy's default_rng(3): centres uniform in [6, 58]^2, footprints 2 to 6 m,
heights 10 to 50 m; those within 8 m of the start (4, 4) or the goal (60, 60) left out), start (4, 4, 20), goal
(60, 60, 20) of radius 2. At resolution 1 a 65^3 grid (bench/sensing.py's city), at 0.5 a 129^3 one (issue 34's:
1.75 M unknowns, three quarters of them below W = 1e-7, the deepest near 1e-44).
"""

from __future__ import annotations

import numpy as np

CITY_SEED = 3


def city(seconds: float = 20.0, seed: int = CITY_SEED, resolution: float = 1.0) -> dict:
    """The city as a scenario table (a [sensing] table at range 10 m and 5 Hz; drop it for a full-knowledge plan)."""
    rng = np.random.default_rng(seed)
    buildings = []
    for _ in range(60):
        x, y = rng.uniform(6, 58, 2)
        w, d = rng.uniform(2, 6, 2)
        h = rng.uniform(10, 50)
        if np.hypot(x - 4, y - 4) < 8 or np.hypot(x - 60, y - 60) < 8:
            continue  # keep start and goal clear
        buildings.append({"shape": "box", "min": [x - w / 2, y - d / 2, 0.0], "max": [x + w / 2, y + d / 2, h]})
    n = int(round(64 / resolution)) + 1
    return {"name": f"city-{n}", "world": {"dims": 3, "lower": [0.0, 0.0, 0.0], "upper": [64.0, 64.0, 64.0],
                                           "resolution": resolution, "obstacles": buildings},
            "vehicle": {"model": "spherical", "position": [4.0, 4.0, 20.0], "state": {"v": 0.05, "theta": 1.5708}},
            "field": {"type": "harmonic", "goal": [60.0, 60.0, 20.0], "goal_radius": 2.0, "speed": 2.0},
            "controller": {"k_u": 4.0, "k_lambda": 4.0},
            "sensing": {"range": 10.0, "rate": 5.0},
            "simulation": {"t_end": seconds, "output_dt": 0.05}}
