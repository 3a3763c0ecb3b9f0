"""`hpfvva map info MAP` (contract v3): what a map holds before anything is planned on it: its format, bounds and
resolution, the counts and areas (volumes) of its free, occupied and unknown cells, and five free points a start
or goal may be put at (at least 4 cells, or half the largest clearance, from any cell that is not free, spread
over the map: each the farthest from the ones before it, the first the one with the most clearance)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .scenario.maps import FREE, MapData, read_map

FORMATS = {"ros": "ROS map_server map", "movingai": "MovingAI grid map", "octomap": "OctoMap tree"}
POINTS = 5


def cell_centres(data: MapData, index: np.ndarray) -> np.ndarray:
    """World coordinates of cells given by their array indices (row, col) or (layer, row, col)."""
    r = data.resolution
    if data.dims == 2:
        rows = data.state.shape[0]
        x = data.lower[0] + (index[:, 1] + 0.5) * r
        y = data.lower[1] + (rows - 1 - index[:, 0] + 0.5) * r
        return data.to_world(np.column_stack([x, y]))
    rows = data.state.shape[1]
    x = data.lower[0] + (index[:, 2] + 0.5) * r
    y = data.lower[1] + (rows - 1 - index[:, 1] + 0.5) * r
    z = data.lower[2] + (index[:, 0] + 0.5) * r
    return np.column_stack([x, y, z])


def free_points(data: MapData, n: int = POINTS) -> tuple[np.ndarray, np.ndarray]:
    """n free cell centres spread over the map, and each one's clearance (the distance from its centre to the
    nearest cell that is not free, or to the map's edge)."""
    from scipy import ndimage

    free = data.state == FREE
    if not free.any():
        return np.zeros((0, data.dims)), np.zeros(0)
    step = max(1, int(np.ceil((free.size / 4_000_000) ** (1.0 / free.ndim))))  # large maps: every step-th cell
    sub = free[tuple(slice(None, None, step) for _ in range(free.ndim))]
    padded = np.pad(sub, 1, constant_values=False)  # the map's edge bounds the clearance too
    clearance = ndimage.distance_transform_edt(padded)[tuple(slice(1, -1) for _ in range(sub.ndim))]
    clearance = clearance * step * data.resolution - 0.5 * data.resolution
    cand = np.argwhere(sub)
    cl = clearance[sub]
    # points a vehicle can start at: at least 4 cells (or half the largest clearance) from anything not free
    roomy = cl >= min(0.5 * float(cl.max()), 4.0 * data.resolution)
    cand, cl = cand[roomy], cl[roomy]
    picks = [int(np.argmax(cl))]
    gap = np.linalg.norm(cand - cand[picks[0]], axis=1)
    while len(picks) < min(n, len(cand)):
        k = int(np.argmax(gap))
        if gap[k] == 0:
            break
        picks.append(k)
        gap = np.minimum(gap, np.linalg.norm(cand - cand[k], axis=1))
    return cell_centres(data, cand[picks] * step), cl[picks]


def info(file: Path, resolution_map: float | None = None) -> dict[str, Any]:
    data = read_map(Path(file), resolution_map)
    counts = data.counts()
    cell = data.resolution ** data.dims
    points, clear = free_points(data)
    return {"file": str(file), "format": data.format, "dims": data.dims, "resolution": data.resolution,
            "cells": list(data.state.shape[::-1]) if data.dims == 2 else
            [data.state.shape[2], data.state.shape[1], data.state.shape[0]],
            "lower": data.bounds()[0].tolist(), "upper": data.bounds()[1].tolist(), "yaw": data.yaw,
            "counts": counts, "areas": {k: v * cell for k, v in counts.items()},
            "free_points": points.tolist(), "free_point_clearance": clear.tolist(), "notes": data.notes or []}


def format_info(d: dict[str, Any]) -> str:
    unit = "m^2" if d["dims"] == 2 else "m^3"
    axes = "xyz"[: d["dims"]]
    size = " x ".join(str(n) for n in d["cells"])
    bounds = ", ".join(f"{a} {lo:.6g} .. {hi:.6g}" for a, lo, hi in zip(axes, d["lower"], d["upper"], strict=True))
    lines = [f"{d['file']}: {FORMATS[d['format']]}, {size} cells of {d['resolution']:.6g} m",
             f"  bounds: {bounds}" + (f" (the box around the map, turned by its origin yaw {d['yaw']:.6g} rad)"
                                      if d.get("yaw") else "")]
    for k in ("free", "occupied", "unknown"):
        lines.append(f"  {k + ':':10s}{d['counts'][k]:>12,} cells  {d['areas'][k]:.6g} {unit}")
    if d["free_points"]:
        lines.append("  free points (clearance):")
        for p, c in zip(d["free_points"], d["free_point_clearance"], strict=True):
            lines.append(f"    [{', '.join(f'{v:.6g}' for v in p)}]  ({c:.3g} m)")
    else:
        lines.append("  no free cells")
    return "\n".join(lines)
