"""Path planning with OMPL: a :class:`~sandbox.world.World`, a robot and two poses → a path and waypoints.

One source of truth
    The collision test is built from the very ``World`` obstacles the physics is built from
    (``Obstacle.signed_distance``, ``World.clearance``), grown by the robot's footprint radius plus
    a safety margin (``world.settings.safety_margin`` unless given): the *clearance* R [m] that
    every point of a planned path keeps from every obstacle and arena wall.

The validity checker (the hot path)
    A grid of 4 mm squares is classified once per world and clearance, vectorised, from the exact
    signed distances. The distance is 1-Lipschitz, so a square whose centre is farther than
    r + h/√2 from every obstacle is free everywhere, one nearer than r − h/√2 is blocked
    everywhere; only the thin band in between keeps exact pure-Python predicates for the one or
    two obstacles near it. The answer is the exact geometry's, never an approximation: most calls
    are one list lookup, and no square is ever called free that the physics would call blocked.

Motions
    A straight motion is walked from one end to the other (a Python ``MotionValidator``). In free
    squares the next tested point is as far on as the free distance around the current one
    allows (a lower bound from the grid), so open space costs a few tests per motion. Near
    obstacles points are at most ``resolution`` δ apart and tested against r = √(R² + δ²/4): two
    points that far apart outside a convex obstacle grown by r leave the chord between them
    outside the obstacle grown by R (the chord's dip is at most the sagitta). So no motion cuts the
    corner of an obstacle or slips through a thin wall. Dubins and Reeds–Shepp curves are walked by
    OMPL in steps of δ along the curve, with the arcs' extra bulge δ²/(8ρ) added to r.

Reproducibility (one seed → one path, across processes)
    RRTConnect, RRT: stop at the first solution → reproducible (an iteration cap bounds a failure).
    In the plane, an optimizing pass follows: one bidirectional FMT* search (OMPL's BFMT) over a
    fixed number of seeded samples (:func:`pass_samples`; a count, not a clock), whose path is kept
    when shorter. A first solution wanders into whichever gaps its random tree found; FMT* marches
    outward over its samples in order of cost, so its path is the shortest on that sample graph and
    takes the short way among the obstacles (1.14 × → 1.01 × the optimum on 2,500 discs). Elsewhere,
    and when the pass finds nothing, the shortest of up to ``RESTARTS`` first solutions (other,
    seeded random numbers), while the checks spent stay under ``RESTART_CHECKS``.
    RRTstar, InformedRRTstar, BITstar: by default stop after a fixed number of iterations →
    reproducible; with ``time_limit`` the work done, and so the path, varies run to run.
    PRMstar: OMPL grows its roadmap on a second thread and it takes a time limit only → not
    reproducible. Path simplification is a fixed, seeded sequence of OMPL's shortcut steps.

OMPL prints nothing (its log level is set to none on first use). At interpreter exit nanobind
reports OMPL objects still alive as "leaked instances"; :func:`plan` frees all it made, and a
command line tool can end with :func:`quiet_exit` to be sure. ``import sandbox.planning`` does not
import OMPL.
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
import math
import os
import sys
import time as _time
from dataclasses import dataclass
from types import MappingProxyType, SimpleNamespace
from typing import Callable, Mapping, NoReturn, Sequence

import numpy as np

from .errors import InputError
from .geometry import Pose, wrap_angle
from .robots import Robot, get_robot
from .world import Obstacle, World

# --- names and defaults --------------------------------------------------------------------------

__all__ = [
    "DEFAULT_ITERATIONS", "DEFAULT_PRM_TIME", "DEFAULT_RESOLUTION", "FootprintChecker", "OPTIMISING", "PLANNERS",
    "PLANNER_NAMES", "PASS_SAMPLES", "PlanResult", "PlanningError", "REPRODUCIBLE", "SPACES", "check_radius", "connected",
    "default_cell", "dense_points", "describe_stop", "footprint_checker", "nearest_distance", "obstacle_predicate",
    "pass_samples", "plan", "polyline_length", "quiet_exit", "resolve_planner", "resolve_space", "waypoints_from_states",
]


#: Canonical planner names, in the order shown to users.
PLANNER_NAMES: tuple[str, ...] = ("RRTConnect", "RRT", "RRTstar", "InformedRRTstar", "BITstar", "PRMstar")

#: Every accepted spelling (lower case; names are compared case-insensitively) → canonical name.
PLANNERS: Mapping[str, str] = MappingProxyType(
    {
        **{name.lower(): name for name in PLANNER_NAMES},
        "rrt-connect": "RRTConnect",
        "rrt_connect": "RRTConnect",
        "rrt*": "RRTstar",
        "rrt-star": "RRTstar",
        "informed-rrt*": "InformedRRTstar",
        "informedrrt*": "InformedRRTstar",
        "informed_rrtstar": "InformedRRTstar",
        "irrt*": "InformedRRTstar",
        "bit*": "BITstar",
        "bit-star": "BITstar",
        "prm*": "PRMstar",
        "prm-star": "PRMstar",
    }
)

#: State spaces: the plane (a differential drive turns in place), SE(2), and two car-like spaces.
SPACES: tuple[str, ...] = ("plane", "se2", "dubins", "reedsshepp")
_SPACE_ALIASES: Mapping[str, str] = MappingProxyType(
    {"plane": "plane", "r2": "plane", "xy": "plane", "se2": "se2", "se(2)": "se2", "dubins": "dubins",
     "reedsshepp": "reedsshepp", "reeds-shepp": "reedsshepp", "reeds_shepp": "reedsshepp", "rs": "reedsshepp"}
)
_CAR_SPACES = frozenset({"dubins", "reedsshepp"})

#: Planners whose path depends only on the seed when no time limit is given.
REPRODUCIBLE: frozenset[str] = frozenset({"RRTConnect", "RRT", "RRTstar", "InformedRRTstar", "BITstar"})

#: Asymptotically optimal planners: they keep improving the path until their budget runs out.
OPTIMISING: frozenset[str] = frozenset({"RRTstar", "InformedRRTstar", "BITstar", "PRMstar"})

#: Default iteration budgets per space (no time limit and no iterations given). RRTConnect and
#: RRT stop at their first solution; for them the budget only bounds a failure. The car-like
#: spaces are not metric, so OMPL's nearest-neighbour search is linear there: smaller budgets.
DEFAULT_ITERATIONS: Mapping[str, Mapping[str, int]] = MappingProxyType({
    "plane": MappingProxyType({"RRTConnect": 20_000, "RRT": 50_000, "RRTstar": 4_000,
                               "InformedRRTstar": 4_000, "BITstar": 50_000}),
    "se2": MappingProxyType({"RRTConnect": 20_000, "RRT": 50_000, "RRTstar": 6_000,
                             "InformedRRTstar": 6_000, "BITstar": 10_000}),
    "dubins": MappingProxyType({"RRTConnect": 20_000, "RRT": 50_000, "RRTstar": 1_000,
                                "InformedRRTstar": 1_000, "BITstar": 2_000}),
    "reedsshepp": MappingProxyType({"RRTConnect": 20_000, "RRT": 50_000, "RRTstar": 1_000,
                                    "InformedRRTstar": 1_000, "BITstar": 2_000}),
})
#: RRTConnect and RRT (no time limit): the shortest of up to this many first solutions...
RESTARTS = 6
#: ...while fewer validity checks than this have been spent (a 2 m course: a few thousand per search).
RESTART_CHECKS = 60_000
#: The optimizing pass (plane, RRTConnect and RRT): BFMT's samples are this many plus one per obstacle.
PASS_SAMPLES = 2_000
DEFAULT_PRM_TIME = 1.0  # [s] PRMstar's default time limit (it takes no iteration budget)
DEFAULT_RESOLUTION = 0.01  # [m] longest step between two tested points of a motion near obstacles

_MAX_CELLS = 250_000  # the validity grid stays below this many squares
_MIN_CELL = 0.004  # [m] the finest square
_COARSE = 8  # the coarse distance grid (free steps, connectivity) has squares this many times larger
_GUARD = 1e-9  # [m] added to every tested radius: rounding never makes the planner bolder
_DENSE_STEP = 0.001  # [m] spacing of the exact re-check behind min_clearance
_CURVE_STEP = 0.002  # [m] spacing of the returned points along Dubins and Reeds–Shepp curves


class PlanningError(InputError):
    """A request :func:`plan` cannot answer: unknown planner or space, a bad budget, or a start or
    goal outside the bounds or in collision. ``str()`` is one line."""


@dataclass(frozen=True)
class PlanResult:
    """The answer of :func:`plan`. A failure is an answer too: ``solved`` False, ``message`` says why.

    ``path`` is N×2 [m], start to goal: the vertices of the (simplified) path, joined by straight
    segments, for the plane and SE(2); points every 2 mm along the curves for Dubins and
    Reeds–Shepp. ``waypoints`` leave out the start and end with the goal pose (its heading).
    Intermediate headings [rad] point along the path: the direction of the leg leaving the
    waypoint for the plane and SE(2) (the robot turns in place there), the car's heading at that
    state for Dubins and Reeds–Shepp. ``min_clearance`` is the footprint's clearance [m] along
    the whole path (distance to the nearest obstacle or wall minus the robot radius), measured on
    the exact geometry every millimetre; it is at least ``margin``.
    """

    solved: bool
    planner: str
    space: str
    path: np.ndarray
    waypoints: tuple[Pose, ...]
    time: float  # [s] wall clock of the search plus simplification
    length: float  # [m] path length in the plane (NaN when not solved)
    min_clearance: float  # [m] footprint clearance along the path (NaN when not solved)
    checks: int  # points tested (states, and points along motions), simplification included
    seed: int
    message: str  # one human line
    margin: float = 0.0  # [m] kept beyond the footprint
    clearance: float = 0.0  # [m] footprint radius plus margin: obstacles are grown by this
    stop: str = ""  # the stop rule, e.g. "first solution (at most 20000 iterations)", "4000 iterations"
    reproducible: bool = True  # the same seed gives the same path
    setup_time: float = 0.0  # [s] validity grid and OMPL set-up, not part of ``time``
    proven_unsolvable: bool = False  # start and goal lie in separate free regions: no path exists
    refined_from: float = math.nan  # [m] the planner's own path, when the optimizing pass found a shorter one


# --- OMPL, lazily --------------------------------------------------------------------------------


@functools.cache
def _ompl() -> SimpleNamespace:
    """Import OMPL (slow) and silence its console output; once per process."""
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    ou.setLogLevel(ou.LOG_NONE)
    ou.noOutputHandler()
    return SimpleNamespace(ob=ob, og=og, ou=ou)


def quiet_exit(code: int = 0) -> NoReturn:
    """Flush stdout and stderr, then end the process at once with exit status ``code``.

    This skips the interpreter's teardown, where nanobind reports any OMPL object still alive as
    "leaked instances" (harmless noise). :func:`plan` frees all the OMPL objects it makes, so a
    program that keeps only :class:`PlanResult` objects exits quietly anyway; a command line
    tool ends with ``quiet_exit(status)`` to be sure, e.g. after an exception traceback kept
    frames alive.
    """
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    os._exit(code)


def resolve_planner(name: str) -> str:
    """Canonical planner name for any accepted spelling (case-insensitive); PlanningError if unknown."""
    key = str(name).strip().lower()
    if key not in PLANNERS:
        raise PlanningError(f"unknown planner {name!r}: expected one of {', '.join(PLANNER_NAMES)}")
    return PLANNERS[key]


def resolve_space(name: str) -> str:
    """Canonical state-space name; PlanningError if unknown."""
    key = str(name).strip().lower()
    if key not in _SPACE_ALIASES:
        raise PlanningError(f"unknown state space {name!r}: expected one of {', '.join(SPACES)}")
    return _SPACE_ALIASES[key]


# --- exact point tests (pure Python, for the boundary band of the grid) --------------------------


def _circle_blocks(center: tuple[float, float], reach: float) -> Callable[[float, float], bool]:
    """(x, y) → True when (x, y) is nearer than ``reach`` [m] to the circle's centre."""
    cx, cy = center
    reach2 = reach * reach
    return lambda x, y: (x - cx) * (x - cx) + (y - cy) * (y - cy) < reach2


def _polygon_blocks(vertices: Sequence[tuple[float, float]], radius: float) -> Callable[[float, float], bool]:
    """(x, y) → True when (x, y) is inside the convex CCW polygon or nearer than ``radius`` [m] to it."""
    edges = []
    for (ax, ay), (bx, by) in zip(vertices, vertices[1:] + vertices[:1]):
        ex, ey = bx - ax, by - ay
        length2 = ex * ex + ey * ey
        length = math.sqrt(length2)
        edges.append((ax, ay, ex, ey, length2, ey / length, -ex / length))  # outward unit normal
    edges_t = tuple(edges)
    r2 = radius * radius

    def blocks(x: float, y: float) -> bool:
        inside = True
        for ax, ay, ex, ey, length2, nx, ny in edges_t:
            px, py = x - ax, y - ay
            s = px * nx + py * ny  # signed distance to the edge's line, positive outside
            if s > 0.0:
                if s >= radius:
                    return False
                inside = False
                t = (px * ex + py * ey) / length2
                if t <= 0.0:
                    d2 = px * px + py * py
                elif t >= 1.0:
                    dx, dy = px - ex, py - ey
                    d2 = dx * dx + dy * dy
                else:
                    d2 = s * s
                if d2 < r2:
                    return True
        return inside

    return blocks


def obstacle_predicate(obstacle: Obstacle, radius: float) -> Callable[[float, float], bool]:
    """Exact pure-Python test: (x, y) → True when a disc of ``radius`` [m] there overlaps ``obstacle``."""
    if obstacle.kind == "circle":
        return _circle_blocks(obstacle.center, obstacle.radius + radius)
    return _polygon_blocks(tuple(obstacle.vertices), radius)


# --- obstacles as arrays -----------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class _ObstacleTable:
    """The obstacles of a world as arrays, for vectorised pruning: extents (N×4 [m]) and the discs."""

    obstacles: tuple[Obstacle, ...]
    extents: np.ndarray  # N×4 (xmin, ymin, xmax, ymax) [m]
    is_circle: np.ndarray  # N bool
    centers: np.ndarray  # N×2 [m] (discs' centres; unused for polygons)
    radii: np.ndarray  # N [m] (discs' radii; 0 for polygons)


@functools.lru_cache(maxsize=16)
def _obstacle_table(world: World, include_movable: bool) -> _ObstacleTable:
    obstacles = tuple(o for o in world.obstacles if include_movable or not o.movable)
    return _ObstacleTable(
        obstacles=obstacles,
        extents=np.array([o.extent() for o in obstacles], dtype=float).reshape(-1, 4),
        is_circle=np.array([o.kind == "circle" for o in obstacles], dtype=bool),
        centers=np.array([o.center for o in obstacles], dtype=float).reshape(-1, 2),
        radii=np.array([o.radius if o.kind == "circle" else 0.0 for o in obstacles], dtype=float),
    )


def _box_gaps(lo: np.ndarray, hi: np.ndarray, extents: np.ndarray) -> np.ndarray:
    """Distances [m] between B boxes (lo, hi: B×2) and N extents (N×4): a B×N lower bound of the
    distance from any point of a box to the obstacle inside the extent."""
    gx = np.maximum(np.maximum(extents[None, :, 0] - hi[:, None, 0], lo[:, None, 0] - extents[None, :, 2]), 0.0)
    gy = np.maximum(np.maximum(extents[None, :, 1] - hi[:, None, 1], lo[:, None, 1] - extents[None, :, 3]), 0.0)
    return np.hypot(gx, gy)


# --- the validity grid ---------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class FootprintChecker:
    """Is a disc centred at (x, y) clear of the world's obstacles and walls? Exact, and fast.

    ``cells`` is a flat row-major list over the arena, one entry per ``cell``-sized square: a
    float (free everywhere; the value [m] is a lower bound of the distance from any point of the
    square to the nearest obstacle), False (blocked everywhere), or a tuple of exact predicates for
    the obstacles near a boundary square. The arena walls are the ``box`` of allowed centres.
    States are tested against ``radius``; motions keep ``clearance`` (see :func:`check_radius`).
    ``regions`` labels the squares of a coarse grid (``coarse`` fine squares a side) that may hold
    a point of a path, by 8-connected region (0: none can); :func:`connected` uses it to prove
    that no path exists. Build with :func:`footprint_checker`.
    """

    world: World
    clearance: float  # [m] kept along motions: footprint radius plus margin
    radius: float  # [m] tested at single points: clearance grown for the steps, guard included
    resolution: float  # [m] longest step between tested points of a motion near obstacles
    include_movable: bool
    cell: float  # [m]
    nx: int
    ny: int
    cells: list
    box: tuple[float, float, float, float]  # allowed centres (xlo, ylo, xhi, yhi) [m]
    boundary_fraction: float  # share of squares that need the exact test
    coarse: int  # coarse squares are coarse × coarse fine squares
    regions: np.ndarray  # int, ceil(ny/coarse)×ceil(nx/coarse)

    def free(self, points: np.ndarray) -> np.ndarray:
        """Exact and vectorised (``World.clearance``): True for each of N points (N×2 [m]) that is clear."""
        return self.world.clearance(points, include_movable=self.include_movable) >= self.radius

    def is_free(self, x: float, y: float) -> bool:
        """One point [m], through the grid, as the planner tests it."""
        return _point_test(self)(x, y)

    def motion_free(self, a: Sequence[float], b: Sequence[float]) -> bool:
        """The straight motion a → b [m], walked through the grid as the planner walks it."""
        return _segment_walker(self, itertools.count().__next__)(float(a[0]), float(a[1]), float(b[0]), float(b[1]))


def _point_test(checker: FootprintChecker, tick: Callable[[], int] | None = None) -> Callable[[float, float], bool]:
    """A closure (x, y) → bool over the checker's grid (everything bound to locals), counting with ``tick``."""
    xlo, ylo, xhi, yhi = checker.box
    x0, y0 = checker.world.bounds[0], checker.world.bounds[1]
    inv, nx, cells = 1.0 / checker.cell, checker.nx, checker.cells
    tick = tick or (lambda: 0)

    def test(x: float, y: float) -> bool:
        tick()
        if xlo <= x <= xhi and ylo <= y <= yhi:
            c = cells[int((y - y0) * inv) * nx + int((x - x0) * inv)]
            if c.__class__ is float:
                return True
            if c is False:
                return False
            for blocks in c:
                if blocks(x, y):
                    return False
            return True
        return False

    return test


def _segment_walker(checker: FootprintChecker, tick: Callable[[], int]) -> Callable[[float, float, float, float], bool]:
    """(ax, ay, bx, by) → is the straight motion clear? Each tested point counts one ``tick``.

    The box of allowed centres is convex: two ends inside keep the segment off the arena walls.
    From each tested point the walk moves on by the free distance around it beyond ``clearance``
    (a lower bound from the grid), or by ``resolution`` near obstacles, where both ends of the step
    are tested against ``radius`` (the chord argument of :func:`check_radius`).
    """
    xlo, ylo, xhi, yhi = checker.box
    x0, y0 = checker.world.bounds[0], checker.world.bounds[1]
    inv, nx, cells = 1.0 / checker.cell, checker.nx, checker.cells
    clear, delta = checker.clearance, checker.resolution
    sqrt = math.sqrt

    def walk(ax: float, ay: float, bx: float, by: float) -> bool:
        if not (xlo <= ax <= xhi and ylo <= ay <= yhi and xlo <= bx <= xhi and ylo <= by <= yhi):
            tick()
            return False
        dx, dy = bx - ax, by - ay
        length = sqrt(dx * dx + dy * dy)
        ux, uy = (dx / length, dy / length) if length > 0.0 else (0.0, 0.0)
        t = 0.0
        while True:
            tick()
            x, y = ax + ux * t, ay + uy * t
            c = cells[int((y - y0) * inv) * nx + int((x - x0) * inv)]
            if c.__class__ is float:
                step = c - clear
                if step < delta:
                    step = delta
            elif c is False:
                return False
            else:
                for blocks in c:
                    if blocks(x, y):
                        return False
                step = delta
            if t >= length:
                return True
            t += step
            if t > length:
                t = length

    return walk


def check_radius(clearance: float, resolution: float, turning_radius: float | None = None) -> float:
    """Radius [m] to test points against so that the motion between two tested points
    ``resolution`` [m] apart keeps ``clearance`` [m] from every obstacle.

    An obstacle grown by r is a union of discs of radius r, so a chord of length δ between two
    points outside it dips at most r − √(r² − δ²/4) into it: r = √(clearance² + δ²/4) ends the dip
    at ``clearance``. Arcs of turning radius ρ bulge at most δ²/(8ρ) beyond their chords; that is
    added for the car-like spaces.
    """
    r = math.sqrt(clearance * clearance + 0.25 * resolution * resolution)
    if turning_radius:
        r += resolution * resolution / (8.0 * turning_radius) * 1.01
    return r


def default_cell(world: World) -> float:
    """Grid square side [m]: 4 mm, coarser for large arenas so that the grid stays under 250 000 squares."""
    w, h = world.size
    return max(_MIN_CELL, math.sqrt(w * h / _MAX_CELLS))


_CIRCLE_CHUNK = 256  # discs whose windows are evaluated in one vectorised step


def _window_distances(world: World, table: _ObstacleTable, cell: float, nx: int, ny: int, far: float,
                      keep_below: float) -> tuple[np.ndarray, list[tuple[int, np.ndarray]]]:
    """Distances [m] from the centres of an ny×nx grid of ``cell`` squares to the nearest obstacle:
    exact (``Obstacle.signed_distance``'s arithmetic) wherever an obstacle's extent is within
    ``far`` [m] of the centre, else ``far`` (a lower bound). Also, per obstacle, the flat indices
    of the squares whose centre is nearer than ``keep_below`` [m] to it. Discs are evaluated in
    vectorised batches; polygons one by one."""
    xmin, ymin = world.bounds[0], world.bounds[1]
    dmin = np.full(ny * nx, far)
    near: list[tuple[int, np.ndarray]] = []
    ext = table.extents
    i0 = np.maximum(0, np.floor((ext[:, 0] - far - xmin) / cell)).astype(np.int64)
    i1 = np.minimum(nx, np.ceil((ext[:, 2] + far - xmin) / cell) + 1).astype(np.int64)
    j0 = np.maximum(0, np.floor((ext[:, 1] - far - ymin) / cell)).astype(np.int64)
    j1 = np.minimum(ny, np.ceil((ext[:, 3] + far - ymin) / cell) + 1).astype(np.int64)
    use = (i0 < i1) & (j0 < j1)
    discs = np.nonzero(use & table.is_circle)[0]
    for s in range(0, len(discs), _CIRCLE_CHUNK):
        k = discs[s:s + _CIRCLE_CHUNK]
        wi, wj = int((i1[k] - i0[k]).max()), int((j1[k] - j0[k]).max())
        ii = i0[k, None, None] + np.arange(wi)[None, None, :]
        jj = j0[k, None, None] + np.arange(wj)[None, :, None]
        valid = (ii < i1[k, None, None]) & (jj < j1[k, None, None])
        px = xmin + (ii + 0.5) * cell
        py = ymin + (jj + 0.5) * cell
        d = np.hypot(px - table.centers[k, 0, None, None], py - table.centers[k, 1, None, None]) - table.radii[k, None, None]
        flat = np.broadcast_to(jj * nx + ii, d.shape)
        valid = np.broadcast_to(valid, d.shape)
        np.minimum.at(dmin, flat[valid], d[valid])
        close = valid & (d < keep_below)
        for row, kk in enumerate(k.tolist()):
            hits = flat[row][close[row]]
            if len(hits):
                near.append((kk, hits))
    for kk in np.nonzero(use & ~table.is_circle)[0].tolist():
        gx, gy = np.meshgrid(xmin + (np.arange(i0[kk], i1[kk]) + 0.5) * cell,
                             ymin + (np.arange(j0[kk], j1[kk]) + 0.5) * cell)
        d = table.obstacles[kk].signed_distance(np.column_stack([gx.ravel(), gy.ravel()]))
        flat = (np.arange(j0[kk], j1[kk])[:, None] * nx + np.arange(i0[kk], i1[kk])[None, :]).ravel()
        np.minimum.at(dmin, flat, d)
        hits = flat[d < keep_below]
        if len(hits):
            near.append((kk, hits))
    near.sort(key=lambda pair: pair[0])  # the obstacles' order: predicates are tried in file order
    return dmin, near


@functools.lru_cache(maxsize=8)  # a 2 m × 2 m grid holds about 8 MB
def footprint_checker(world: World, clearance: float, include_movable: bool = True,
                      resolution: float = DEFAULT_RESOLUTION, turning_radius: float | None = None,
                      cell: float | None = None) -> FootprintChecker:
    """Classify a grid over ``world`` for a disc that must keep ``clearance`` [m] (cached).

    Each obstacle's exact signed distance (``Obstacle.signed_distance``: the physics' geometry) is
    evaluated, vectorised, at the centres of the squares near it; squares are free, blocked, or
    boundary squares that keep exact predicates for the obstacles that matter there. Exact
    distances a little farther out, and a coarse grid of them (capped a few coarse squares out),
    add lower bounds away from obstacles (long free steps) and the open squares for the
    connectivity proof.
    """
    radius = check_radius(float(clearance), float(resolution), turning_radius) + _GUARD
    cell = float(cell) if cell else default_cell(world)
    xmin, ymin, xmax, ymax = world.bounds
    nx = max(1, math.ceil((xmax - xmin) / cell))
    ny = max(1, math.ceil((ymax - ymin) / cell))
    half_diagonal = cell * math.sqrt(0.5) * (1.0 + 1e-9)
    reach = radius + half_diagonal
    table = _obstacle_table(world, include_movable)
    # centre distance to the nearest obstacle: exact out to `far`, "at least far" beyond
    far = reach + 0.5 * _COARSE * cell
    flat, near = _window_distances(world, table, cell, nx, ny, far, reach)
    free = flat >= reach
    boundary = ~free & (flat >= radius - half_diagonal)

    big = cell * _COARSE
    big_half_diagonal = big * math.sqrt(0.5) * (1.0 + 1e-9)
    cx, cy = math.ceil(nx / _COARSE), math.ceil(ny / _COARSE)
    spacing = math.sqrt(world.size[0] * world.size[1] / max(1, len(table.obstacles)))  # [m] between obstacles
    cap = max(far, 4.0 * big, min(math.hypot(*world.size), 4.0 * spacing))  # exact out to a few spacings
    to_obstacles, _ = _window_distances(world, table, big, cx, cy, cap, -math.inf)
    to_obstacles = to_obstacles.reshape(cy, cx)
    gx, gy = np.meshgrid(xmin + (np.arange(cx) + 0.5) * big, ymin + (np.arange(cy) + 0.5) * big)
    to_walls = np.minimum.reduce([gx - xmin, xmax - gx, gy - ymin, ymax - gy])
    to_anything = np.minimum(to_obstacles, to_walls)
    coarse_bound = np.repeat(np.repeat(to_obstacles - big_half_diagonal, _COARSE, axis=0), _COARSE, axis=1)
    lower = np.maximum(flat - half_diagonal, coarse_bound[:ny, :nx].ravel())
    cells_array = np.array(lower.tolist(), dtype=object)  # Python floats, for the `is float` test
    cells_array[~free] = False
    cells: list = cells_array.tolist()
    candidates: dict[int, list] = {}
    for k, indices in near:
        hits = indices[boundary[indices]]
        if len(hits):
            test = obstacle_predicate(table.obstacles[k], radius)
            for index in hits.tolist():
                candidates.setdefault(index, []).append(test)
    for index, tests in candidates.items():
        cells[index] = tuple(tests)
    return FootprintChecker(
        world=world, clearance=float(clearance), radius=radius, resolution=float(resolution),
        include_movable=include_movable, cell=cell, nx=nx, ny=ny, cells=cells,
        box=(xmin + radius, ymin + radius, xmax - radius, ymax - radius),
        boundary_fraction=len(candidates) / (nx * ny), coarse=_COARSE,
        regions=_label_regions(to_anything + big_half_diagonal >= clearance),  # path points keep `clearance`
    )


def _label_regions(open_: np.ndarray) -> np.ndarray:
    """Label the 8-connected regions of True squares 1, 2, …; False squares get 0."""
    rows, cols = open_.shape
    width = cols + 2  # a closed border spares the bounds checks
    padded = np.zeros((rows + 2, width), dtype=bool)
    padded[1:-1, 1:-1] = open_
    is_open = padded.ravel().tolist()
    labels = [0] * len(is_open)
    steps = (-width - 1, -width, -width + 1, -1, 1, width - 1, width, width + 1)
    region = 0
    for seed, free in enumerate(is_open):
        if not free or labels[seed]:
            continue
        region += 1
        labels[seed] = region
        stack = [seed]
        while stack:
            k = stack.pop()
            for step in steps:
                n = k + step
                if is_open[n] and not labels[n]:
                    labels[n] = region
                    stack.append(n)
    return np.array(labels, dtype=np.int32).reshape(rows + 2, width)[1:-1, 1:-1]


def connected(checker: FootprintChecker, a: Sequence[float], b: Sequence[float]) -> bool:
    """False only when no path can join points a and b [m]: they lie in separate 8-connected
    regions of the coarse squares that may hold a point of a path. True means "maybe"."""
    rows, cols = checker.regions.shape
    big = checker.cell * checker.coarse
    x0, y0 = checker.world.bounds[0], checker.world.bounds[1]

    def region(p: Sequence[float]) -> int:
        j = min(rows - 1, max(0, int((p[1] - y0) / big)))
        i = min(cols - 1, max(0, int((p[0] - x0) / big)))
        return int(checker.regions[j, i])

    ra, rb = region(a), region(b)
    return ra == rb or ra == 0 or rb == 0  # 0 cannot hold a clear point: leave the verdict to the planner


# --- requests ------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Request:
    """A validated :func:`plan` request."""

    planner: str
    space: str
    robot: Robot
    start: Pose
    goal: Pose
    seed: int
    margin: float  # [m]
    time_limit: float | None  # [s]
    iterations: int | None
    simplify: bool
    include_movable: bool
    resolution: float  # [m]
    turning_radius: float | None  # [m], car-like spaces only

    @property
    def clearance(self) -> float:
        """[m] footprint radius plus margin: every point of the path keeps this from everything."""
        return self.robot.radius + self.margin


def _positive(value, allow_zero: bool = False) -> bool:
    """A finite real number > 0 (or ≥ 0)."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        return False
    return math.isfinite(value) and (value >= 0 if allow_zero else value > 0)


def _whole(value) -> bool:
    return not isinstance(value, bool) and isinstance(value, (int, np.integer))


def _as_pose(value: Pose | Sequence[float] | None, default: Pose, label: str) -> Pose:
    """A Pose from (x, y) or (x, y, θ) [m, rad]; a missing or NaN heading becomes 0."""
    if value is None:
        return default
    try:
        values = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        values = ()
    if len(values) not in (2, 3):
        raise PlanningError(f"{label}: expected (x, y) or (x, y, heading) in metres and radians, got {value!r}")
    theta = values[2] if len(values) == 3 and math.isfinite(values[2]) else 0.0
    return Pose(values[0], values[1], wrap_angle(theta))


def _as_robot(robot: Robot | str | None, world: World) -> Robot:
    if robot is None:
        return world.robot
    if isinstance(robot, Robot):
        return robot
    try:
        return get_robot(str(robot))
    except KeyError as exc:
        raise PlanningError(str(exc.args[0])) from None


def _validate(world: World, robot, start, goal, planner, space, seed, time_limit, iterations, margin,
              simplify, include_movable, resolution, turning_radius) -> _Request:
    """Check and normalise the arguments of :func:`plan`; PlanningError (one line) when bad."""
    name = resolve_planner(planner)
    space_name = resolve_space(space)
    robot_obj = _as_robot(robot, world)
    margin_m = world.settings.safety_margin if margin is None else margin
    if not _positive(margin_m, allow_zero=True):
        raise PlanningError(f"margin: expected a length ≥ 0 in metres, got {margin!r}")
    if not (_whole(seed) and 0 <= seed < 2**31 - 1):
        raise PlanningError(f"seed: expected a whole number from 0 to {2**31 - 2}, got {seed!r}")
    if time_limit is not None and not _positive(time_limit):
        raise PlanningError(f"time_limit: expected a positive number of seconds, got {time_limit!r}")
    if iterations is not None and not (_whole(iterations) and iterations > 0):
        raise PlanningError(f"iterations: expected a positive whole number, got {iterations!r}")
    if name == "PRMstar" and iterations is not None:
        raise PlanningError("PRMstar takes a time limit only (OMPL grows its roadmap on a second thread): "
                            "pass time_limit instead of iterations")
    if name == "PRMstar" and space_name == "dubins":
        raise PlanningError("PRMstar needs motions that can be driven both ways; Dubins cars cannot reverse: "
                            "use RRTConnect, RRT, RRTstar, InformedRRTstar or BITstar")
    if not _positive(resolution):
        raise PlanningError(f"resolution: expected a positive length in metres, got {resolution!r}")
    rho = None
    if space_name in _CAR_SPACES:
        rho = 3.0 * robot_obj.radius if turning_radius is None else turning_radius
        if not _positive(rho):
            raise PlanningError(f"turning_radius: expected a positive length in metres, got {turning_radius!r}")
    if time_limit is None and iterations is None:
        if name == "PRMstar":
            time_limit = DEFAULT_PRM_TIME
        else:
            iterations = DEFAULT_ITERATIONS[space_name][name]
    return _Request(
        planner=name, space=space_name, robot=robot_obj,
        start=_as_pose(start, world.start, "start"), goal=_as_pose(goal, world.goal, "goal"),
        seed=int(seed), margin=float(margin_m), time_limit=None if time_limit is None else float(time_limit),
        iterations=None if iterations is None else int(iterations), simplify=bool(simplify),
        include_movable=bool(include_movable), resolution=float(resolution),
        turning_radius=None if rho is None else float(rho),
    )


def _nearest_thing(world: World, point: tuple[float, float], include_movable: bool) -> tuple[str, float]:
    """(label, signed distance [m]) of the obstacle or arena wall nearest a point."""
    p = np.array([point], dtype=float)
    xmin, ymin, xmax, ymax = world.bounds
    best = ("the arena wall", float(min(p[0, 0] - xmin, xmax - p[0, 0], p[0, 1] - ymin, ymax - p[0, 1])))
    for obstacle in world.obstacles:
        if obstacle.movable and not include_movable:
            continue
        d = float(obstacle.signed_distance(p)[0])
        if d < best[1]:
            best = (obstacle.label, d)
    return best


def _check_endpoint(world: World, label: str, pose: Pose, request: _Request, checker: FootprintChecker) -> None:
    """PlanningError naming ``label`` when the pose is outside the bounds or its footprint is blocked."""
    if not (math.isfinite(pose.x) and math.isfinite(pose.y)):
        raise PlanningError(f"{label}: expected finite x and y, got ({pose.x}, {pose.y})")
    xmin, ymin, xmax, ymax = world.bounds
    if not (xmin <= pose.x <= xmax and ymin <= pose.y <= ymax):
        raise PlanningError(f"{label} ({pose.x:g}, {pose.y:g}) is outside the bounds {list(world.bounds)}")
    if not nearest_distance(world, np.array([[pose.x, pose.y]]), request.include_movable) >= checker.radius:
        what, distance = _nearest_thing(world, (pose.x, pose.y), request.include_movable)
        where = f"it is inside {what}" if distance < 0 else f"{what} is {distance * 1000:.1f} mm away"
        raise PlanningError(
            f"{label} ({pose.x:g}, {pose.y:g}) is in collision: {where}; the {request.robot.radius * 1000:.0f} mm "
            f"footprint radius plus {request.margin * 1000:g} mm margin need "
            f"{(checker.radius - _GUARD) * 1000:.1f} mm (with the motion-check allowance)"
        )


# --- OMPL set-up ---------------------------------------------------------------------------------


def _make_space(o: SimpleNamespace, space: str, box: tuple[float, float, float, float], turning_radius: float | None):
    """The OMPL state space, its x–y bounds the box of centres that the arena walls allow [m]."""
    if space == "plane":
        state_space = o.ob.RealVectorStateSpace(2)
    elif space == "se2":
        state_space = o.ob.SE2StateSpace()
    elif space == "dubins":
        state_space = o.ob.DubinsStateSpace(turning_radius)
    else:
        state_space = o.ob.ReedsSheppStateSpace(turning_radius)
    bounds = o.ob.RealVectorBounds(2)
    bounds.setLow(0, box[0])
    bounds.setLow(1, box[1])
    bounds.setHigh(0, box[2])
    bounds.setHigh(1, box[3])
    state_space.setBounds(bounds)
    return state_space


def _set_state(state, space: str, pose: Pose) -> None:
    if space == "plane":
        state[0] = pose.x
        state[1] = pose.y
    else:
        state.setXY(pose.x, pose.y)
        state.setYaw(pose.theta)


def _read_states(path, space: str) -> np.ndarray:
    """N×3 (x, y, yaw) of an OMPL geometric path; yaw is NaN in the plane."""
    states = path.getStates()
    if space == "plane":
        rows = [(s[0], s[1], math.nan) for s in states]
    else:
        rows = [(s.getX(), s.getY(), s.getYaw()) for s in states]
    return np.array(rows, dtype=float).reshape(-1, 3)


def _make_planner(o: SimpleNamespace, name: str, si):
    og = o.og
    kinds = {"RRTConnect": og.RRTConnect, "RRT": og.RRT, "RRTstar": og.RRTstar,
             "InformedRRTstar": og.InformedRRTstar, "BITstar": og.BITstar, "PRMstar": og.PRMstar}
    return kinds[name](si)


def _sample_graph_planner(o: SimpleNamespace, si, samples: int):
    """OMPL's bidirectional FMT* over ``samples`` seeded samples, no extra batches when it fails."""
    planner = o.og.BFMT(si)
    planner.setNumSamples(samples)
    planner.setExtendedFMT(False)  # a failure ends the pass (bounded work) instead of sampling on
    return planner


def _pass_termination(o: SimpleNamespace, samples: int):
    """BFMT ends by itself once its samples are used up; this count (asks, not seconds) only backs that up."""
    asked = itertools.count(1)
    budget = 4 * samples + 1000
    return o.ob.PlannerTerminationCondition(lambda: next(asked) > budget)


def pass_samples(world: World, include_movable: bool = True) -> int:
    """Samples [count] of the optimizing pass: ``PASS_SAMPLES`` plus one per obstacle, so that the
    sample graph threads the gaps of a crowded arena as finely as those of a small course."""
    return PASS_SAMPLES + len(_obstacle_table(world, include_movable).obstacles)


@functools.cache
def _walking_validator_class() -> type:
    """An OMPL MotionValidator whose checkMotion is a Python callable on the two states."""

    class WalkingMotionValidator(_ompl().ob.MotionValidator):
        def __init__(self, si, check: Callable[[object, object], bool]):
            super().__init__(si)
            self.check = check

        def checkMotion(self, s1, s2, *last_valid) -> bool:
            return self.check(s1, s2)

    return WalkingMotionValidator


def _validity_callbacks(checker: FootprintChecker, space: str, tick: Callable[[], int]):
    """(state checker, motion checker) reading x, y from OMPL states of ``space``."""
    test = _point_test(checker, tick)
    walk = _segment_walker(checker, tick)
    if space == "plane":
        return (lambda s: test(s[0], s[1])), (lambda s1, s2: walk(s1[0], s1[1], s2[0], s2[1]))
    return ((lambda s: test(s.getX(), s.getY())),
            (lambda s1, s2: walk(s1.getX(), s1.getY(), s2.getX(), s2.getY())))


def _termination(o: SimpleNamespace, planner, request: _Request):
    """An iteration-counting termination condition (or'ed with the time limit), or None: time only.

    Iterations are the planner's own count where it reports one (RRTstar, InformedRRTstar,
    BITstar), else the times the planner asked whether to stop (once per iteration). PRMstar
    always gets None: it must use OMPL's built-in timer (a Python condition deadlocks it).
    """
    if request.iterations is None:
        return None
    budget = request.iterations
    if hasattr(planner, "numIterations"):
        def done() -> bool:
            return planner.numIterations() >= budget
    else:
        asked = itertools.count(1)

        def done() -> bool:
            return next(asked) > budget
    ptc = o.ob.PlannerTerminationCondition(done)
    if request.time_limit is not None:
        ptc = o.ob.plannerOrTerminationCondition(ptc, o.ob.timedPlannerTerminationCondition(request.time_limit))
    return ptc


def _simplify(o: SimpleNamespace, si, path, space: str) -> None:
    """A fixed sequence of OMPL's seeded shortcut steps (no timer, no B-spline): reproducible, few vertices."""
    simplifier = o.og.PathSimplifier(si)
    simplifier.reduceVertices(path)
    if space in ("plane", "se2"):  # straight interpolation: shortcuts may start and end mid-segment
        simplifier.partialShortcutPath(path, 300, 100, 1.0)  # long shortcuts first...
        simplifier.partialShortcutPath(path, 300, 100, 0.1)  # ...then tighten the corners
    simplifier.reduceVertices(path)
    simplifier.collapseCloseVertices(path)


@dataclass(frozen=True)
class _Outcome:
    """What :func:`_solve` brings back from OMPL: numpy only, no OMPL object outlives the call."""

    solved: bool
    direct: bool  # the direct motion from start to goal was clear: no search needed
    states: np.ndarray  # N×3 (x, y, yaw), the path's vertices
    curve: np.ndarray | None  # M×3 points along car-like curves
    length: float  # [m]
    time: float  # [s] search + simplification
    setup_time: float  # [s]
    refined_from: float = math.nan  # [m] the first solution's length when the optimizing pass's path replaced it
    pass_samples: int = 0  # samples of the optimizing pass, when it ran


def _solve(o: SimpleNamespace, request: _Request, checker: FootprintChecker, tick: Callable[[], int],
           t_setup: float, attempt: int = 0, samples: int = 0) -> _Outcome:
    """Set up OMPL, solve, simplify and read the path out; ``attempt`` k > 0 draws other random numbers.
    ``samples`` > 0: the optimizing pass, a BFMT search over that many samples, instead of the request's planner."""
    space = request.space
    car = space in _CAR_SPACES
    # before any OMPL object draws its seed; OMPL ignores seed 0
    o.ou.RNG.setSeed((request.seed + attempt * 7_919_111) % (2**31 - 1) + 1)
    state_space = _make_space(o, space, checker.box, request.turning_radius)
    setup = o.og.SimpleSetup(state_space)
    state_check, motion_check = _validity_callbacks(checker, space, tick)
    setup.setStateValidityChecker(state_check)
    si = setup.getSpaceInformation()
    if car:  # OMPL walks the curves in steps of `resolution`, testing each state against `radius`
        state_space.setup()
        state_space.setLongestValidSegmentFraction(request.resolution / state_space.getMaximumExtent())
    else:
        si.setMotionValidator(_walking_validator_class()(si, motion_check))
    start_state, goal_state = state_space.allocState(), state_space.allocState()
    _set_state(start_state, space, request.start)
    _set_state(goal_state, space, request.goal)
    setup.setStartAndGoalStates(start_state, goal_state)
    setup.setOptimizationObjective(o.ob.PathLengthOptimizationObjective(si))
    planner = _make_planner(o, request.planner, si) if not samples else _sample_graph_planner(o, si, samples)
    setup.setPlanner(planner)
    setup.setup()
    ptc = _termination(o, planner, request) if not samples else _pass_termination(o, samples)
    setup_time = _time.perf_counter() - t_setup

    t0 = _time.perf_counter()
    direct = si.checkMotion(start_state, goal_state)  # then it is the shortest path in every space
    if direct:
        path = o.og.PathGeometric(si, start_state, goal_state)
    else:
        if ptc is None:
            setup.solve(float(request.time_limit))
        else:
            setup.solve(ptc)
        path = o.og.PathGeometric(setup.getSolutionPath()) if setup.haveExactSolutionPath() else None
    solved = path is not None
    states, curve, length = np.zeros((0, 3)), None, math.nan
    if solved:
        if request.simplify and not direct:
            _simplify(o, si, path, space)
        states = _read_states(path, space)
        if car:
            length = float(path.length())  # Dubins and Reeds–Shepp distances are arc lengths [m]
            path.interpolate(max(2, math.ceil(length / _CURVE_STEP) + 1))
            curve = _read_states(path, space)
        else:
            length = polyline_length(states[:, :2])
    return _Outcome(solved, direct, states, curve, length, _time.perf_counter() - t0, setup_time)


# --- paths and waypoints -------------------------------------------------------------------------


def dense_points(path: np.ndarray, step: float = _DENSE_STEP) -> np.ndarray:
    """Points [m] along a polyline (N×2) at most ``step`` [m] apart, its vertices included."""
    path = np.asarray(path, dtype=float)[:, :2]
    if len(path) < 2:
        return path.copy()
    pieces = []
    for a, b in zip(path[:-1], path[1:]):
        n = max(1, math.ceil(math.dist(a, b) / step))
        pieces.append(a + (np.arange(n)[:, None] / n) * (b - a))
    pieces.append(path[-1:])
    return np.vstack(pieces)


def polyline_length(path: np.ndarray) -> float:
    """Length [m] of a polyline (N×2)."""
    path = np.asarray(path, dtype=float)
    if len(path) < 2:
        return 0.0
    return float(np.hypot(*np.diff(path[:, :2], axis=0).T).sum())


_BLOCK = 1024  # points per block of nearest_distance's pruning
_PAIR_CHUNK = 2048  # (block, disc) pairs evaluated at once


def nearest_distance(world: World, points: np.ndarray, include_movable: bool = True) -> float:
    """min over N points (N×2 [m]) of ``World.clearance``: the same exact value.

    The points are cut into blocks of consecutive points (a path's samples: small boxes); an
    obstacle is evaluated on a block only when the distance between their bounding boxes (a lower
    bound) could beat the best so far, nearest pairs first, so far obstacles cost nothing.
    """
    points = np.atleast_2d(np.asarray(points, dtype=float))
    xmin, ymin, xmax, ymax = world.bounds
    best = float(np.minimum.reduce([points[:, 0] - xmin, xmax - points[:, 0],
                                    points[:, 1] - ymin, ymax - points[:, 1]]).min())
    table = _obstacle_table(world, include_movable)
    if not len(table.obstacles):
        return best
    nb = math.ceil(len(points) / _BLOCK)
    padded = np.concatenate([points, np.repeat(points[-1:], nb * _BLOCK - len(points), axis=0)])
    blocks = padded.reshape(nb, _BLOCK, 2)
    lo, hi = blocks.min(axis=1), blocks.max(axis=1)
    rows = max(1, 4_000_000 // len(table.obstacles))  # keep the gap matrix small
    pairs_b, pairs_k, pairs_gap = [], [], []
    for b0 in range(0, nb, rows):
        gaps = _box_gaps(lo[b0:b0 + rows], hi[b0:b0 + rows], table.extents)
        bb, kk = np.nonzero((gaps < best) | (gaps <= 0.0))  # inside an extent: maybe inside the obstacle
        pairs_b.append(bb + b0)
        pairs_k.append(kk)
        pairs_gap.append(gaps[bb, kk])
    pb, pk, pg = (np.concatenate(a) for a in (pairs_b, pairs_k, pairs_gap))
    order = np.argsort(pg, kind="stable")
    pb, pk, pg = pb[order], pk[order], pg[order]
    circle = table.is_circle[pk]
    cb, ck, cg = pb[circle], pk[circle], pg[circle]
    for s in range(0, len(cb), _PAIR_CHUNK):  # discs, vectorised: the same arithmetic as signed_distance
        g = cg[s:s + _PAIR_CHUNK]
        keep = (g < best) | (g <= 0.0)
        b, k = cb[s:s + _PAIR_CHUNK][keep], ck[s:s + _PAIR_CHUNK][keep]
        if len(b):
            pts, centers = blocks[b], table.centers[k]
            d = np.hypot(pts[:, :, 0] - centers[:, None, 0], pts[:, :, 1] - centers[:, None, 1]) - table.radii[k][:, None]
            best = min(best, float(d.min()))
    for b, k, gap in zip(pb[~circle].tolist(), pk[~circle].tolist(), pg[~circle].tolist()):
        if gap < best or gap <= 0.0:
            best = min(best, float(table.obstacles[k].signed_distance(blocks[b]).min()))
    return best


def waypoints_from_states(states: np.ndarray, goal: Pose, headings: str = "path") -> tuple[Pose, ...]:
    """Waypoints after the start (N×3 x, y, yaw [m, rad] → Poses), ending in ``goal``.

    ``headings`` "path": each waypoint faces along the leg that leaves it; "state": the state's
    own yaw (car-like spaces). Repeated points are dropped.
    """
    xy = np.asarray(states, dtype=float).reshape(-1, 3)
    keep = [0]
    for i in range(1, len(xy)):
        if math.dist(xy[i, :2], xy[keep[-1], :2]) > 1e-9:
            keep.append(i)
    xy = xy[keep]
    result: list[Pose] = []
    for i in range(1, len(xy) - 1):
        if headings == "state":
            theta = wrap_angle(float(xy[i, 2]))
        else:
            theta = math.atan2(xy[i + 1, 1] - xy[i, 1], xy[i + 1, 0] - xy[i, 0])
        result.append(Pose(float(xy[i, 0]), float(xy[i, 1]), theta))
    result.append(Pose(float(goal.x), float(goal.y), wrap_angle(goal.theta)))
    return tuple(result)


def _limits(time_limit: float | None, iterations: int | None) -> str:
    """E.g. "4000 iterations or 1 s"."""
    return " or ".join(([f"{iterations} iterations"] if iterations is not None else [])
                       + ([f"{time_limit:g} s"] if time_limit is not None else []))


def describe_stop(planner: str, time_limit: float | None, iterations: int | None) -> str:
    """The stop rule in words, e.g. "first solution (at most 20000 iterations)" or "4000 iterations"."""
    limits = _limits(time_limit, iterations)
    if planner in OPTIMISING:
        return limits
    return f"first solution (at most {limits})" if limits else "first solution"


def _fmt_time(seconds: float) -> str:
    return f"{seconds * 1000:.1f} ms" if seconds < 1.0 else f"{seconds:.2f} s"


# --- the entry point -----------------------------------------------------------------------------


def plan(
    world: World,
    robot: Robot | str | None = None,
    start: Pose | Sequence[float] | None = None,
    goal: Pose | Sequence[float] | None = None,
    planner: str = "RRTConnect",
    space: str = "plane",
    seed: int = 0,
    time_limit: float | None = None,
    iterations: int | None = None,
    margin: float | None = None,
    simplify: bool = True,
    include_movable: bool | None = None,
    resolution: float = DEFAULT_RESOLUTION,
    turning_radius: float | None = None,
) -> PlanResult:
    """Plan a collision-free path from ``start`` to ``goal`` (default: the world's) with OMPL.

    ``robot``: a Robot or preset name (default: the world's). ``planner``: a name from
    :data:`PLANNERS` (case-insensitive; "RRT*" style accepted). ``space``: "plane" (x, y; the robot
    turns in place), "se2", "dubins" or "reedsshepp" (car-like, ``turning_radius`` [m], default
    three footprint radii). Stop: ``time_limit`` [s] and/or ``iterations``, whichever comes
    first; with neither, :data:`DEFAULT_ITERATIONS` (PRMstar: :data:`DEFAULT_PRM_TIME`; it takes
    a time limit only). ``margin`` [m] (default ``world.settings.safety_margin``) is kept beyond
    the footprint; movable boxes are obstacles unless ``include_movable`` is False (default: they
    are, unless the world's ``plan_through_boxes`` setting says the robot pushes them).
    ``resolution`` [m]: the longest step between tested points of a motion near obstacles.
    ``seed`` ≥ 0 fixes OMPL's random numbers (see the module notes on reproducibility).
    ``simplify``: shortcut the path (a fixed, seeded sequence of OMPL steps) and, for RRTConnect
    and RRT in the plane without a time limit, run the optimizing pass (a seeded BFMT* search,
    see the module notes) and keep its path when shorter (``PlanResult.refined_from``).

    Returns a :class:`PlanResult`; "no path" is a result, not an exception. Raises
    :class:`PlanningError` for an unknown planner or space, a bad argument, or a start or goal
    outside the bounds or in collision.
    """
    if include_movable is None:
        include_movable = not world.settings.plan_through_boxes
    request = _validate(world, robot, start, goal, planner, space, seed, time_limit, iterations, margin,
                        simplify, include_movable, resolution, turning_radius)
    t_setup = _time.perf_counter()
    checker = footprint_checker(world, request.clearance, request.include_movable, request.resolution,
                                request.turning_radius)
    for label, pose in (("start", request.start), ("goal", request.goal)):
        _check_endpoint(world, label, pose, request, checker)
    if not connected(checker, request.start, request.goal):
        return _unsolvable(request, _time.perf_counter() - t_setup)
    tick = itertools.count().__next__
    outcome = _solve(_ompl(), request, checker, tick, t_setup)
    outcome, refined = _optimizing_pass(world, request, checker, tick, outcome)
    peeks = 0
    if not refined:
        outcome, peeks = _restarts(request, checker, tick, outcome)
    return _result(world, request, outcome, tick() - peeks)


def _first_solution_only(request: _Request, first: _Outcome) -> bool:
    """RRTConnect or RRT stopped at a first solution found by a search (no time limit)."""
    return (first.solved and not first.direct and request.planner not in OPTIMISING
            and request.planner != "PRMstar" and request.time_limit is None)


def _optimizing_pass(world: World, request: _Request, checker: FootprintChecker, tick: Callable[[], int],
                     first: _Outcome) -> tuple[_Outcome, bool]:
    """In the plane, with ``simplify``: a seeded BFMT search (:func:`pass_samples` samples), its
    simplified path kept when shorter than the first solution's. Returns the outcome and whether
    the pass ran and found a path (False: the restarts take over)."""
    if not (_first_solution_only(request, first) and request.space == "plane" and request.simplify):
        return first, False
    samples = pass_samples(world, request.include_movable)
    again = _solve(_ompl(), request, checker, tick, _time.perf_counter(), RESTARTS, samples)
    spent = dict(time=first.time + again.time, pass_samples=samples)
    if not again.solved:
        return dataclasses.replace(first, **spent), False
    if again.length < first.length:
        return dataclasses.replace(again, setup_time=first.setup_time, refined_from=first.length, **spent), True
    return dataclasses.replace(first, **spent), True


def _restarts(request: _Request, checker: FootprintChecker, tick: Callable[[], int],
              first: _Outcome) -> tuple[_Outcome, int]:
    """Keep the shortest of up to RESTARTS first solutions (RRTConnect and RRT without a time
    limit), each from other random numbers, while the validity checks spent stay under
    RESTART_CHECKS: small worlds get the best of several homotopy classes, big ones one search.
    Returns the outcome and how many times the check counter was read (each read counts one)."""
    if not _first_solution_only(request, first):
        return first, 0
    best, spent, peeks = first, first.time, 0
    for attempt in range(1, RESTARTS):
        peeks += 1
        if tick() >= RESTART_CHECKS:  # the count so far (reads included)
            break
        again = _solve(_ompl(), request, checker, tick, _time.perf_counter(), attempt)
        spent += again.time
        if again.solved and again.length < best.length:
            best = again
    return dataclasses.replace(best, time=spent, setup_time=first.setup_time), peeks


def _common(request: _Request, time: float, checks: int, setup_time: float, samples: int = 0) -> dict:
    name = request.planner
    stop = describe_stop(name, request.time_limit, request.iterations)
    return dict(
        planner=name, space=request.space, time=time, checks=checks, seed=request.seed, margin=request.margin,
        clearance=request.clearance, stop=stop + (f", then a BFMT* pass of {samples} samples" if samples else ""),
        reproducible=name in REPRODUCIBLE and (request.time_limit is None or name not in OPTIMISING),
        setup_time=setup_time,
    )


def _unsolvable(request: _Request, setup_time: float) -> PlanResult:
    message = (f"no path exists: start and goal are in separate free regions for a "
               f"{request.clearance * 1000:.0f} mm clearance ({request.robot.radius * 1000:.0f} mm footprint "
               f"radius + {request.margin * 1000:g} mm margin)")
    return PlanResult(solved=False, path=np.zeros((0, 2)), waypoints=(), length=math.nan, min_clearance=math.nan,
                      message=message, proven_unsolvable=True, **_common(request, 0.0, 0, setup_time))


def _result(world: World, request: _Request, outcome: _Outcome, checks: int) -> PlanResult:
    name = request.planner
    common = _common(request, outcome.time, checks, outcome.setup_time, outcome.pass_samples)
    if not outcome.solved:
        message = (f"no path found within {_limits(request.time_limit, request.iterations)} by {name} "
                   f"({_fmt_time(outcome.time)} used, {checks} validity checks)")
        return PlanResult(solved=False, path=np.zeros((0, 2)), waypoints=(), length=math.nan,
                          min_clearance=math.nan, message=message, **common)
    car = outcome.curve is not None
    curve = np.ascontiguousarray((outcome.curve if car else outcome.states)[:, :2], dtype=float)
    samples = dense_points(curve, _DENSE_STEP)
    min_clearance = nearest_distance(world, samples, request.include_movable) - request.robot.radius
    waypoints = waypoints_from_states(outcome.states, request.goal, "state" if car else "path")
    n = len(waypoints)
    if math.isnan(outcome.refined_from):
        found = f"{name} found a {outcome.length:.2f} m path"
    else:  # millimetres when centimetres would show two equal lengths
        digits = 2 if round(outcome.refined_from, 2) != round(outcome.length, 2) else 3
        found = (f"{name} found a {outcome.refined_from:.{digits}f} m path, a BFMT* pass a "
                 f"{outcome.length:.{digits}f} m one")
    message = (f"{found} with {n} waypoint{'s' if n != 1 else ''} in {_fmt_time(outcome.time)} ({checks} validity checks)"
               + (": the direct motion is clear" if outcome.direct else ""))
    return PlanResult(solved=True, path=curve, waypoints=waypoints, length=outcome.length,
                      min_clearance=min_clearance, message=message, refined_from=outcome.refined_from, **common)
