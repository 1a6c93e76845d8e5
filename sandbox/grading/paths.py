"""Lab 6's judgement: a student's grid paths checked on the grid, in the world and against optima.

The grader's own picture of each course (:func:`sandbox.labs.maps.map_course`: the grid the
student got, which cells lie inside an obstacle, the 8-connected optimum and the visibility-graph
yardstick) is what a student's answers are held against.

A raw path (``dijkstra``, ``astar``) is valid when it runs from the start cell to the goal cell
through free cells in 8-neighbour steps that never cut a blocked cell's corner, and — the
project's own validity check — its polyline through the cell centres keeps the footprint clear
(:meth:`sandbox.planning.FootprintChecker.motion_free`). A smoothed path is valid when every
segment has line of sight on the grid and passes the same world check. Wrong answers are
matched against the classic mistakes (:data:`MISTAKES`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..gridsearch import line_of_sight, path_length
from ..labs.maps import MapCourse, SearchAnswer

__all__ = ["DEFAULT_HINT", "MISTAKES", "SUMMARIES", "PathVerdict", "evaluate", "expansion_mistakes",
           "heuristic_mistakes", "judge_raw", "judge_smoothed"]

#: The classic mistakes of lab 6, by name: the hint a student gets when one is recognised.
MISTAKES: dict[str, str] = {
    "four_connected": ("the path only moves up, down, left and right, so it zig-zags (about 1.3× too long on a "
                       "diagonal): add the four diagonal moves, each costing √2 cells"),
    "inadmissible_heuristic": ("A* found a longer path than Dijkstra: its heuristic overestimates the remaining cost. "
                               "On an 8-connected grid use the octile distance max(Δr, Δc) + (√2 − 1)·min(Δr, Δc); "
                               "the Manhattan distance Δr + Δc overestimates every diagonal"),
    "not_inflated": ("the path runs through cells the grid marks blocked next to an obstacle: the grid is already "
                     "grown by the robot's footprint, so a True cell there is where the robot's body would touch — "
                     "treat every True cell as blocked"),
    "corner_cutting": ("a diagonal move squeezes between two blocked cells (through a wall's corner): allow a "
                       "diagonal only when both cells beside it are free"),
    "no_closed_set": ("cells are expanded more than once: keep a closed set and skip a cell taken from the queue "
                      "a second time (its first visit was already the cheapest)"),
    "smoothing_through_obstacle": ("a shortcut crosses a blocked cell: test the line of sight along the whole "
                                   "segment, cell by cell, not only at its ends"),
}

DEFAULT_HINT = ("the README's contract: dijkstra(grid, start, goal) and astar(grid, start, goal) return (cells, "
                "expanded) or (None, expanded); cells run from start to goal as [row, col] pairs")


# --- judging a path ----------------------------------------------------------------------------


@dataclass(frozen=True)
class PathVerdict:
    """A raw or smoothed path judged. ``problem`` is the first thing wrong ("" when valid)."""

    valid: bool
    problem: str
    length: float  # [m] of the polyline through the cell centres
    ratio: float  # length / the yardstick (optimum for raw paths, visibility graph for smoothed)
    mistakes: tuple[str, ...] = ()


def _ends(course: MapCourse, cells) -> str:
    if tuple(cells[0]) != course.start:
        return f"starts at {list(cells[0])}, not at the start cell {list(course.start)}"
    if tuple(cells[-1]) != course.goal:
        return f"ends at {list(cells[-1])}, not at the goal cell {list(course.goal)}"
    return ""


def _world_clear(course: MapCourse, cells) -> str:
    """The project's validity check on the polyline through the cell centres ("" when clear)."""
    from ..planning import footprint_checker

    world = course.world
    checker = footprint_checker(world, world.robot.radius, course.grid.include_movable)
    points = course.grid.centres(cells)
    for k, (a, b) in enumerate(zip(points[:-1], points[1:])):
        if not checker.motion_free(a, b):
            what, _ = world.nearest_obstacle(((a[0] + b[0]) / 2, (a[1] + b[1]) / 2))
            return (f"in the world the robot would touch {what} between {list(cells[k])} and {list(cells[k + 1])}")
    return ""


def judge_raw(course: MapCourse, cells) -> PathVerdict:
    """A search's path: valid on the grid and in the world, and how it compares with the optimum."""
    grid = course.grid
    resolution = grid.resolution
    length = path_length(cells) * resolution
    optimum = course.optimum.length * resolution
    ratio = length / optimum if optimum > 0 else (1.0 if length == 0 else math.inf)
    mistakes: list[str] = []
    problem = _ends(course, cells)
    rows, cols = grid.shape
    steps = list(zip(cells[:-1], cells[1:]))
    outside = [c for c in cells if not (0 <= c[0] < rows and 0 <= c[1] < cols)]
    if not problem and outside:
        problem = f"cell {list(outside[0])} is outside the {rows} × {cols} grid"
    if not problem:
        jumps = [(a, b) for a, b in steps if max(abs(a[0] - b[0]), abs(a[1] - b[1])) != 1]
        if jumps:
            a, b = jumps[0]
            problem = f"{list(a)} → {list(b)} is not a step to one of the 8 neighbouring cells"
    if not problem:
        blocked = [c for c in cells if grid.blocked[c]]
        if blocked:
            band = [c for c in blocked if not course.inside[c]]
            problem = f"cell {list(blocked[0])} is blocked ({len(blocked)} blocked cells on the path)"
            if len(band) == len(blocked):
                mistakes.append("not_inflated")
    if not problem:
        cuts = [(a, b) for a, b in steps if a[0] != b[0] and a[1] != b[1]
                and (grid.blocked[a[0], b[1]] or grid.blocked[b[0], a[1]])]
        if cuts:
            a, b = cuts[0]
            problem = f"the diagonal {list(a)} → {list(b)} cuts the corner of a blocked cell ({len(cuts)} such moves)"
            mistakes.append("corner_cutting")
    if not problem:
        problem = _world_clear(course, cells)
    if steps and all(a[0] == b[0] or a[1] == b[1] for a, b in steps) and ratio > 1.01 and not outside:
        mistakes.append("four_connected")
    return PathVerdict(not problem, problem, length, ratio, tuple(mistakes))


def judge_smoothed(course: MapCourse, raw, smoothed) -> PathVerdict:
    """A smoothed path: fewer cells than ``raw``, same ends, line of sight on every segment, clear in
    the world; its ratio is to the visibility-graph yardstick."""
    grid = course.grid
    length = path_length(smoothed) * grid.resolution
    ratio = length / course.yardstick if course.yardstick > 0 else math.inf
    problem = _ends(course, smoothed)
    mistakes: list[str] = []
    rows, cols = grid.shape
    if not problem and len(smoothed) >= len(raw):
        problem = f"{len(smoothed)} cells, not fewer than the {len(raw)} of the path it was given"
    if not problem:
        outside = [c for c in smoothed if not (0 <= c[0] < rows and 0 <= c[1] < cols)]
        if outside:
            problem = f"cell {list(outside[0])} is outside the {rows} × {cols} grid"
    if not problem:
        hidden = [(a, b) for a, b in zip(smoothed[:-1], smoothed[1:]) if not line_of_sight(grid.blocked, a, b)]
        if hidden:
            a, b = hidden[0]
            problem = f"the segment {list(a)} → {list(b)} crosses blocked cells ({len(hidden)} such segments)"
            mistakes.append("smoothing_through_obstacle")
    if not problem:
        problem = _world_clear(course, smoothed)
    return PathVerdict(not problem, problem, length, ratio, tuple(mistakes))


def expansion_mistakes(course: MapCourse, answer: SearchAnswer) -> tuple[str, ...]:
    """More cells expanded than can be reached: the same cells expanded again (no closed set)."""
    if answer.expanded is not None and answer.expanded > course.reachable:
        return ("no_closed_set",)
    return ()


def heuristic_mistakes(dijkstra: PathVerdict | None, astar: PathVerdict | None) -> tuple[str, ...]:
    """A* valid but longer than the optimum while Dijkstra is not: the heuristic overestimates."""
    if astar is None or not astar.valid or astar.ratio <= 1.01 or "four_connected" in astar.mistakes:
        return ()
    if dijkstra is not None and dijkstra.valid and dijkstra.ratio > 1.01:
        return ()
    return ("inadmissible_heuristic",)


# --- the checks ----------------------------------------------------------------------------------


def _search_failure(name: str, answer: SearchAnswer, signatures) -> tuple[str, str]:
    """(text, hint) for a search that did not give a usable answer."""
    from .function_checks import signature, text_hint

    return answer.error or "", text_hint(answer.error or "", signature(name, signatures))


def evaluate(spec, run, submission, signatures=None) -> tuple[bool, str, str | None, str]:
    """Lab 6's judgement of one course for a test: (passed, text, hint, mistake)."""
    label = run.course.label
    answers = run.answers
    if answers is None:
        return False, f"{label}: {run.error}", DEFAULT_HINT, ""
    course = answers.course
    check = spec.check
    if check == "drive":
        if run.result is None:
            from .function_checks import text_hint

            problem = answers.drive_error or run.error or ""
            return False, f"{label}: nothing to drive ({problem})", text_hint(problem, DEFAULT_HINT), ""
        result = run.result
        ok = result.reached and result.collisions == 0
        hint = None if ok else ("the follower could not drive your path cleanly: check that smooth keeps every leg in "
                                "sight of free cells (the smooth test shows which one)")
        return ok, f"{label}: {result.message}", hint, ""
    if check == "smoothing":
        if answers.smooth_error:
            from .function_checks import signature, text_hint

            return False, f"{label}: {answers.smooth_error}", text_hint(answers.smooth_error,
                                                                        signature("smooth", signatures)), ""
        verdict = judge_smoothed(course, course.optimum.cells, answers.smoothed_optimum)
        ok = verdict.valid and verdict.ratio <= spec.max_ratio
        raw = len(course.optimum.cells)
        text = (f"{label}: {raw} → {len(answers.smoothed_optimum)} cells, {verdict.length:.3f} m = {verdict.ratio:.3f}× "
                f"the shortest path's {course.yardstick:.3f} m (allowed {spec.max_ratio:g}×)")
        if not verdict.valid:
            text += f"; {verdict.problem}"
        mistake = verdict.mistakes[0] if verdict.mistakes else ""
        hint = None if ok else (MISTAKES[mistake] if mistake else
                                ("shortcut further: from each kept cell jump to the farthest later cell in sight"
                                 if verdict.valid else "return the cells you keep, start and goal included, as [row, col]"))
        return ok, text, hint, mistake
    if check == "fewer_expansions":
        a, d = answers.searches.get("astar"), answers.searches.get("dijkstra")
        for name, answer in (("astar", a), ("dijkstra", d)):
            if answer is None or not answer.ok:
                text, hint = _search_failure(name, answer or SearchAnswer(None, None, f"{name} is missing"), signatures)
                return False, f"{label}: {text}", hint, ""
        ok = a.expanded < d.expanded
        text = f"{label}: A* expanded {a.expanded} cells, Dijkstra {d.expanded}"
        hint = None if ok else ("A* should expand fewer cells: order the queue by g + h, with h the octile distance to "
                                "the goal, and count a cell once, when it is taken from the queue")
        return ok, text, hint, ""
    name = spec.function
    answer = answers.searches.get(name) or SearchAnswer(None, None, f"{name} is missing")
    if not answer.ok:
        text, hint = _search_failure(name, answer, signatures)
        return False, f"{label}: {text}", hint, ""
    if check == "no_path":
        if answer.cells is None:
            return True, f"{label}: {name} returned None ({answer.expanded} cells expanded)", None, ""
        return False, (f"{label}: {name} returned a path of {len(answer.cells)} cells to a goal no path reaches"), \
            ("when the queue is empty and the goal was never taken from it, there is no path: return (None, "
             "expanded)"), (judge_raw(course, answer.cells).mistakes or ("",))[0]
    if answer.cells is None:
        return False, f"{label}: {name} returned None, but a path exists ({course.optimum.length * course.grid.resolution:.3f} m)", \
            "a path exists: check the neighbours you generate and the test that ends the search", ""
    verdict = judge_raw(course, answer.cells)
    mistakes = list(verdict.mistakes)
    if verdict.valid:
        mistakes += expansion_mistakes(course, answer)
    if check == "grid_path":
        ok = verdict.valid and "no_closed_set" not in mistakes
        text = (f"{label}: {len(answer.cells)} cells, {answer.expanded} expanded"
                + (f"; {verdict.problem}" if verdict.problem else "")
                + (f"; more cells expanded than the {course.reachable} the search can reach" if "no_closed_set" in mistakes else ""))
    else:
        if name == "astar":
            dijkstra = answers.searches.get("dijkstra")
            other = judge_raw(course, dijkstra.cells) if dijkstra and dijkstra.ok and dijkstra.cells else None
            mistakes += heuristic_mistakes(other, verdict)
        ok = verdict.valid and verdict.ratio <= spec.max_ratio
        text = (f"{label}: {verdict.length:.3f} m = {verdict.ratio:.4f}× the grid optimum's "
                f"{course.optimum.length * course.grid.resolution:.3f} m (allowed {spec.max_ratio:g}×)"
                + (f"; not valid: {verdict.problem}" if verdict.problem else ""))
    mistake = next((m for m in mistakes if m), "")
    if ok:
        return True, text, None, ""
    return False, text, MISTAKES[mistake] if mistake else DEFAULT_HINT, mistake


SUMMARIES = {
    "grid_path": "{passed} of {n} paths valid",
    "grid_shortest": "{passed} of {n} paths as short as the optimum",
    "fewer_expansions": "{passed} of {n} courses where A* expanded fewer cells",
    "no_path": "{passed} of {n} unsolvable courses answered None",
    "smoothing": "{passed} of {n} smoothed paths valid and short",
    "drive": "{passed} of {n} smoothed paths driven to the goal without a touch",
}
