"""The grid's shortened route (contract v3, "Missions and maps, round two"): the path shortened within its homotopy
class through points whose nearest grid node is free. It is the route in 3-D, and in 2-D where the geometric route
(hpfvva.route2d: the shortest path of the class at the margin from the obstacles as given) does not exist.

The harmonic path bows through open space, far from every obstacle; a mission wants the taut string through the
same corridors. The route starts as the path and is only ever deformed continuously through free space, so it
stays in the path's homotopy class: a vertex is removed, or moved toward the chord of its neighbours, only when
the whole region it sweeps (the triangles between the old and the new polyline) is free. Free means what the
export's segment check means: every point's nearest grid node is a free node (the planner marks a node an
obstacle within its margin of an obstacle as given), so a free point keeps the world's margin. Regions are
checked as segments exactly (export.segment_blocked) and, inside, by the obstacle nodes they hold. The passes
(vertex removal, vertex moves with halving steps, subdivision of the longest segments so that the string can wrap
a corner) repeat until the length changes by less than 1e-6 relative.
"""

from __future__ import annotations

import math

import numpy as np


class FreeSpace:
    """The planner grid's free nodes, asked of points, segments and triangles."""

    def __init__(self, obstacle: np.ndarray, lower: np.ndarray, spacing: float, dims: int):
        self.dims = dims
        self.blocked = np.asarray(obstacle, dtype=bool).reshape(np.asarray(obstacle).shape[:dims])
        self.lower = np.asarray(lower, dtype=float)[:dims]
        self.h = float(spacing)
        self.shape = np.array(self.blocked.shape)
        self.grid = {"obstacle": self.blocked, "lower": self.lower, "spacing": self.h}

    def points_free(self, pts: np.ndarray) -> np.ndarray:
        """Per point: its nearest grid node is free (points outside the grid are not free)."""
        idx = np.floor((pts[:, : self.dims] - self.lower) / self.h + 0.5).astype(np.int64)
        inside = np.all((idx >= 0) & (idx < self.shape), axis=1)
        out = np.zeros(len(pts), dtype=bool)
        if inside.any():
            i = idx[inside]
            out[inside] = ~self.blocked[tuple(i.T)]
        return out

    def segment_free(self, a: np.ndarray, b: np.ndarray) -> bool:
        """Every point of ab has a free nearest node: a quick refusal by samples at a quarter of the grid spacing,
        then export.segment_blocked's exact walk through the cells the segment crosses."""
        from .export import segment_blocked

        n = max(2, int(math.ceil(np.linalg.norm(b - a) / (0.25 * self.h))) + 1)
        t = np.linspace(0.0, 1.0, n)[:, None]
        if not self.points_free(a + t * (b - a)).all():
            return False
        return segment_blocked(self.grid, self.dims, a, b) is None

    def triangle_free(self, a: np.ndarray, b: np.ndarray, c: np.ndarray, edges: bool = True) -> bool:
        """The triangle abc meets no obstacle node's cell: its edges are free (segment_free; edges=False: the
        caller has checked them) and no obstacle node lies inside it (2-D; a cell met by the triangle but not by
        its edges lies wholly inside it, its node too). 3-D: no obstacle node within half a cell diagonal of the
        triangle's plane projects into it (a cell pierced by the triangle's interior has such a node)."""
        if edges and not (self.segment_free(a, b) and self.segment_free(b, c) and self.segment_free(a, c)):
            return False
        corners = np.array([a, b, c])
        lo = np.maximum(np.floor((corners.min(axis=0) - self.lower) / self.h).astype(int), 0)
        hi = np.minimum(np.ceil((corners.max(axis=0) - self.lower) / self.h).astype(int), self.shape - 1)
        if np.any(hi < lo):
            return True
        sub = self.blocked[tuple(slice(int(l_), int(h_) + 1) for l_, h_ in zip(lo, hi, strict=True))]
        idx = np.argwhere(sub)
        if not len(idx):
            return True
        q = self.lower + (idx + lo) * self.h
        e1, e2 = b - a, c - a
        if self.dims == 2:
            det = e1[0] * e2[1] - e1[1] * e2[0]
            if abs(det) <= 1e-12 * self.h * self.h:
                return True  # degenerate: the edges are the triangle
            d = q - a
            u = (d[:, 0] * e2[1] - d[:, 1] * e2[0]) / det
            v = (e1[0] * d[:, 1] - e1[1] * d[:, 0]) / det
            return not bool(np.any((u >= 0) & (v >= 0) & (u + v <= 1)))
        n = np.cross(e1, e2)
        nn = float(np.linalg.norm(n))
        if nn <= 1e-12 * self.h * self.h:
            return True
        n /= nn
        d = q - a
        near = np.abs(d @ n) <= 0.5 * math.sqrt(3.0) * self.h
        if not near.any():
            return True
        d = d[near] - np.outer(d[near] @ n, n)
        g11, g12, g22 = e1 @ e1, e1 @ e2, e2 @ e2
        den = nn * nn  # = g11 g22 - g12^2 (Lagrange's identity), without its cancellation: that difference can
        # round to 0 for a thin triangle whose cross product does not (seen on a 257^3 city: NaN barycentrics)
        r1, r2 = d @ e1, d @ e2
        u = (g22 * r1 - g12 * r2) / den
        v = (g11 * r2 - g12 * r1) / den
        return not bool(np.any((u >= 0) & (v >= 0) & (u + v <= 1)))


def length(route: np.ndarray) -> float:
    return float(np.sum(np.linalg.norm(np.diff(route, axis=0), axis=1)))


def shorten(path: np.ndarray, space: FreeSpace, max_rounds: int = 200) -> np.ndarray:
    """The shortened route of `path` (N x dims, its start and end kept), deformed within `space`'s free points.
    A path whose own points are not all free is returned as it is (it cannot be deformed within free space)."""
    pts = np.asarray(path, dtype=float)[:, : space.dims]
    keep = np.concatenate([[True], np.any(np.abs(np.diff(pts, axis=0)) > 0, axis=1)])
    pts = pts[keep]
    if len(pts) < 3 or not space.points_free(pts).all():
        return pts.copy()
    # Ramer-Douglas-Peucker at a quarter cell first (a free point has no obstacle node within half a cell, so the
    # thin region between the path and its simplification holds none: the same homotopy class)
    from .export import _rdp

    route = [pts[i] for i in _rdp(pts, 0.25 * space.h)]
    best = length(np.array(route))
    route = _remove(route, space)
    for _ in range(max_rounds):
        route = _remove(_move(_subdivide(route, space.h), space), space)
        now = length(np.array(route))
        if best - now <= 1e-6 * best:
            break
        best = now
    return np.array(route)


def _remove(route: list[np.ndarray], space: FreeSpace) -> list[np.ndarray]:
    """Drop each interior vertex whose neighbours' chord, and the triangle it cuts off, are free."""
    out = [route[0]]
    i = 1
    while i < len(route) - 1:
        a, b, c = out[-1], route[i], route[i + 1]
        if space.segment_free(a, c) and space.triangle_free(a, b, c, edges=False):
            i += 1  # b dropped: the string goes a -> c
            continue
        out.append(b)
        i += 1
    out.append(route[-1])
    return out


def _move(route: list[np.ndarray], space: FreeSpace) -> list[np.ndarray]:
    """Move each interior vertex toward the foot of the chord of its neighbours, by the largest of 1, 1/2, 1/4,
    ... 1/64 of the way whose swept triangles and new segments are free."""
    route = list(route)
    for i in range(1, len(route) - 1):
        a, b, c = route[i - 1], route[i], route[i + 1]
        ac = c - a
        L2 = float(ac @ ac)
        t = float(np.clip((b - a) @ ac / L2, 0.0, 1.0)) if L2 > 0 else 0.0
        target = a + t * ac
        step = 1.0
        while step >= 1.0 / 64:
            q = b + step * (target - b)
            if (space.segment_free(a, q) and space.segment_free(q, c) and space.segment_free(b, q)
                    and space.triangle_free(a, b, q, edges=False) and space.triangle_free(b, q, c, edges=False)):
                route[i] = q
                break
            step *= 0.5
    return route


def _subdivide(route: list[np.ndarray], h: float) -> list[np.ndarray]:
    """Split every segment longer than 4 grid spacings at its midpoint (a vertex there may then move onto a
    corner)."""
    out = [route[0]]
    for a, b in zip(route[:-1], route[1:], strict=True):
        if np.linalg.norm(b - a) > 4 * h:
            out.append(0.5 * (a + b))
        out.append(b)
    return out
