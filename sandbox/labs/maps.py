"""Lab 6's runs: the student's grid searches on a course's occupancy grid, then the result driven.

One run of a ``map`` course asks the student's file, with plain data only: ``dijkstra`` and
``astar`` from the start cell to the goal cell (each that the lab names), ``smooth`` of the
grader's own optimal path (so smoothing is judged on its own), and ``smooth`` of the student's
A* path, whose cells' centres the reference waypoint follower (lab 4's) then drives in the
physics. Everything the checks judge is kept in :class:`MapAnswers`, beside the grader's own
picture of the course (:func:`map_course`): the occupancy grid the student gets (grown by the
footprint plus the world's safety margin, 1 cm cells), which cells lie inside an obstacle (to
tell the grown band apart), the 8-connected optimum (:func:`sandbox.gridsearch.grid_optimum`)
and the any-angle yardstick, the visibility-graph shortest path for a disc of the inflation
radius (:mod:`sandbox.planning_reference`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import lru_cache
from typing import Any, Mapping

import numpy as np

from ..controllers.waypoints import WaypointFollower
from ..geometry import Pose
from ..gridsearch import GridPath, grid_optimum, path_length, reachable_cells
from ..occupancy import DEFAULT_RESOLUTION, OccupancyGrid, occupancy_grid
from ..runner import run_controller
from ..sim import Simulation
from ..world import World
from .spec import Course, CourseSet, Lab, LabError
from .student import call_failure, missing_message

__all__ = ["SEARCHES", "SEARCH_SHAPE", "MapAnswers", "MapCourse", "MapOutcome", "SearchAnswer", "map_course", "map_run", "read_cells",
           "read_search", "waypoints_of"]

SEARCHES = ("astar", "dijkstra")  # the search whose path is driven: the first that gives one


@dataclass(frozen=True, eq=False)
class MapCourse:
    """What the grader knows about one course."""

    world: World
    grid: OccupancyGrid  # what the student gets
    inside: np.ndarray  # rows × cols: True where a cell's centre is inside an obstacle (not grown)
    start: tuple[int, int]
    goal: tuple[int, int]
    optimum: GridPath  # the 8-connected optimum [cells]
    reachable: int  # free cells an 8-connected search from the start can reach
    yardstick: float  # [m] any-angle shortest path for a disc of the inflation radius (inf: none)

    @property
    def solvable(self) -> bool:
        return self.optimum.found

    @property
    def rows(self) -> list[list[bool]]:
        return self.grid.rows()


@lru_cache(maxsize=16)
def map_course(world: World, resolution: float = DEFAULT_RESOLUTION) -> MapCourse:
    """The grader's picture of a course (cached per world)."""
    from ..planning_reference import shortest_path

    grid = occupancy_grid(world, resolution=resolution)
    start, goal = grid.cell_of((world.start.x, world.start.y)), grid.cell_of((world.goal.x, world.goal.y))
    optimum = grid_optimum(grid.blocked, start, goal)
    yardstick = (shortest_path(world, grid.inflation, include_movable=grid.include_movable).length
                 if optimum.found else math.inf)
    return MapCourse(world, grid, _inside_obstacles(world, grid), start, goal, optimum,
                     reachable_cells(grid.blocked, start), yardstick)


def _inside_obstacles(world: World, grid: OccupancyGrid) -> np.ndarray:
    """Cells whose centre is inside an obstacle (the arena walls lie outside the grid)."""
    rows, cols = grid.shape
    centres = grid.centres(np.argwhere(np.ones((rows, cols), dtype=bool)))
    distance = np.full(len(centres), np.inf)
    for obstacle in world.obstacles:
        if grid.include_movable or not obstacle.movable:
            distance = np.minimum(distance, obstacle.signed_distance(centres))
    inside = (distance < 0.0).reshape(rows, cols)
    inside.setflags(write=False)
    return inside


# --- reading the student's answers ---------------------------------------------------------------


def read_cells(value: Any) -> tuple[tuple[int, int], ...] | None:
    """A list of [row, col] pairs of whole numbers → tuple of cells; None when it is not one."""
    if not isinstance(value, list) or not value:
        return None
    cells = []
    for item in value:
        if not isinstance(item, list) or len(item) != 2:
            return None
        if not all(isinstance(v, int) and not isinstance(v, bool) for v in item):
            if all(isinstance(v, float) and v.is_integer() for v in item):
                item = [int(v) for v in item]
            else:
                return None
        cells.append((item[0], item[1]))
    return tuple(cells)


@dataclass(frozen=True)
class SearchAnswer:
    """What ``dijkstra`` or ``astar`` returned on one course. ``error``: why it is unusable."""

    cells: tuple[tuple[int, int], ...] | None
    expanded: int | None
    error: str | None = None

    @property
    def ok(self) -> bool:
        return self.error is None


SEARCH_SHAPE = "expected (cells, expanded): a list of [row, col] cells (or None) and a whole number of cells expanded"


def read_search(name: str, value: Any) -> SearchAnswer:
    """Check the shape of a search's return value (plain data)."""
    if not isinstance(value, list) or len(value) != 2:
        return SearchAnswer(None, None, f"{name} returned {_short(value)}: {SEARCH_SHAPE}")
    cells_value, expanded = value
    if isinstance(expanded, float) and expanded.is_integer():
        expanded = int(expanded)
    if isinstance(expanded, bool) or not isinstance(expanded, int) or expanded < 0:
        return SearchAnswer(None, None, f"{name} returned {_short(expanded)} as the number expanded: {SEARCH_SHAPE}")
    if cells_value is None:
        return SearchAnswer(None, expanded)
    cells = read_cells(cells_value)
    if cells is None:
        return SearchAnswer(None, expanded, f"{name} returned {_short(cells_value)} as the path: {SEARCH_SHAPE}")
    return SearchAnswer(cells, expanded)


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def waypoints_of(course: MapCourse, cells) -> list[tuple[float, float]]:
    """World points [m] to drive through: the cells' centres after the start cell; the last one is
    replaced by the goal itself."""
    points = [tuple(map(float, p)) for p in course.grid.centres(cells)[1:]]
    goal = course.world.goal
    if points:
        points[-1] = (goal.x, goal.y)
    else:
        points = [(goal.x, goal.y)]
    return points


@dataclass(frozen=True)
class MapAnswers:
    """What the student's functions returned on one course (errors are one-line messages)."""

    course: MapCourse
    searches: Mapping[str, SearchAnswer] = field(default_factory=dict)
    smoothed_optimum: tuple | None = None  # smooth(the grader's optimum path), as cells
    smooth_error: str | None = None
    driven_by: str = ""  # the search whose smoothed path was driven
    driven: tuple | None = None  # the smoothed path that was driven, as cells
    drive_error: str | None = None  # why nothing was driven


def _call(submission, name: str, *args) -> tuple[Any, str | None]:
    if not submission.has(name):
        return None, missing_message(submission, name)
    result = submission.call(name, *args)
    if not result.ok:
        return None, str(call_failure(submission, name, result))
    return result.value, None


def _smooth(submission, cells, rows) -> tuple[tuple | None, str | None]:
    value, error = _call(submission, "smooth", [list(c) for c in cells], rows)
    if error:
        return None, error
    smoothed = read_cells(value)
    if smoothed is None:
        return None, f"smooth returned {value!r:.40}: expected a list of [row, col] cells"
    return smoothed, None


@dataclass(frozen=True)
class MapOutcome:
    """What :func:`map_run` gives the run record: the drive (None when nothing could be driven),
    the error that stopped it, the waypoints driven and the answers."""

    result: Any
    error: str | None
    waypoints: tuple[Pose, ...]
    answers: MapAnswers


def map_run(lab: Lab, course: Course, course_set: CourseSet, submission, seed: int, tick_hook, strict: bool
            ) -> MapOutcome:
    """Ask the student's searches and smoothing on one course, and drive the smoothed A* path.

    ``tick_hook(sim, obs, command, follower, waypoints)`` is called after every tick of the drive
    (None: no hook)."""
    grid_course = map_course(course.world, course_set.resolution)
    rows = grid_course.rows
    start, goal = list(grid_course.start), list(grid_course.goal)
    searches: dict[str, SearchAnswer] = {}
    for name in ("dijkstra", "astar"):
        if name in lab.functions:
            value, error = _call(submission, name, rows, start, goal)
            searches[name] = SearchAnswer(None, None, error) if error else read_search(name, value)
    smoothed_optimum, smooth_error = None, None
    if "smooth" in lab.functions and grid_course.solvable:
        smoothed_optimum, smooth_error = _smooth(submission, grid_course.optimum.cells, rows)
    answers = MapAnswers(grid_course, searches, smoothed_optimum, smooth_error)

    driven_by = next((n for n in SEARCHES if n in searches and searches[n].ok and searches[n].cells), "")
    if not grid_course.solvable or not driven_by:
        problem = (f"no path to drive on {course.label}" if not grid_course.solvable else
                   "; ".join(a.error or f"{n} found no path" for n, a in searches.items()) or "no search to run")
        if strict and grid_course.solvable:
            raise LabError(problem)
        return MapOutcome(None, None if not grid_course.solvable else problem, (),
                          replace(answers, drive_error=problem))
    raw = searches[driven_by].cells
    driven, error = _smooth(submission, raw, rows) if "smooth" in lab.functions else (raw, None)
    if error:
        if strict:
            raise LabError(error)
        return MapOutcome(None, error, (), replace(answers, driven_by=driven_by, drive_error=error))
    goal_pose = course.goal
    points = waypoints_of(grid_course, driven)
    waypoints = [Pose(x, y, math.nan) for x, y in points[:-1]] + [goal_pose]
    follower = WaypointFollower(course.robot, waypoints, course.start)
    sim = Simulation(course.world, encoder_noise=course_set.encoder_noise)

    pos_tol, head_tol = course_set.tolerances_for(course)
    meta = {"lab": lab.number, "course": course.label, "true_pose": True,
            "waypoints": [[w.x, w.y, w.theta] for w in waypoints],
            "plan_path": [[course.start.x, course.start.y]] + [list(p) for p in points]}
    result = run_controller(course.world, follower, seed=seed, time_limit=course_set.time_limit_for(course),
                            position_tolerance=pos_tol, heading_tolerance=head_tol, sim=sim,
                            on_tick=None if tick_hook is None else
                            lambda obs, command, ctrl: tick_hook(sim, obs, command, ctrl, len(waypoints)), meta=meta)
    lengths = "; ".join(_describe(n, a, grid_course) for n, a in searches.items())
    message = (f"{lengths}; smoothed {driven_by}: {len(driven)} cells; the reference follower "
               f"{result.message[0].lower()}{result.message[1:]}")
    return MapOutcome(replace(result, message=message), None, tuple(waypoints),
                      replace(answers, driven_by=driven_by, driven=driven))


def _describe(name: str, answer: SearchAnswer, course: MapCourse) -> str:
    if answer.error:
        return f"{name}: failed"
    if answer.cells is None:
        return f"{name}: no path ({answer.expanded} expanded)"
    metres = path_length(answer.cells) * course.grid.resolution
    return f"{name}: {len(answer.cells)} cells, {metres:.3f} m, {answer.expanded} expanded"

