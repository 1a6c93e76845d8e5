"""Lab 6's runs: the student's grid searches on a course's occupancy grid, then the result driven.

One run of a ``map`` course asks the student's file, with plain data only: ``dijkstra`` and
``astar`` from the start cell to the goal cell (each that the lab names), ``smooth`` of the
grader's own optimal path (so smoothing is judged on its own), and ``smooth`` of the student's
A* path, whose cells' centres the reference waypoint follower (lab 4's) then drives in the
physics. Everything the checks judge is kept in :class:`MapAnswers`.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field, replace
from typing import Any, Mapping

from ..geometry import Pose
from ..controllers.waypoints import WaypointFollower
from ..gridsearch import path_length
from ..grading.paths import MapCourse, SearchAnswer, map_course, read_cells, read_search, waypoints_of
from ..runner import run_controller
from ..sim import Simulation
from .runs import LabRun, _tick_info
from .spec import Course, CourseSet, Lab, LabError
from .student import call_failure, missing_message

__all__ = ["SEARCHES", "MapAnswers", "map_run"]

SEARCHES = ("astar", "dijkstra")  # the search whose path is driven: the first that gives one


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


def map_run(lab: Lab, course: Course, course_set: CourseSet, submission, seed: int, on_tick, strict: bool):
    """Ask the student's searches and smoothing on one course, and drive the smoothed A* path."""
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
        return LabRun(course, course_set, None, None if not grid_course.solvable else problem,
                      answers=replace(answers, drive_error=problem))
    raw = searches[driven_by].cells
    driven, error = _smooth(submission, raw, rows) if "smooth" in lab.functions else (raw, None)
    if error:
        if strict:
            raise LabError(error)
        return LabRun(course, course_set, None, error, answers=replace(answers, driven_by=driven_by, drive_error=error))
    goal_pose = course.goal
    points = waypoints_of(grid_course, driven)
    waypoints = [Pose(x, y, math.nan) for x, y in points[:-1]] + [goal_pose]
    follower = WaypointFollower(course.robot, waypoints, course.start)
    sim = Simulation(course.world, encoder_noise=course_set.encoder_noise)
    tick = itertools.count(1)

    def tick_hook(obs, command, ctrl) -> None:
        on_tick(_tick_info(sim, next(tick), command, ctrl.target, obs.bumped, waypoint=ctrl.index,
                           waypoints=len(waypoints)))

    pos_tol, head_tol = course_set.tolerances_for(course)
    meta = {"lab": lab.number, "course": course.label, "true_pose": True,
            "waypoints": [[w.x, w.y, w.theta] for w in waypoints],
            "plan_path": [[course.start.x, course.start.y]] + [list(p) for p in points]}
    result = run_controller(course.world, follower, seed=seed, time_limit=course_set.time_limit_for(course),
                            position_tolerance=pos_tol, heading_tolerance=head_tol, sim=sim,
                            on_tick=tick_hook if on_tick is not None else None, meta=meta)
    lengths = "; ".join(_describe(n, a, grid_course) for n, a in searches.items())
    message = (f"{lengths}; smoothed {driven_by}: {len(driven)} cells; the reference follower "
               f"{result.message[0].lower()}{result.message[1:]}")
    return LabRun(course, course_set, replace(result, message=message), waypoints=tuple(waypoints),
                  answers=replace(answers, driven_by=driven_by, driven=driven))


def _describe(name: str, answer: SearchAnswer, course: MapCourse) -> str:
    if answer.error:
        return f"{name}: failed"
    if answer.cells is None:
        return f"{name}: no path ({answer.expanded} expanded)"
    metres = path_length(answer.cells) * course.grid.resolution
    return f"{name}: {len(answer.cells)} cells, {metres:.3f} m, {answer.expanded} expanded"

