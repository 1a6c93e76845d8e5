"""The true shortest path for a disc robot, by a visibility graph: the yardstick for the planners.

The obstacles grown by the disc's radius R (Minkowski sums of convex polygons or discs with a disc)
are convex with round corners. Each is approximated by a fine polygon that *circumscribes* it (its
edges are tangent to the round corners, its vertices slightly outside), so a path through those
vertices is never too short by more than the tiny circumscription error. Every visibility edge is
then checked exactly against the world's own geometry (its distance to each obstacle ≥ R, and
inside the arena shrunk by R), so the path found is valid; Dijkstra gives the shortest.

Pure numpy and heapq; meant for tests and benchmarks (a second or so on the cluttered world).
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

import numpy as np

from .geometry import Pose
from .world import Obstacle, World

__all__ = ["ReferencePath", "inflated_polygon", "segment_obstacle_distance", "shortest_path"]


_OUTSIDE = 1e-7  # [m] vertices are pushed this far beyond the circumscribed polygon
_TOL = 1e-12  # [m] distances are compared with this much in favour of the obstacle


@dataclass(frozen=True)
class ReferencePath:
    """Shortest path [m] (N×2, start to goal) and its length [m]; ``length`` is inf when none exists."""

    path: np.ndarray
    length: float
    vertices: int  # visibility-graph vertex count
    edges: int  # visibility-graph edge count

    @property
    def solved(self) -> bool:
        return math.isfinite(self.length)


def inflated_polygon(obstacle: Obstacle, radius: float, max_angle: float = 2 * math.pi / 128) -> np.ndarray:
    """Counter-clockwise vertices (M×2 [m]) of a polygon circumscribing ``obstacle`` grown by ``radius``.

    Each round corner (a circle: the whole disc) is covered by tangent segments spanning at most
    ``max_angle`` [rad]; vertices sit _OUTSIDE beyond the tangent intersections.
    """
    if obstacle.kind == "circle":
        n = max(8, math.ceil(2 * math.pi / max_angle))
        step = 2 * math.pi / n
        angles = (np.arange(n) + 0.5) * step
        r = (obstacle.radius + radius) / math.cos(step / 2) + _OUTSIDE
        return np.column_stack([obstacle.center[0] + r * np.cos(angles), obstacle.center[1] + r * np.sin(angles)])
    v = np.asarray(obstacle.vertices, dtype=float)
    n = len(v)
    edges = np.roll(v, -1, axis=0) - v
    normal_angle = np.arctan2(-edges[:, 0], edges[:, 1])  # outward normal of edge i (CCW polygon)
    points = []
    for i in range(n):
        a0 = normal_angle[i - 1]  # incoming edge's normal
        a1 = normal_angle[i]
        turn = (a1 - a0) % (2 * math.pi)
        k = max(1, math.ceil(turn / max_angle))
        step = turn / k
        r = radius / math.cos(step / 2) + _OUTSIDE
        for j in range(k):
            a = a0 + (j + 0.5) * step
            points.append((v[i, 0] + r * math.cos(a), v[i, 1] + r * math.sin(a)))
    return np.array(points)


def _point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distances from points p to segments a–b, all broadcast arrays (...×2)."""
    ab = b - a
    denom = np.einsum("...i,...i->...", ab, ab)
    t = np.einsum("...i,...i->...", p - a, ab) / np.where(denom > 0, denom, 1.0)
    t = np.clip(t, 0.0, 1.0)
    d = p - (a + t[..., None] * ab)
    return np.hypot(d[..., 0], d[..., 1])


def _cross(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return (a[..., 0] - o[..., 0]) * (b[..., 1] - o[..., 1]) - (a[..., 1] - o[..., 1]) * (b[..., 0] - o[..., 0])


def segment_obstacle_distance(a: np.ndarray, b: np.ndarray, obstacle: Obstacle) -> np.ndarray:
    """Distance [m] from each of E segments a[i]–b[i] (E×2 each) to the obstacle (0 when they meet)."""
    if obstacle.kind == "circle":
        c = np.asarray(obstacle.center, dtype=float)
        return np.maximum(_point_segment_distance(c[None, :], a, b) - obstacle.radius, 0.0)
    v = np.asarray(obstacle.vertices, dtype=float)
    p0, p1 = v[None, :, :], np.roll(v, -1, axis=0)[None, :, :]
    a3, b3 = a[:, None, :], b[:, None, :]
    d = np.minimum.reduce([
        _point_segment_distance(a3, p0, p1),
        _point_segment_distance(b3, p0, p1),
        _point_segment_distance(p0, a3, b3),
        _point_segment_distance(p1, a3, b3),
    ]).min(axis=1)
    # proper crossings, and segments inside the polygon
    d1, d2 = _cross(a3, b3, p0), _cross(a3, b3, p1)
    d3, d4 = _cross(p0, p1, a3), _cross(p0, p1, b3)
    crossing = (((d1 > 0) & (d2 < 0)) | ((d1 < 0) & (d2 > 0))) & (((d3 > 0) & (d4 < 0)) | ((d3 < 0) & (d4 > 0)))
    inside = (_cross(p0, p1, a3) >= 0).all(axis=1)
    return np.where(crossing.any(axis=1) | inside, 0.0, d)


def _edges_clear(world: World, a: np.ndarray, b: np.ndarray, radius: float, include_movable: bool) -> np.ndarray:
    """True for each segment a[i]–b[i] whose every point is ≥ radius from every obstacle and wall."""
    xmin, ymin, xmax, ymax = world.bounds
    ok = np.ones(len(a), dtype=bool)
    for p in (a, b):  # the free box is convex: both ends inside → the whole segment inside
        ok &= (p[:, 0] - xmin >= radius) & (xmax - p[:, 0] >= radius)
        ok &= (p[:, 1] - ymin >= radius) & (ymax - p[:, 1] >= radius)
    for obstacle in world.obstacles:
        if obstacle.movable and not include_movable:
            continue
        idx = np.nonzero(ok)[0]
        if len(idx) == 0:
            break
        ox0, oy0, ox1, oy1 = obstacle.extent()
        lo = np.minimum(a[idx], b[idx])
        hi = np.maximum(a[idx], b[idx])
        near = (lo[:, 0] < ox1 + radius) & (hi[:, 0] > ox0 - radius)
        near &= (lo[:, 1] < oy1 + radius) & (hi[:, 1] > oy0 - radius)
        idx = idx[near]
        for chunk in np.array_split(idx, max(1, len(idx) // 20000 + 1)):
            if len(chunk):
                ok[chunk] &= segment_obstacle_distance(a[chunk], b[chunk], obstacle) >= radius + _TOL
    return ok


def shortest_path(world: World, radius: float, start: Pose | tuple[float, float] | None = None,
                  goal: Pose | tuple[float, float] | None = None, include_movable: bool = True,
                  max_angle: float = 2 * math.pi / 128) -> ReferencePath:
    """Shortest collision-free path [m] for a disc of ``radius`` [m] from ``start`` to ``goal``.

    Start and goal default to the world's; each must itself be clear. ``max_angle`` [rad] sets how
    finely the round corners are approximated (2π/128 → length within about 0.03 % of the truth).
    """
    s = np.array((world.start if start is None else start)[:2], dtype=float)
    g = np.array((world.goal if goal is None else goal)[:2], dtype=float)
    polygons = [inflated_polygon(o, radius, max_angle) for o in world.obstacles if include_movable or not o.movable]
    # vertices with their polygon neighbours (for the tangency filter)
    pts, prev, nxt = [s, g], [s, g], [s, g]
    for poly in polygons:
        pts.extend(poly)
        prev.extend(np.roll(poly, 1, axis=0))
        nxt.extend(np.roll(poly, -1, axis=0))
    pts_a, prev_a, next_a = np.array(pts), np.array(prev), np.array(nxt)
    keep = world.clearance(pts_a, include_movable=include_movable) >= radius + _TOL
    keep[:2] = True
    pts_a, prev_a, next_a = pts_a[keep], prev_a[keep], next_a[keep]
    n = len(pts_a)
    i, j = np.triu_indices(n, k=1)
    # tangency: at a polygon vertex, both its neighbours must lie on one side of the edge's line
    tangent = np.ones(len(i), dtype=bool)
    for u, w in ((i, j), (j, i)):
        on_poly = u >= 2
        c1 = _cross(pts_a[u], pts_a[w], prev_a[u])
        c2 = _cross(pts_a[u], pts_a[w], next_a[u])
        tangent &= ~on_poly | (c1 * c2 >= -1e-15)
    i, j = i[tangent], j[tangent]
    clear = _edges_clear(world, pts_a[i], pts_a[j], radius, include_movable)
    i, j = i[clear], j[clear]
    lengths = np.hypot(*(pts_a[j] - pts_a[i]).T)
    adjacency: list[list[tuple[float, int]]] = [[] for _ in range(n)]
    for u, w, d in zip(i.tolist(), j.tolist(), lengths.tolist()):
        adjacency[u].append((d, w))
        adjacency[w].append((d, u))
    dist = [math.inf] * n
    parent = [-1] * n
    dist[0] = 0.0
    queue = [(0.0, 0)]
    while queue:
        d, u = heapq.heappop(queue)
        if d > dist[u]:
            continue
        if u == 1:
            break
        for w_len, w in adjacency[u]:
            nd = d + w_len
            if nd < dist[w]:
                dist[w] = nd
                parent[w] = u
                heapq.heappush(queue, (nd, w))
    if not math.isfinite(dist[1]):
        return ReferencePath(np.zeros((0, 2)), math.inf, n, len(i))
    order = [1]
    while order[-1] != 0:
        order.append(parent[order[-1]])
    return ReferencePath(pts_a[order[::-1]], dist[1], n, len(i))
