"""Straight lines with detours: waypoints that keep a robot clear of round obstacles."""

from __future__ import annotations

import math

XY = tuple[float, float]
MAX_DETOURS = 16


def _closest(a: XY, b: XY, c: XY) -> tuple[float, XY]:
    """Parameter along a->b and the point of the segment closest to c."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    length2 = dx * dx + dy * dy or 1e-12
    t = max(0.0, min(1.0, ((c[0] - a[0]) * dx + (c[1] - a[1]) * dy) / length2))
    return t, (a[0] + t * dx, a[1] + t * dy)


def _first_hit(a: XY, b: XY, obstacles: list[XY], clearance: float) -> XY | None:
    """The first obstacle along a->b closer than `clearance` (ignoring ones a or b already touch)."""
    hits = []
    for c in obstacles:
        if min(math.dist(a, c), math.dist(b, c)) < clearance:
            continue
        t, p = _closest(a, b, c)
        if math.dist(p, c) < clearance:
            hits.append((t, c))
    return min(hits)[1] if hits else None


def _detour(a: XY, b: XY, c: XY, clearance: float) -> XY:
    """A waypoint beside obstacle c, on the side of a->b that passes it."""
    _, p = _closest(a, b, c)
    nx, ny = p[0] - c[0], p[1] - c[1]
    norm = math.hypot(nx, ny)
    if norm < 1e-6:  # heading straight at it: go round on the left
        dx, dy = b[0] - a[0], b[1] - a[1]
        nx, ny, norm = -dy, dx, math.hypot(dx, dy) or 1.0
    scale = 1.3 * clearance / norm
    return c[0] + nx * scale, c[1] + ny * scale


def plan_path(a: XY, b: XY, obstacles: list[XY], clearance: float) -> list[XY]:
    """Waypoints after `a` ending at `b`, each leg clear of the obstacles where a detour helps."""
    path = [a, b]
    for _ in range(MAX_DETOURS):
        for i in range(len(path) - 1):
            c = _first_hit(path[i], path[i + 1], obstacles, clearance)
            if c is not None:
                path.insert(i + 1, _detour(path[i], path[i + 1], c, clearance))
                break
        else:
            break
    return path[1:]
