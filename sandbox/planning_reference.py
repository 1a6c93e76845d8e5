"""The true shortest path for a disc robot, by a visibility graph: the yardstick for the planners.

The obstacles grown by the disc's radius R (Minkowski sums of convex polygons or discs with a disc)
are convex with round corners. Each is approximated by a fine polygon that *circumscribes* it (its
edges are tangent to the round corners, its vertices slightly outside), so a path through those
vertices is never too short by more than the tiny circumscription error. Every visibility edge is
then checked exactly against the world's own geometry (its distance to each obstacle ≥ R, and
inside the arena shrunk by R), so the path found is valid; Dijkstra gives the shortest.

Only bitangent edges are built (see :func:`shortest_path`), and they are tested on a uniform grid
of obstacles: pure numpy and heapq, 0.1 s on the cluttered world, under a second on a 10 m world of
100 discs, about half a minute on a 50 m world of 2,500. :func:`shortest_path_all_pairs` is the
brute force (every vertex pair) that the tests hold it to.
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
    """True for each segment a[i]–b[i] whose every point is ≥ radius from every obstacle and wall.

    Broad phase on a uniform grid: each obstacle is listed in the squares its box, grown by
    ``radius`` and half a square, overlaps; each segment is sampled at most a square apart and
    meets only the obstacles listed in its samples' squares (a point of the segment inside a
    grown obstacle lies within half a square of a sample). The narrow phase is exact."""
    xmin, ymin, xmax, ymax = world.bounds
    ok = np.ones(len(a), dtype=bool)
    for p in (a, b):  # the free box is convex: both ends inside → the whole segment inside
        ok &= (p[:, 0] - xmin >= radius) & (xmax - p[:, 0] >= radius)
        ok &= (p[:, 1] - ymin >= radius) & (ymax - p[:, 1] >= radius)
    obstacles = [o for o in world.obstacles if include_movable or not o.movable]
    todo = np.nonzero(ok)[0]
    if not obstacles or not len(todo):
        return ok
    extents = np.array([o.extent() for o in obstacles], dtype=float)
    width, height = xmax - xmin, ymax - ymin
    cell = max(radius, 0.35 * math.sqrt(width * height / len(obstacles)), max(width, height) / 1024)
    nx, ny = math.ceil(width / cell) + 1, math.ceil(height / cell) + 1
    grow = radius + 0.5 * cell
    lo_i = np.clip(np.floor((extents[:, 0] - grow - xmin) / cell), 0, nx - 1).astype(np.int64)
    hi_i = np.clip(np.floor((extents[:, 2] + grow - xmin) / cell), 0, nx - 1).astype(np.int64)
    lo_j = np.clip(np.floor((extents[:, 1] - grow - ymin) / cell), 0, ny - 1).astype(np.int64)
    hi_j = np.clip(np.floor((extents[:, 3] + grow - ymin) / cell), 0, ny - 1).astype(np.int64)
    span_i, span_j = hi_i - lo_i + 1, hi_j - lo_j + 1
    count = span_i * span_j
    owner = np.repeat(np.arange(len(obstacles)), count)
    local = np.arange(int(count.sum())) - np.repeat(np.cumsum(count) - count, count)
    cells = (lo_j[owner] + local // span_i[owner]) * nx + lo_i[owner] + local % span_i[owner]
    order = np.argsort(cells, kind="stable")
    cell_sorted, owner_sorted = cells[order], owner[order]
    starts = np.searchsorted(cell_sorted, np.arange(nx * ny + 1))
    # samples along each segment, at most a square apart, a window of them at a time: most long
    # segments are blocked near their start, and a blocked segment is not sampled further
    aa, bb = a[todo], b[todo]
    n = np.ceil(np.hypot(*(bb - aa).T) / cell).astype(np.int64) + 1
    blocked = np.zeros(len(todo), dtype=bool)
    is_circle = np.array([o.kind == "circle" for o in obstacles])
    centres = np.array([o.center for o in obstacles], dtype=float)
    radii = np.array([o.radius for o in obstacles], dtype=float)
    window = 8
    for w0 in range(0, int(n.max()), window):
        active = np.nonzero(~blocked & (n > w0))[0]
        if not len(active):
            break
        m = np.minimum(n[active] - w0, window)
        seg = np.repeat(active, m)
        k = w0 + np.arange(int(m.sum())) - np.repeat(np.cumsum(m) - m, m)
        frac = k / np.maximum(n[seg] - 1, 1)
        sx = aa[seg, 0] + frac * (bb[seg, 0] - aa[seg, 0])
        sy = aa[seg, 1] + frac * (bb[seg, 1] - aa[seg, 1])
        sc = (np.clip(np.floor((sy - ymin) / cell), 0, ny - 1).astype(np.int64) * nx
              + np.clip(np.floor((sx - xmin) / cell), 0, nx - 1).astype(np.int64))
        hits = starts[sc + 1] - starts[sc]
        pair_seg = np.repeat(seg, hits)
        first = np.repeat(starts[sc], hits)
        offs = np.arange(int(hits.sum())) - np.repeat(np.cumsum(hits) - hits, hits)
        pair_obs = owner_sorted[first + offs]  # a pair may repeat: it is then tested twice
        circ = is_circle[pair_obs]
        s, o = pair_seg[circ], pair_obs[circ]
        if len(s):
            d = np.maximum(_point_segment_distance(centres[o], aa[s], bb[s]) - radii[o], 0.0)
            blocked[s[d < radius + _TOL]] = True
        ps, po = pair_seg[~circ], pair_obs[~circ]
        for q in np.unique(po).tolist():
            s = np.unique(ps[po == q])
            s = s[~blocked[s]]
            for chunk in np.array_split(s, max(1, len(s) // 20000 + 1)):
                if len(chunk):
                    blocked[chunk[segment_obstacle_distance(aa[chunk], bb[chunk], obstacles[q]) < radius + _TOL]] = True
    ok[todo[blocked]] = False
    return ok


@dataclass(frozen=True)
class _Graph:
    """The vertices of the visibility graph: the start (0), the goal (1) and the kept vertices of
    the circumscribing polygons, with each vertex's polygon neighbours (for the tangency test)."""

    points: np.ndarray  # n×2 [m]
    prev: np.ndarray  # n×2 [m] the polygon's previous vertex (the point itself for start and goal)
    next: np.ndarray  # n×2 [m]
    polygons: list[np.ndarray]  # the circumscribing polygons, CCW
    index: list[np.ndarray]  # per polygon: each vertex's graph index, −1 where it was dropped


def _vertices(world: World, radius: float, start, goal, include_movable: bool, max_angle: float) -> _Graph:
    s = np.array((world.start if start is None else start)[:2], dtype=float)
    g = np.array((world.goal if goal is None else goal)[:2], dtype=float)
    polygons = [inflated_polygon(o, radius, max_angle) for o in world.obstacles if include_movable or not o.movable]
    pts = np.vstack([s, g] + polygons) if polygons else np.array([s, g])
    prev = np.vstack([s, g] + [np.roll(p, 1, axis=0) for p in polygons]) if polygons else pts.copy()
    nxt = np.vstack([s, g] + [np.roll(p, -1, axis=0) for p in polygons]) if polygons else pts.copy()
    keep = np.ones(len(pts), dtype=bool)
    keep[2:] = _vertices_clear(world, polygons, radius, include_movable)
    new_index = np.cumsum(keep) - 1
    index, offset = [], 2
    for poly in polygons:
        k = keep[offset:offset + len(poly)]
        index.append(np.where(k, new_index[offset:offset + len(poly)], -1))
        offset += len(poly)
    return _Graph(pts[keep], prev[keep], nxt[keep], polygons, index)


def _vertices_clear(world: World, polygons: list[np.ndarray], radius: float, include_movable: bool) -> np.ndarray:
    """For every vertex of the polygons (in order): ``World.clearance`` ≥ radius (+ the tolerance),
    evaluated only for the obstacles whose box comes within ``radius`` of the polygon's box."""
    if not polygons:
        return np.zeros(0, dtype=bool)
    points = np.vstack(polygons)
    xmin, ymin, xmax, ymax = world.bounds
    need = radius + _TOL
    ok = ((points[:, 0] - xmin >= need) & (xmax - points[:, 0] >= need)
          & (points[:, 1] - ymin >= need) & (ymax - points[:, 1] >= need))
    obstacles = [o for o in world.obstacles if include_movable or not o.movable]
    extents = np.array([o.extent() for o in obstacles], dtype=float).reshape(-1, 4)
    boxes = np.array([(p[:, 0].min(), p[:, 1].min(), p[:, 0].max(), p[:, 1].max()) for p in polygons])
    sizes = np.array([len(p) for p in polygons])
    offsets = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    rows = max(1, 4_000_000 // max(1, len(obstacles)))
    for r0 in range(0, len(polygons), rows):
        box = boxes[r0:r0 + rows]
        gx = np.maximum(np.maximum(extents[None, :, 0] - box[:, None, 2], box[:, None, 0] - extents[None, :, 2]), 0.0)
        gy = np.maximum(np.maximum(extents[None, :, 1] - box[:, None, 3], box[:, None, 1] - extents[None, :, 3]), 0.0)
        for k, q in zip(*np.nonzero(np.hypot(gx, gy) < need)):
            span = slice(offsets[r0 + k], offsets[r0 + k] + sizes[r0 + k])
            ok[span] &= obstacles[q].signed_distance(points[span]) >= need
    return ok


def _tangent_at_both_ends(graph: _Graph, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """The tangency filter: at a polygon vertex both its neighbours lie on one side of the edge's line."""
    pts = graph.points
    tangent = np.ones(len(i), dtype=bool)
    for u, w in ((i, j), (j, i)):
        on_poly = u >= 2
        c1 = _cross(pts[u], pts[w], graph.prev[u])
        c2 = _cross(pts[u], pts[w], graph.next[u])
        tangent &= ~on_poly | (c1 * c2 >= -1e-15)
    return tangent


def _dijkstra(n: int, i: np.ndarray, j: np.ndarray, lengths: np.ndarray) -> tuple[list[float], list[int]]:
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
    return dist, parent


def _answer(graph: _Graph, i: np.ndarray, j: np.ndarray, world: World, radius: float,
            include_movable: bool) -> ReferencePath:
    """Check the candidate edges exactly, then Dijkstra from the start (0) to the goal (1)."""
    pts = graph.points
    clear = _edges_clear(world, pts[i], pts[j], radius, include_movable)
    i, j = i[clear], j[clear]
    lengths = np.hypot(*(pts[j] - pts[i]).T)
    dist, parent = _dijkstra(len(pts), i, j, lengths)
    if not math.isfinite(dist[1]):
        return ReferencePath(np.zeros((0, 2)), math.inf, len(pts), len(i))
    order = [1]
    while order[-1] != 0:
        order.append(parent[order[-1]])
    return ReferencePath(pts[order[::-1]], dist[1], len(pts), len(i))


def shortest_path_all_pairs(world: World, radius: float, start: Pose | tuple[float, float] | None = None,
                            goal: Pose | tuple[float, float] | None = None, include_movable: bool = True,
                            max_angle: float = 2 * math.pi / 128) -> ReferencePath:
    """:func:`shortest_path` by brute force: every pair of vertices through the tangency filter.
    Quadratic in the vertices (minutes past a few dozen obstacles): the check on the fast one."""
    graph = _vertices(world, radius, start, goal, include_movable, max_angle)
    i, j = np.triu_indices(len(graph.points), k=1)
    tangent = _tangent_at_both_ends(graph, i, j)
    return _answer(graph, i[tangent], j[tangent], world, radius, include_movable)


# --- the bitangent graph ----------------------------------------------------------------------------


class _Supports:
    """Support vertices of many convex CCW polygons at once: for polygon k and a direction θ [rad],
    the vertex whose normal cone holds θ (the one farthest along θ)."""

    def __init__(self, polygons: list[np.ndarray]):
        self.sizes = np.array([len(p) for p in polygons], dtype=np.int64)
        self.offsets = np.concatenate([[0], np.cumsum(self.sizes)[:-1]]).astype(np.int64)
        keys, first = [], []
        for k, poly in enumerate(polygons):
            edges = np.roll(poly, -1, axis=0) - poly
            normal = np.arctan2(-edges[:, 0], edges[:, 1])  # outward normal of edge i
            rel = np.mod(normal - normal[0], 2 * math.pi)
            rel[0] = 0.0
            keys.append(rel + 8.0 * k)  # polygons apart by more than a turn
            first.append(normal[0])
        self.keys = np.concatenate(keys) if keys else np.zeros(0)
        self.first = np.array(first)

    def vertex(self, k: np.ndarray, theta: np.ndarray) -> np.ndarray:
        """Index (within polygon k) of the support vertex in direction θ, for arrays k and θ."""
        rel = np.mod(theta - self.first[k], 2 * math.pi)
        at = np.searchsorted(self.keys, rel + 8.0 * k, side="left") - self.offsets[k]
        return np.mod(at, self.sizes[k])


def _common_tangents(graph: _Graph, supports: _Supports, a: np.ndarray, b: np.ndarray,
                     iterations: int = 12) -> tuple[np.ndarray, np.ndarray]:
    """The vertex pairs (graph indices) of the four common tangents of polygon pairs (a, b):
    u = support(A, s·n), w = support(B, s·σ·n) with n the left normal of u → w, found by fixed-point
    iteration; pairs that do not settle, or whose ends were dropped, are left out."""
    polygons = graph.polygons
    centre = np.array([p.mean(axis=0) for p in polygons])
    ka = np.repeat(a, 4)
    kb = np.repeat(b, 4)
    s = np.tile(np.array([1.0, 1.0, -1.0, -1.0]), len(a))
    sigma = np.tile(np.array([1.0, -1.0, 1.0, -1.0]), len(a))
    flat = np.concatenate(polygons)
    d0 = centre[kb] - centre[ka]
    theta = np.arctan2(d0[:, 1], d0[:, 0]) + math.pi / 2  # left normal of the centre line
    ua = supports.vertex(ka, np.where(s > 0, theta, theta + math.pi))
    wb = supports.vertex(kb, np.where(s * sigma > 0, theta, theta + math.pi))
    settled = np.zeros(len(ka), dtype=bool)
    for _ in range(iterations):
        p = flat[supports.offsets[ka] + ua]
        q = flat[supports.offsets[kb] + wb]
        d = q - p
        theta = np.arctan2(d[:, 1], d[:, 0]) + math.pi / 2
        nu = supports.vertex(ka, np.where(s > 0, theta, theta + math.pi))
        nw = supports.vertex(kb, np.where(s * sigma > 0, theta, theta + math.pi))
        settled = (nu == ua) & (nw == wb)
        ua, wb = nu, nw
        if settled.all():
            break
    index = np.concatenate(graph.index)
    gi = index[supports.offsets[ka] + ua]
    gj = index[supports.offsets[kb] + wb]
    ok = settled & (gi >= 0) & (gj >= 0)
    return gi[ok], gj[ok]


def _point_tangents(graph: _Graph, supports: _Supports, point: int, b: np.ndarray,
                    iterations: int = 12) -> tuple[np.ndarray, np.ndarray]:
    """Vertex pairs (point, tangent vertex of polygon b) for the two tangents from a graph point."""
    kb = np.repeat(b, 2)
    side = np.tile(np.array([1.0, -1.0]), len(b))
    flat = np.concatenate(graph.polygons)
    p = graph.points[point]
    centre = np.array([graph.polygons[k].mean(axis=0) for k in kb.tolist()]).reshape(-1, 2)
    d = centre - p
    wb = supports.vertex(kb, np.arctan2(d[:, 1], d[:, 0]) + side * math.pi / 2)
    settled = np.zeros(len(kb), dtype=bool)
    for _ in range(iterations):
        d = flat[supports.offsets[kb] + wb] - p
        nw = supports.vertex(kb, np.arctan2(d[:, 1], d[:, 0]) + side * math.pi / 2)
        settled = nw == wb
        wb = nw
        if settled.all():
            break
    gj = np.concatenate(graph.index)[supports.offsets[kb] + wb]
    ok = settled & (gj >= 0)
    return np.full(int(ok.sum()), point, dtype=np.int64), gj[ok]


_FULL_PAIRS = 300  # above this many polygons, a first pass over near pairs bounds the second


def shortest_path(world: World, radius: float, start: Pose | tuple[float, float] | None = None,
                  goal: Pose | tuple[float, float] | None = None, include_movable: bool = True,
                  max_angle: float = 2 * math.pi / 128) -> ReferencePath:
    """Shortest collision-free path [m] for a disc of ``radius`` [m] from ``start`` to ``goal``.

    Start and goal default to the world's; each must itself be clear. ``max_angle`` [rad] sets how
    finely the round corners are approximated (2π/128 → length within about 0.03 % of the truth).

    Only the edges a shortest path can use are built (the reduced visibility graph): the
    polygons' own sides, the two tangents from the start and from the goal to each polygon, and
    the four common tangents of each pair of polygons, found by a vectorised fixed-point search on
    the polygons' support vertices. They are the edges that pass the tangency filter of
    :func:`shortest_path_all_pairs`, which the tests compare this with. On big worlds a first
    pass over the pairs of polygons (and start or goal) less than three spacings apart (six, twelve… until one is found) finds a valid path; its length
    L bounds the second, full pass: an edge (u, w) is kept only when |s u| + |u w| + |w g| ≤ L
    (either way round), which no shortest path can break. Still exact.
    """
    graph = _vertices(world, radius, start, goal, include_movable, max_angle)
    polygons = graph.polygons
    bound = math.inf
    if len(polygons) > _FULL_PAIRS:
        area = (world.bounds[2] - world.bounds[0]) * (world.bounds[3] - world.bounds[1])
        near = 3.0 * math.sqrt(area / len(polygons))
        while math.isinf(bound) and near < math.hypot(*(np.array(world.bounds[2:]) - world.bounds[:2])):
            bound = _solve(graph, world, radius, include_movable, math.inf, near=near).length
            near *= 2.0
    return _solve(graph, world, radius, include_movable, bound, near=math.inf)


def _solve(graph: _Graph, world: World, radius: float, include_movable: bool, bound: float,
           near: float) -> ReferencePath:
    """Build the bitangent edges (polygon pairs at most ``near`` [m] apart; edges that cannot lie on a
    path shorter than ``bound`` [m] left out), test them and run Dijkstra."""
    polygons = graph.polygons
    s, g = graph.points[0], graph.points[1]
    pieces_i, pieces_j = [np.array([0], dtype=np.int64)], [np.array([1], dtype=np.int64)]
    for index in graph.index:  # each polygon's sides
        ring = np.asarray(index)
        nxt = np.roll(ring, -1)
        both = (ring >= 0) & (nxt >= 0)
        pieces_i.append(ring[both])
        pieces_j.append(nxt[both])
    if polygons:
        supports = _Supports(polygons)
        centre = np.array([p.mean(axis=0) for p in polygons])
        reach = np.array([np.hypot(*(p - c).T).max() for p, c in zip(polygons, centre)])
        to_s = np.maximum(np.hypot(*(centre - s).T) - reach, 0.0)
        to_g = np.maximum(np.hypot(*(centre - g).T) - reach, 0.0)
        every = np.nonzero(to_s + to_g <= bound * (1 + 1e-9))[0]
        for point, gap in ((0, to_s), (1, to_g)):
            pi, pj = _point_tangents(graph, supports, point, every[gap[every] <= near])
            pieces_i.append(pi)
            pieces_j.append(pj)
        for a, b in _polygon_pairs(centre, reach, every, near):
            gap = np.maximum(np.hypot(*(centre[a] - centre[b]).T) - reach[a] - reach[b], 0.0)
            lower = gap + np.minimum(to_s[a] + to_g[b], to_s[b] + to_g[a])
            a, b = a[lower <= bound * (1 + 1e-9)], b[lower <= bound * (1 + 1e-9)]
            ti, tj = _common_tangents(graph, supports, a, b)
            pieces_i.append(ti)
            pieces_j.append(tj)
    i, j = np.concatenate(pieces_i), np.concatenate(pieces_j)
    i, j = np.minimum(i, j), np.maximum(i, j)
    n = len(graph.points)
    pairs = np.unique(i * n + j)
    i, j = pairs // n, pairs % n
    keep = (i != j) & _tangent_at_both_ends(graph, i, j)
    if math.isfinite(bound):
        pts = graph.points
        u, w = pts[i], pts[j]
        span = np.hypot(*(w - u).T)
        ends = np.minimum(np.hypot(*(u - s).T) + np.hypot(*(w - g).T), np.hypot(*(w - s).T) + np.hypot(*(u - g).T))
        keep &= span + ends <= bound * (1 + 1e-9)
    return _answer(graph, i[keep], j[keep], world, radius, include_movable)


def _polygon_pairs(centre: np.ndarray, reach: np.ndarray, among: np.ndarray, near: float, chunk: int = 200_000):
    """Chunks (a, b) of the pairs a < b of polygons in ``among`` whose bounding discs are at most
    ``near`` [m] apart (every pair when ``near`` is infinite)."""
    if math.isinf(near):
        a_all, b_all = np.triu_indices(len(among), k=1)
        for c in range(0, len(a_all), chunk):
            yield among[a_all[c:c + chunk]], among[b_all[c:c + chunk]]
        return
    size = near + 2.0 * float(reach.max())
    cx = np.floor(centre[among, 0] / size).astype(np.int64)
    cy = np.floor(centre[among, 1] / size).astype(np.int64)
    width = int(cx.max() - cx.min()) + 3
    code = (cy - cy.min() + 1) * width + (cx - cx.min() + 1)
    order = np.argsort(code, kind="stable")
    sorted_code = code[order]
    found_a, found_b = [], []
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            target = code + dy * width + dx
            lo = np.searchsorted(sorted_code, target, side="left")
            hi = np.searchsorted(sorted_code, target, side="right")
            count = hi - lo
            a = np.repeat(np.arange(len(among)), count)
            b = order[np.repeat(lo, count) + np.arange(int(count.sum())) - np.repeat(np.cumsum(count) - count, count)]
            keep = a < b
            found_a.append(a[keep])
            found_b.append(b[keep])
    a, b = among[np.concatenate(found_a)], among[np.concatenate(found_b)]
    gap = np.hypot(*(centre[a] - centre[b]).T) - reach[a] - reach[b]
    a, b = a[gap <= near], b[gap <= near]
    for c in range(0, len(a), chunk):
        yield a[c:c + chunk], b[c:c + chunk]
