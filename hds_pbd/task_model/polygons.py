"""Polygon tests of the task model: signed area, turns, simplicity, point in polygon.

Points are ``(x, y)`` pairs, m; an outline is a list of them, closed implicitly.
"""

from __future__ import annotations

from typing import Any

__all__ = ["GEOMETRY_EPS", "inside_or_on", "not_simple", "polygon_area", "turns"]

GEOMETRY_EPS = 1e-12
"""Relative tolerance of the polygon tests (times the squared size of the polygon)."""


def polygon_area(points: Any) -> float:
    """Signed area (m²): positive when ``points`` run counter-clockwise."""
    pts = [(float(x), float(y)) for x, y in points]
    n = len(pts)
    return 0.5 * sum(
        pts[i][0] * pts[(i + 1) % n][1] - pts[(i + 1) % n][0] * pts[i][1] for i in range(n)
    )


def scale2(pts: list[tuple[float, float]]) -> float:
    xs, ys = [p[0] for p in pts], [p[1] for p in pts]
    return max(max(xs) - min(xs), max(ys) - min(ys), 1e-300) ** 2


def turns(pts: tuple[tuple[float, float], ...] | list[tuple[float, float]]) -> list[int]:
    """+1 (left turn), -1 (right turn) or 0 (straight) at every vertex of an outline."""
    n, eps = len(pts), GEOMETRY_EPS * scale2(list(pts))
    out = []
    for i in range(n):
        (ax, ay), (bx, by), (cx, cy) = pts[i - 1], pts[i], pts[(i + 1) % n]
        cross = (bx - ax) * (cy - by) - (by - ay) * (cx - bx)
        out.append(1 if cross > eps else -1 if cross < -eps else 0)
    return out


def segments_touch(p, q, r, s, eps: float) -> bool:
    """Whether closed segments pq and rs share a point."""

    def orient(a, b, c) -> int:
        v = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
        return 1 if v > eps else -1 if v < -eps else 0

    def on(a, b, c) -> bool:  # c on segment ab, given collinear
        return (
            min(a[0], b[0]) - 1e-15 <= c[0] <= max(a[0], b[0]) + 1e-15
            and min(a[1], b[1]) - 1e-15 <= c[1] <= max(a[1], b[1]) + 1e-15
        )

    o1, o2, o3, o4 = orient(p, q, r), orient(p, q, s), orient(r, s, p), orient(r, s, q)
    if o1 != o2 and o3 != o4 and 0 not in (o1, o2, o3, o4):
        return True
    return (
        (o1 == 0 and on(p, q, r))
        or (o2 == 0 and on(p, q, s))
        or (o3 == 0 and on(r, s, p))
        or (o4 == 0 and on(r, s, q))
    )


def not_simple(pts: list[tuple[float, float]]) -> str | None:
    """Why an outline is not a simple polygon, or ``None``."""
    n, eps = len(pts), GEOMETRY_EPS * scale2(pts)
    for i in range(n):
        for j in range(i + 1, n):
            if pts[i] == pts[j]:
                return f"vertices {i + 1} and {j + 1} coincide"
    for i in range(n):
        for j in range(i + 1, n):
            if j == i + 1 or (i == 0 and j == n - 1):
                continue  # neighbours share a vertex
            if segments_touch(pts[i], pts[(i + 1) % n], pts[j], pts[(j + 1) % n], eps):
                return f"sides {i + 1} and {j + 1} cross or touch"
    return None


def inside_or_on(pt: tuple[float, float], poly: list[tuple[float, float]]) -> bool:
    n, eps = len(poly), GEOMETRY_EPS * scale2(poly)
    for i in range(n):
        if segments_touch(poly[i], poly[(i + 1) % n], pt, pt, eps):
            return True
    inside = False
    x, y = pt
    for i in range(n):
        (x0, y0), (x1, y1) = poly[i], poly[(i + 1) % n]
        if (y0 > y) != (y1 > y) and x < x0 + (y - y0) * (x1 - x0) / (y1 - y0):
            inside = not inside
    return inside
