"""Plane geometry on lists of ``(x, y)`` vertices, computed as the reference engine does, and
the vectorised distances the score measures (convex hulls, point-polygon and box-box distances).

The centroid and area formulas follow the reference engine's float operations so that body
positions (and hence trajectories) match it to the last bit where possible.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

Point = tuple[float, float]
Polygon = list[Point]


def signed_area(vertices: Sequence[Sequence[float]]) -> float:
    r"""Signed area of a simple polygon (positive for clockwise winding, as in Virtual Tools)."""
    ox, oy = vertices[0][0], vertices[0][1]
    twice = 0.0
    n = len(vertices)
    for i in range(n):
        x1, y1 = vertices[i][0] - ox, vertices[i][1] - oy
        x2, y2 = vertices[(i - 1) % n][0] - ox, vertices[(i - 1) % n][1] - oy
        twice += x1 * y2 - x2 * y1
    return twice / 2.0


def area(vertices: Sequence[Sequence[float]]) -> float:
    """Unsigned area of a simple polygon."""
    return abs(signed_area(vertices))


def centroid(vertices: Sequence[Sequence[float]]) -> Point:
    r"""Area centroid of a simple polygon, with the reference engine's order of operations.

    Raises:
        ValueError: the polygon encloses no area (as these float operations see it), so it has
            no centroid.
    """
    tsum = 0.0
    sx = sy = 0.0
    n = len(vertices)
    for i in range(n):
        x1, y1 = float(vertices[i][0]), float(vertices[i][1])
        x2, y2 = float(vertices[(i + 1) % n][0]), float(vertices[(i + 1) % n][1])
        cross = x1 * y2 - y1 * x2
        tsum += cross
        sx += (x1 + x2) * cross
        sy += (y1 + y2) * cross
    if tsum == 0:
        raise ValueError("the points enclose no area, so they have no centroid")
    scale = 1 / (3 * tsum)
    cx, cy = sx * scale, sy * scale
    if not (math.isfinite(cx) and math.isfinite(cy)):
        raise ValueError("the points enclose too small an area for a finite centroid")
    return (cx, cy)


def is_convex(vertices: Sequence[Sequence[float]], tol: float = 1e-9) -> bool:
    """Whether the polygon is convex (either winding; collinear vertices allowed)."""
    n = len(vertices)
    if n < 3:
        return False
    sign = 0
    for i in range(n):
        ax, ay = vertices[i]
        bx, by = vertices[(i + 1) % n]
        cx, cy = vertices[(i + 2) % n]
        cross = (bx - ax) * (cy - by) - (by - ay) * (cx - bx)
        if abs(cross) <= tol:
            continue
        s = 1 if cross > 0 else -1
        if sign == 0:
            sign = s
        elif s != sign:
            return False
    return sign != 0


def bounds(points: Sequence[Sequence[float]]) -> tuple[float, float, float, float]:
    """Axis-aligned box ``(xmin, xmax, ymin, ymax)`` of a point list."""
    xs = [p[0] for p in points]
    ys = [p[1] for p in points]
    return (min(xs), max(xs), min(ys), max(ys))


def translate(vertices: Sequence[Sequence[float]], dx: float, dy: float) -> Polygon:
    """The polygon moved by ``(dx, dy)``."""
    return [(v[0] + dx, v[1] + dy) for v in vertices]


@dataclass(frozen=True)
class RigidParts:
    r"""Convex parts of one rigid body, in the frame the engine builds them in.

    Attributes:
        centre: the body position, the area-weighted centroid of the parts' centroids.
        areas: each part's signed area.
        locals: each part's vertices relative to its own centroid.
        offsets: each part's centroid relative to :attr:`centre`.
        parts: each part's vertices relative to :attr:`centre` (the body frame).
    """

    centre: Point
    areas: list[float]
    locals: list[Polygon]
    offsets: list[Point]
    parts: list[Polygon]

    def world_parts(self) -> list[Polygon]:
        r"""The parts back in world coordinates (body frame plus :attr:`centre`)."""
        gx, gy = self.centre
        return [[(x + gx, y + gy) for x, y in part] for part in self.parts]


def rigid_parts(polygons: Sequence[Sequence[Sequence[float]]]) -> RigidParts:
    r"""The body frame of convex ``polygons`` moving as one body, with the reference engine's
    float operations (each part recentred on its centroid, then offset to the body's).

    Parts are taken clockwise (the engine's positive area): a counter-clockwise part is
    reversed first, so that either winding gives the same positive mass.
    """
    polys = [[(float(x), float(y)) for x, y in p] for p in polygons]
    polys = [v if signed_area(v) >= 0 else v[::-1] for v in polys]
    cents = [centroid(v) for v in polys]
    locals_ = [[(x - c[0], y - c[1]) for x, y in v] for v, c in zip(polys, cents, strict=True)]
    areas = [signed_area(v) for v in locals_]
    total = sum(areas)
    gx = sum(c[0] * a for c, a in zip(cents, areas, strict=True)) / total
    gy = sum(c[1] * a for c, a in zip(cents, areas, strict=True)) / total
    offsets = [(c[0] - gx, c[1] - gy) for c in cents]
    parts = [[(x + ox, y + oy) for x, y in verts]
             for (ox, oy), verts in zip(offsets, locals_, strict=True)]
    return RigidParts((gx, gy), areas, locals_, offsets, parts)


def _is_left(start: Point, end: Point, test: Point) -> bool:
    cross = (end[0] - start[0]) * (test[1] - start[1]) - (end[1] - start[1]) * (test[0] - start[0])
    return cross > 0


def _end_cap(point: Point, towards: Point, r: float) -> tuple[Point, Point]:
    """The two corners of a wall's square end, ordered as the reference engine orders them."""
    ang = math.atan2(towards[1] - point[1], towards[0] - point[0])
    x, y = point
    if -3 * math.pi / 4 <= ang <= -math.pi / 4:  # pointing down
        return (x - r, y), (x + r, y)
    if math.pi / 4 <= ang <= 3 * math.pi / 4:  # pointing up
        return (x + r, y), (x - r, y)
    if -math.pi / 4 <= ang <= math.pi / 4:  # pointing right
        return (x, y - r), (x, y + r)
    return (x, y + r), (x, y - r)


def thick_polyline(points: Sequence[Sequence[float]], r: float) -> list[Polygon]:
    r"""Convex quadrilaterals covering a polyline drawn with half-width ``r``.

    This is the construction the reference engine uses for container walls: square ends, and
    mitred corners whose offsets are ``(±r, ±r)`` along the bisector's quadrant.

    Args:
        points: ``k`` vertices of the polyline, ``k >= 2``.
        r: half the wall thickness.

    Returns:
        ``k - 1`` quadrilaterals, one per segment.
    """
    pts = [(float(p[0]), float(p[1])) for p in points]
    prev1, prev2 = _end_cap(pts[0], pts[1], r)
    quads: list[Polygon] = []
    for i in range(1, len(pts) - 1):
        p, pm_, pp = pts[i], pts[i - 1], pts[i + 1]
        ang_m = math.atan2(pm_[1] - p[1], pm_[0] - p[0])
        ang_p = math.atan2(pp[1] - p[1], pp[0] - p[0])
        ang_i = (ang_m - ang_p) % (2 * math.pi)
        ang_n = (ang_p + ang_i / 2.0) % (2 * math.pi)
        ux, uy = math.cos(ang_n), math.sin(ang_n)
        dx = r if ux >= 0 else -r
        dy = r if uy >= 0 else -r
        next3 = (p[0] + dx, p[1] + dy)
        next4 = (p[0] - dx, p[1] - dy)
        if _is_left(prev2, next3, next4):
            next3, next4 = next4, next3
        quads.append([prev1, prev2, next3, next4])
        prev1, prev2 = next4, next3
    next3, next4 = _end_cap(pts[-1], pts[-2], r)
    quads.append([prev1, prev2, next3, next4])
    return quads


# ---- distances, vectorised with numpy ------------------------------------------------------
def convex_hull(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull of 2-d points (monotone chain), without repeated points."""
    pts = sorted({(float(x), float(y)) for x, y in np.asarray(points, dtype=float)})
    if len(pts) < 3:
        return np.array(pts, dtype=float).reshape(-1, 2)

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[tuple[float, float]] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list[tuple[float, float]] = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1], dtype=float)


def convex_polygon_distance(points: np.ndarray, hull: np.ndarray) -> np.ndarray:
    r"""Distances from points to a convex polygon (0 inside or on it), vectorised.

    Args:
        points: ``... x 2`` query points.
        hull: ``m x 2`` vertices of a convex polygon, counter-clockwise (:func:`convex_hull`).

    Returns:
        Distances, shaped as ``points`` without the last axis.
    """
    p = np.asarray(points, dtype=float)
    a = hull
    e = np.roll(hull, -1, axis=0) - a  # m edges
    w = p[..., None, :] - a  # ... x m x 2
    length2 = np.einsum("ij,ij->i", e, e)
    t = np.clip(np.einsum("...ij,ij->...i", w, e) / np.where(length2 > 0, length2, 1.0), 0, 1)
    nearest = np.linalg.norm(w - t[..., None] * e, axis=-1).min(axis=-1)
    cross = e[:, 0] * w[..., 1] - e[:, 1] * w[..., 0]
    inside = (cross >= 0).all(axis=-1)
    return np.where(inside, 0.0, nearest)


def box_distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distances between axis-aligned boxes ``(xmin, ymin, xmax, ymax)`` (0 if they meet)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    dx = np.maximum(0.0, np.maximum(a[..., 0] - b[..., 2], b[..., 0] - a[..., 2]))
    dy = np.maximum(0.0, np.maximum(a[..., 1] - b[..., 3], b[..., 1] - a[..., 3]))
    return np.hypot(dx, dy)
