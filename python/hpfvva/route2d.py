"""The shortened route of a 2-D world, exact in geometry (contract v3, "Missions and maps, round two"): the shortest
path in the harmonic path's homotopy class that keeps the world's margin of clearance from the obstacles as given.

The obstacles are taken as the scenario gives them (boxes, disks, the occupied cells of maps and images, turned
by a map's yaw), their union `cores` (shapely, GEOS). The free region F is the world box less the cores buffered
by the margin (the buffer's arcs as chords lying outside the true circles: every point of F is at least the
margin from every obstacle). Its constrained Delaunay triangulation (GEOS) has no vertex inside F, so a walk
through its triangles with no step straight back is the homotopy class of the path it follows (the triangles'
adjacency graph is a deformation retract of F). The route is then the taut string through that sleeve of
triangles: the funnel algorithm (Lee and Preparata; Hershberger and Snoeyink's shortest homotopic path), which
bends only at F's vertices.

The harmonic path itself keeps the margin in the grid's sense only (every point's nearest node is free: the
point is at least margin - h sqrt(2) / 2 from the obstacles), so it may dip into the buffer. Each dip is moved
onto the buffer's boundary, along the arc that, with the dip, encloses no obstacle (a winding number about a
point of each obstacle): the same homotopy class in the plane less the obstacles. Where no such arc exists the
path passes between two obstacles closer together than twice the margin, and no route of its class keeps the
margin: `geometric_route` says so (`why`), and the caller falls back to the grid's shortening (hpfvva.shorten).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

QUAD_SEGS = 16  # chords per quarter circle of the buffer
_CHORD = math.cos(math.pi / (4 * QUAD_SEGS))  # a chord's least distance from its circle's centre, over the radius


@dataclass
class Route:
    points: np.ndarray  # M x 2
    clearance: float | None  # the least distance from an obstacle as given (None: no geometry)
    exact: bool  # the geometric route (True) or the grid's shortening (False)
    why: str = ""  # why not exact


class Obstacles2D:
    """The obstacles of a 2-D world as polygons, with what every route of the world needs (its buffered free region
    and that region's triangulation), built once."""

    def __init__(self, cores: Any, lower: np.ndarray, upper: np.ndarray, margin: float):
        import shapely
        from shapely.geometry import box

        self.cores = cores
        self.margin = float(margin)
        self.lower, self.upper = np.asarray(lower, float)[:2], np.asarray(upper, float)[:2]
        scale = float(np.max(self.upper - self.lower))
        self.box = box(*self.lower, *self.upper)
        # F's buffer m1: every chord at least the margin from its centre; the dips' buffer m2 a little larger, its
        # boundary strictly inside F
        self.m1 = self.margin / _CHORD
        self.m2 = self.m1 / (_CHORD * _CHORD) + 1e-7 * scale
        pieces = list(getattr(cores, "geoms", [cores])) if not cores.is_empty else []
        self.parts = pieces  # each a connected obstacle
        self.reference = np.array([p.representative_point().coords[0] for p in pieces]).reshape(-1, 2)
        if cores.is_empty:
            self.b1 = self.b2 = shapely.Polygon()
        else:
            self.b1 = cores.buffer(self.m1, quad_segs=QUAD_SEGS) if self.m1 > 0 else cores
            self.b2 = cores.buffer(self.m2, quad_segs=QUAD_SEGS)
        self.free = self.box.difference(self.b1)
        self.components = list(getattr(self.b2, "geoms", [self.b2])) if not self.b2.is_empty else []
        self.tree = shapely.STRtree(self.components)
        shapely.prepare(self.b2)
        shapely.prepare(self.cores)
        self._mesh: dict[int, Any] = {}

    # ---- construction -------------------------------------------------------------------------------------
    @classmethod
    def from_world(cls, world: Any, margin: float) -> Obstacles2D | None:
        """The world's obstacles (a 2-D world's boxes, disks, maps and images), or None for a 3-D world."""
        import shapely

        if world is None or world.dims != 2:
            return None
        from .scenario.load import map_extent

        polys = []
        for ob in world.obstacles:
            if ob.shape == "box":
                polys.append(shapely.box(ob.min[0], ob.min[1], ob.max[0], ob.max[1]))
            elif ob.shape == "sphere":  # a disk: its polygon circumscribes the circle (every chord outside it)
                n = 4 * QUAD_SEGS
                t = (np.arange(n) + 0.5) * 2 * math.pi / n
                r = ob.radius / math.cos(math.pi / n)
                polys.append(shapely.Polygon(np.c_[ob.center[0] + r * np.cos(t), ob.center[1] + r * np.sin(t)]))
            elif ob.shape in ("map", "image"):
                lo, hi = map_extent(ob, world)
                occ = np.asarray(ob.occupied, bool)
                if occ.ndim != 2:
                    return None
                cells = cell_union(occ, lo[:2], hi[:2])
                yaw = ob.data.yaw if ob.shape == "map" else 0.0
                if yaw:
                    from shapely import affinity

                    cells = affinity.rotate(cells, yaw, origin=(lo[0], lo[1]), use_radians=True)
                polys.append(cells)
            else:
                return None
        cores = shapely.union_all(polys) if polys else shapely.Polygon()
        return cls(cores, np.asarray(world.lower, float), np.asarray(world.upper, float), margin)

    def clearance(self, route: np.ndarray) -> float:
        """The route's least distance from an obstacle as given (inf with none)."""
        from shapely.geometry import LineString, Point

        if self.cores.is_empty:
            return math.inf
        geom = LineString(route[:, :2]) if len(route) > 1 else Point(route[0, :2])
        return float(self.cores.distance(geom))

    # ---- the free region's triangulation ------------------------------------------------------------------
    def mesh(self, point: np.ndarray) -> Any:
        """The triangulation of F's connected part holding `point` (None when F does not hold it)."""
        from shapely.geometry import Point

        q = Point(point)
        for k, part in enumerate(getattr(self.free, "geoms", [self.free])):
            if part.covers(q):
                if k not in self._mesh:
                    self._mesh[k] = _Mesh(part)
                return self._mesh[k]
        return None


def cell_union(occ: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> Any:
    """The union of a grid's occupied cells (rows x cols, row 0 at y = hi[1]) spanning lo..hi: each row's runs of
    occupied cells as boxes, then GEOS's union."""
    import shapely

    rows, cols = occ.shape
    dx, dy = (hi[0] - lo[0]) / cols, (hi[1] - lo[1]) / rows
    pad = np.zeros((rows, cols + 2), np.int8)
    pad[:, 1:-1] = occ
    d = np.diff(pad, axis=1)
    r0, c0 = np.nonzero(d == 1)
    _, c1 = np.nonzero(d == -1)  # the same rows in the same order: every run ends in its own row
    if not len(r0):
        return shapely.Polygon()
    return shapely.union_all(shapely.box(lo[0] + c0 * dx, hi[1] - (r0 + 1) * dy, lo[0] + c1 * dx, hi[1] - r0 * dy))


class _Mesh:
    """A constrained Delaunay triangulation of one polygon (GEOS): vertices, triangles (counter-clockwise), and
    each triangle's neighbour across the edge opposite each of its corners (-1 on the boundary)."""

    def __init__(self, polygon: Any):
        import shapely

        tris = shapely.constrained_delaunay_triangles(polygon)
        coords = shapely.get_coordinates(shapely.get_exterior_ring(shapely.get_parts(tris)))
        corners = coords.reshape(-1, 4, 2)[:, :3]
        key = np.round(corners.reshape(-1, 2), 12)
        self.vertices, inverse = np.unique(key, axis=0, return_inverse=True)
        t = inverse.reshape(-1, 3)
        a, b, c = (self.vertices[t[:, i]] for i in range(3))
        cw = _cross(b - a, c - a) < 0
        t[cw] = t[cw][:, [0, 2, 1]]
        self.tri = t
        n = len(t)
        self.neighbour = np.full((n, 3), -1, np.int64)
        edges: dict[tuple[int, int], tuple[int, int]] = {}
        for i in range(n):
            for k in range(3):
                u, v = int(t[i, (k + 1) % 3]), int(t[i, (k + 2) % 3])
                e = (u, v) if u < v else (v, u)
                other = edges.pop(e, None)
                if other is None:
                    edges[e] = (i, k)
                else:
                    self.neighbour[i, k] = other[0]
                    self.neighbour[other[0], other[1]] = i
        self.corner = self.vertices[self.tri]  # n x 3 x 2

    def locate(self, p: np.ndarray) -> int:
        """A triangle holding p (-1: none)."""
        a, b, c = self.corner[:, 0], self.corner[:, 1], self.corner[:, 2]
        tol = -1e-12 * max(1.0, float(np.abs(p).max()))
        inside = (_cross(b - a, p - a) >= tol) & (_cross(c - b, p - b) >= tol) & (_cross(a - c, p - c) >= tol)
        hit = np.flatnonzero(inside)
        return int(hit[0]) if len(hit) else -1

    def walk(self, points: np.ndarray) -> list[int] | None:
        """The triangles the polyline passes through, in order, with every step straight back removed (the
        reduced walk: the polyline's homotopy class). None when the polyline leaves the polygon."""
        t = self.locate(points[0])
        if t < 0:
            return None
        stack = [t]
        for a, b in zip(points[:-1], points[1:], strict=True):
            came = -1
            for _ in range(4 * len(self.tri) + 8):
                if self._holds(t, b):
                    break
                nxt = self._exit(t, a, b, came)
                if nxt < 0:
                    return None
                came, t = t, nxt
                if len(stack) > 1 and stack[-2] == t:
                    stack.pop()
                else:
                    stack.append(t)
            else:
                return None
        return stack

    def _holds(self, t: int, p: np.ndarray) -> bool:
        a, b, c = self.corner[t]
        tol = -1e-12 * max(1.0, float(np.abs(p).max()))
        return bool(_cross(b - a, p - a) >= tol and _cross(c - b, p - b) >= tol and _cross(a - c, p - c) >= tol)

    def _exit(self, t: int, a: np.ndarray, b: np.ndarray, came: int) -> int:
        """The neighbour of t across the edge the segment ab leaves t through (-1: the polygon's boundary)."""
        for k in range(3):
            nb = int(self.neighbour[t, k])
            if came >= 0 and nb == came:
                continue
            u, v = self.corner[t, (k + 1) % 3], self.corner[t, (k + 2) % 3]
            if _cross(v - u, b - u) >= 0:  # b on the inner side of this edge: not the way out
                continue
            su, sv = _cross(b - a, u - a), _cross(b - a, v - a)
            if su <= 0 <= sv:  # u right of ab, v left: ab leaves through this edge
                return nb
        return -1  # rounding at a vertex, or the boundary: the caller falls back rather than guess

    def portals(self, sleeve: list[int]) -> list[tuple[np.ndarray, np.ndarray]]:
        """The shared edge of each consecutive pair of the sleeve's triangles, as (left, right) seen going on."""
        out = []
        for t, s in zip(sleeve[:-1], sleeve[1:], strict=True):
            k = int(np.flatnonzero(self.neighbour[t] == s)[0])
            u, v = self.corner[t, (k + 1) % 3], self.corner[t, (k + 2) % 3]
            # t counter-clockwise: going from t across edge (u, v) (u then v counter-clockwise), u is on the right
            out.append((v, u))
        return out


def _cross(u: np.ndarray, v: np.ndarray) -> Any:
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def funnel(start: np.ndarray, goal: np.ndarray, portals: list[tuple[np.ndarray, np.ndarray]]) -> np.ndarray:
    """The shortest path from start to goal through the portals (each (left, right)) in order: the funnel
    algorithm (the 'simple stupid funnel' form, Mononen 2010)."""
    gates = [*portals, (goal, goal)]
    path = [start]
    apex, left, right = start, start, start
    i_apex = i_left = i_right = -1
    i = 0
    while i < len(gates):
        lft, rgt = gates[i]
        # the right side: moves inward when the new right point is left of (or on) apex -> right
        if _cross(right - apex, rgt - apex) >= 0:
            if np.array_equal(apex, right) or _cross(left - apex, rgt - apex) < 0:
                right, i_right = rgt, i
            else:  # crosses the left side: the left point is a corner of the path
                path.append(left)
                apex, i_apex = left, i_left
                left = right = apex
                i_left = i_right = i_apex
                i = i_apex + 1
                continue
        if _cross(left - apex, lft - apex) <= 0:
            if np.array_equal(apex, left) or _cross(right - apex, lft - apex) > 0:
                left, i_left = lft, i
            else:
                path.append(right)
                apex, i_apex = right, i_right
                left = right = apex
                i_left = i_right = i_apex
                i = i_apex + 1
                continue
        i += 1
    if not np.array_equal(path[-1], goal):
        path.append(goal)
    return np.array(path)


def geometric_route(path: np.ndarray, obs: Obstacles2D) -> Route:
    """The shortest path in `path`'s homotopy class at least the margin from every obstacle (2-D points), or the
    reason there is none (Route.exact False, no points)."""
    from shapely.geometry import LineString

    pts = np.asarray(path, float)[:, :2]
    keep = np.concatenate([[True], np.any(np.abs(np.diff(pts, axis=0)) > 0, axis=1)])
    pts = pts[keep]
    none = np.zeros((0, 2))
    if len(pts) < 2:
        return Route(pts.copy(), obs.clearance(pts) if len(pts) else None, True)
    if not obs.cores.is_empty and obs.cores.intersection(LineString(pts)).length > 0:
        return Route(none, None, False, "the path itself enters an obstacle (a margin smaller than half a cell "
                     "diagonal lets it cut a corner)")
    start, goal = pts[0], pts[-1]
    mesh = obs.mesh(start)
    if mesh is None:
        return Route(none, None, False, "the start lies within the margin of an obstacle")
    if mesh is not obs.mesh(goal):
        return Route(none, None, False, "the goal lies within the margin of an obstacle, or apart from the start")
    lifted = _out_of_buffer(pts, obs)
    if isinstance(lifted, str):
        return Route(none, None, False, lifted)
    sleeve = mesh.walk(lifted)
    if sleeve is None:
        return Route(none, None, False, "the path leaves the region the margin leaves free")
    # an end on an edge or a vertex of the triangulation (a cell centre often is) lies in the next triangles too:
    # the sleeve starts at the last triangle that holds the start and ends at the first that holds the goal, so
    # that no portal passes through an end (the funnel's opening would reach 180 degrees, its sides' order lost)
    while len(sleeve) > 1 and mesh._holds(sleeve[1], start):
        sleeve.pop(0)
    while len(sleeve) > 1 and mesh._holds(sleeve[-2], goal):
        sleeve.pop()
    route = funnel(start, goal, mesh.portals(sleeve))
    clear = obs.clearance(route)
    if clear < obs.margin * (1 - 1e-9) - 1e-12:  # the construction guarantees it: a failure here is a defect
        return Route(none, None, False, f"the taut route came {clear:.6g} from an obstacle, within the margin "
                     f"{obs.margin:.6g}")
    return Route(route, clear, True)


def _out_of_buffer(pts: np.ndarray, obs: Obstacles2D) -> np.ndarray | str:
    """The path with each stretch that meets the margin's buffer (B2) replaced by the buffer's boundary between
    its ends, along the arc that with the stretch encloses no obstacle; a string says why there is none."""
    import shapely

    if obs.cores.is_empty:
        return pts
    segs = shapely.linestrings(np.stack([pts[:-1], pts[1:]], axis=1))
    bad = shapely.intersects(obs.b2, segs)
    if not bad.any():
        return pts
    out = [pts[: 1]]
    i, n = 0, len(bad)
    while i < n:
        if not bad[i]:
            out.append(pts[i + 1: i + 2])
            i += 1
            continue
        j = i
        while j < n and bad[j]:
            j += 1
        # the stretch pts[i] .. pts[j] (both outside B2: the start and the goal are outside it)
        stretch = pts[i: j + 1]
        if shapely.intersects(obs.b2, shapely.points(stretch[[0, -1]])).any():
            return "the path ends within the margin of an obstacle"
        line = shapely.LineString(stretch)
        touched = [obs.components[k] for k in obs.tree.query(line, predicate="intersects")]
        if len(touched) != 1:
            return "the path passes between obstacles closer together than twice the margin"
        arc = _arc(stretch, touched[0], obs)
        if arc is None:
            return "the path passes between obstacles closer together than twice the margin"
        out.append(arc)
        out.append(stretch[-1:])
        i = j
    return np.concatenate(out)


def _arc(stretch: np.ndarray, comp: Any, obs: Obstacles2D) -> np.ndarray | None:
    """The points of comp's boundary from the stretch's start to its end along the arc that, closed by the
    stretch, winds about no obstacle; None when neither arc does."""
    import shapely
    from shapely.ops import substring

    a, b = shapely.Point(stretch[0]), shapely.Point(stretch[-1])
    rings = [comp.exterior, *comp.interiors]
    ring = min(rings, key=lambda r: r.distance(a))
    if min(rings, key=lambda r: r.distance(b)) is not ring:
        return None
    line = shapely.LineString(ring.coords)
    total = line.length
    sa, sb = line.project(a), line.project(b)
    fwd = _piece(line, substring, sa, sb, total, forward=True)
    bwd = _piece(line, substring, sa, sb, total, forward=False)
    inside = obs.reference[shapely.contains_xy(comp, obs.reference[:, 0], obs.reference[:, 1])] \
        if len(obs.reference) else obs.reference
    best = None
    for arc in (fwd, bwd):
        loop = np.concatenate([stretch, arc[::-1]])
        if not len(inside) or not np.any(np.abs(_winding(loop, inside)) > 0.5):
            if best is None or _length(arc) < _length(best):
                best = arc
    return best


def _piece(line: Any, substring: Any, sa: float, sb: float, total: float, forward: bool) -> np.ndarray:
    """The ring's points from arc length sa to sb, going forward (increasing) or backward, across its seam."""
    def part(s0: float, s1: float) -> np.ndarray:
        if s1 - s0 <= 0:
            return np.array(line.interpolate(s0).coords)
        return np.array(substring(line, s0, s1).coords)

    if forward:
        return part(sa, sb) if sb >= sa else np.concatenate([part(sa, total), part(0.0, sb)])
    return (part(sb, sa) if sa >= sb else np.concatenate([part(sb, total), part(0.0, sa)]))[::-1]


def _length(p: np.ndarray) -> float:
    return float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)))


def _winding(loop: np.ndarray, q: np.ndarray) -> np.ndarray:
    """The winding number of the closed polyline `loop` about each point of q."""
    w = np.zeros(len(q))
    for lo in range(0, len(q), 256):
        d = loop[None, :, :] - q[lo: lo + 256, None, :]
        ang = np.arctan2(d[..., 1], d[..., 0])
        step = np.diff(np.concatenate([ang, ang[:, :1]], axis=1), axis=1)
        step = (step + math.pi) % (2 * math.pi) - math.pi
        w[lo: lo + 256] = step.sum(axis=1) / (2 * math.pi)
    return w


def shortened(path: np.ndarray, space: Any, obs: Obstacles2D | None, why: str = "") -> Route:
    """The shortened route of `path`: the geometric route where the world's obstacles are known as geometry and it
    exists (2-D), else the grid's shortening (hpfvva.shorten: every point's nearest node free), with the reason."""
    import shapely

    from .shorten import shorten

    if obs is not None:
        try:
            r = geometric_route(path, obs)
        except shapely.errors.GEOSException as exc:  # GEOS refusing a degenerate polygon: the grid's route, said so
            r = Route(np.zeros((0, 2)), None, False, f"GEOS could not triangulate the free region ({exc})")
        if r.exact:
            return r
        why = r.why
    pts = shorten(path, space)
    return Route(pts, obs.clearance(pts) if obs is not None else None, False, why or "a 3-D world")


def to_arrays(obs: Obstacles2D | None) -> dict[str, np.ndarray]:
    """What field.npz keeps of the obstacles for `hpfvva export --route shortened`: their polygons (WKB) and the
    margin."""
    if obs is None:
        return {}
    return {"obstacles_wkb": np.frombuffer(obs.cores.wkb, dtype=np.uint8), "margin": np.float64(obs.margin)}


def from_arrays(z: Any, lower: np.ndarray, upper: np.ndarray) -> Obstacles2D | None:
    """The obstacles to_arrays kept (None: a file written without them). ValueError when they are damaged."""
    import shapely

    if "obstacles_wkb" not in z or "margin" not in z:
        return None
    try:
        cores = shapely.from_wkb(np.asarray(z["obstacles_wkb"], np.uint8).tobytes())
        margin = float(z["margin"])
    except (shapely.errors.GEOSException, TypeError, ValueError) as exc:
        raise ValueError(f"field.npz: obstacles_wkb is not a polygon's WKB ({exc})") from None
    if cores is None or cores.geom_type not in ("Polygon", "MultiPolygon") or not cores.is_valid:
        raise ValueError("field.npz: obstacles_wkb is not a valid polygon")
    if not (math.isfinite(margin) and margin >= 0):
        raise ValueError(f"field.npz: margin must be a finite number >= 0, got {margin}")
    return Obstacles2D(cores, lower, upper, margin)
