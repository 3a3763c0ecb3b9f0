"""Independent reference geometry in numpy (not the C++ code under test)."""

from __future__ import annotations

import numpy as np


def signed_distance(obstacles, points: np.ndarray, dims: int) -> np.ndarray:
    pts = np.asarray(points, dtype=float)[:, :dims]
    best = np.full(len(pts), np.inf)
    for ob in obstacles:
        if ob.shape == "box":
            c = 0.5 * (ob.min + ob.max)
            h = 0.5 * (ob.max - ob.min)
            q = np.abs(pts - c) - h
            d = np.linalg.norm(np.maximum(q, 0), axis=1) + np.minimum(q.max(axis=1), 0)
        elif ob.shape == "sphere":
            d = np.linalg.norm(pts - ob.center, axis=1) - ob.radius
        elif ob.shape == "cylinder":
            qr = np.linalg.norm(pts[:, :2] - ob.center, axis=1) - ob.radius
            qz = np.abs(pts[:, 2] - 0.5 * (ob.z_min + ob.z_max)) - 0.5 * (ob.z_max - ob.z_min)
            q = np.column_stack([qr, qz])
            d = np.linalg.norm(np.maximum(q, 0), axis=1) + np.minimum(q.max(axis=1), 0)
        else:
            raise ValueError(f"no reference distance for shape {ob.shape!r}")
        best = np.minimum(best, d)
    return best
