"""Lab 6 (shortest paths on a map): the reference meets the bounds on every built-in course, each
wrong submission of the corpus gets its named mistake, the answers' shapes are checked, and the
figure shows the four paths.

The corpus runs on two courses (a lab spec cut down here) to keep the suite quick."""

from __future__ import annotations

import importlib.util
import math
from dataclasses import replace
from pathlib import Path
from types import MappingProxyType

import numpy as np
import pytest

from sandbox.gridsearch import path_length
from sandbox.grading import paths
from sandbox.grading.checks import run_checks
from sandbox.labs import load_lab, maps, run_course
from sandbox.world import list_worlds, load_world

LAB = load_lab(6)
MISTAKES = Path(__file__).resolve().parent / "mistakes"


def _reference():
    spec = importlib.util.spec_from_file_location("lab6_reference_solution", LAB.solution_path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _lab_on(worlds: tuple[str, ...], tests: tuple[str, ...]):
    """Lab 6 with its public map set cut down to ``worlds`` and only ``tests``."""
    maps = LAB.course_set("maps")
    sets = dict(LAB.course_sets)
    sets["maps"] = replace(maps, runs=tuple(r for r in maps.runs if r.label in worlds))
    return replace(LAB, course_sets=MappingProxyType(sets), tests=tuple(t for t in LAB.tests if t.name in tests))


@pytest.mark.parametrize("name", [p.stem for p in list_worlds()])
def test_reference_meets_the_bounds_on_every_built_in_course(name):
    reference = _reference()
    course = maps.map_course(load_world(name))
    rows, start, goal = course.rows, list(course.start), list(course.goal)
    expanded = {}
    for search in (reference.dijkstra, reference.astar):
        cells, expanded[search.__name__] = search(rows, start, goal)
        verdict = paths.judge_raw(course, [tuple(c) for c in cells])
        assert verdict.valid and verdict.ratio <= 1.01, (search.__name__, verdict)
    assert expanded["astar"] < expanded["dijkstra"] <= course.reachable
    smoothed = [tuple(c) for c in reference.smooth(cells, rows)]
    verdict = paths.judge_smoothed(course, [tuple(c) for c in cells], smoothed)
    assert verdict.valid and verdict.ratio <= 1.05, verdict


def test_reference_answers_none_on_the_walled_in_goal():
    reference = _reference()
    course = maps.map_course(load_world(LAB.directory / "courses" / "island.toml"))
    assert not course.solvable and course.yardstick == math.inf
    for search in (reference.dijkstra, reference.astar):
        cells, expanded = search(course.rows, list(course.start), list(course.goal))
        assert cells is None and expanded == course.reachable


@pytest.mark.parametrize("name, test, mistake", [
    ("lab6_four_connected", "dijkstra_shortest", "four_connected"),
    ("lab6_squared_distance", "astar_shortest", "inadmissible_heuristic"),
    ("lab6_not_inflated", "astar_valid", "not_inflated"),
    ("lab6_corner_cutting", "dijkstra_valid", "corner_cutting"),
    ("lab6_no_closed_set", "dijkstra_valid", "no_closed_set"),
    ("lab6_smooth_endpoints", "smooth", "smoothing_through_obstacle"),
])
def test_wrong_submission_gets_its_named_mistake(name, test, mistake):
    report = run_checks(_lab_on(("cluttered", "doorway"), (test,)), MISTAKES / f"{name}.py")
    result = report.result(test)
    assert not result.passed and result.mistakes[0] == mistake, result.feedback
    assert f"recognised mistake: {mistake}" in result.feedback
    assert result.hint == paths.MISTAKES[mistake]


def test_the_smoothed_path_is_driven_to_the_goal_and_the_run_names_the_lengths():
    run = run_course(LAB, "maps", 1)  # the doorway
    assert run.result.reached and run.result.collisions == 0
    answers = run.answers
    assert answers.driven_by == "astar" and len(answers.driven) < len(answers.searches["astar"].cells)
    assert "astar: " in run.result.message and "expanded" in run.result.message
    assert run.trajectory.meta["waypoints"][-1][:2] == [run.course.goal.x, run.course.goal.y]


@pytest.mark.parametrize("value, problem", [
    ([[0, 0], [0, 1]], "expected (cells, expanded)"),  # the cells alone, not the pair
    ("path", "expected (cells, expanded)"),
    ([[[0, 0]], -1], "as the number expanded"),
    ([[[0, 0.5]], 3], "as the path"),
    ([None, True], "as the number expanded"),
])
def test_a_search_answer_of_the_wrong_shape_is_named(value, problem):
    answer = maps.read_search("astar", value)
    assert not answer.ok and problem in answer.error and answer.error.startswith("astar returned ")


def test_a_path_that_jumps_or_leaves_the_grid_is_invalid():
    course = maps.map_course(load_world("doorway"))
    optimum = list(course.optimum.cells)
    jump = optimum[:5] + optimum[8:]
    assert "not a step to one of the 8 neighbouring cells" in paths.judge_raw(course, jump).problem
    assert "not at the start cell" in paths.judge_raw(course, optimum[1:]).problem
    outside = [optimum[0], (-1, optimum[0][1])] + optimum
    assert not paths.judge_raw(course, outside).valid


def test_the_figure_shows_the_four_paths(tmp_path):
    from PIL import Image

    from sandbox.render.paths_figure import cell_points, save_paths_figure

    course = maps.map_course(load_world("doorway"))
    reference = _reference()
    cells, _ = reference.astar(course.rows, list(course.start), list(course.goal))
    smoothed = reference.smooth(cells, course.rows)
    from sandbox.planning_reference import shortest_path

    figure = save_paths_figure(course.grid, {"grid path": cell_points(course.grid, cells),
                                             "smoothed": cell_points(course.grid, smoothed),
                                             "OMPL plan": None,
                                             "shortest": shortest_path(course.world, course.grid.inflation).path},
                               tmp_path / "doorway.png", "doorway")
    image = np.asarray(Image.open(figure).convert("RGB"))
    assert image.shape[0] > 300 and image.shape[1] > 500
    assert (np.abs(image.astype(int) - (214, 39, 40)).sum(axis=2) < 40).sum() > 200  # the smoothed path in red
    assert path_length(smoothed) < path_length(cells)
