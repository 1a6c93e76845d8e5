"""Lab 5 (past obstacles on the robot's own sensors): the reference reaches every goal of its set on
the e-puck and the TurtleBot3 and gives up on the sealed one, each wrong submission of the corpus
gets its named mistake, gave_up is read through the submission, and runs are deterministic.

The corpus runs on the one course that shows each mistake (a lab spec cut down here), to keep
the suite quick; the full lab runs once, for the reference (tests/test_labs.py does the rest)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from types import MappingProxyType

import lab_reports
import numpy as np
import pytest

from sandbox.grading import obstacles
from sandbox.grading.checks import InProcessSubmission, run_checks
from sandbox.labs import load_lab, robot_dict, run_course
from sandbox.robots import EPUCK, TURTLEBOT3_BURGER
from sandbox.world import load_world

LAB = load_lab(5)
MISTAKES = Path(__file__).resolve().parent / "mistakes"
COURSES = LAB.directory / "courses"


def _lab_on(label: str, tests: tuple[str, ...]):
    """Lab 5 with its e-puck course set cut down to the run labelled ``label`` (the sealed set
    is kept) and only ``tests``."""
    courses = LAB.course_set("courses")
    sets = dict(LAB.course_sets)
    sets["courses"] = replace(courses, runs=tuple(r for r in courses.runs if r.label == label))
    return replace(LAB, course_sets=MappingProxyType(sets), tests=tuple(t for t in LAB.tests if t.name in tests))


@pytest.fixture(scope="module")
def reference_report():
    return lab_reports.reference_report(5)


def test_reference_reaches_every_goal_on_both_robots_and_gives_up_on_the_sealed_one(reference_report):
    assert reference_report.passed, reference_report.summary()
    for name, count in (("reaches_goal", 4), ("turtlebot", 4), ("gives_up", 1), ("gives_up_turtlebot", 1),
                        ("hidden_courses", 2)):
        result = reference_report.result(name)
        assert result.cases == result.cases_passed == count, result.feedback
    turtlebot = reference_report.result("turtlebot").runs
    assert all(run.course.robot.name == "turtlebot3-burger" and run.course.world.scale == pytest.approx(3.0)
               for run in turtlebot)
    assert all(len(run.trajectory) and run.result.reached for run in turtlebot)
    sealed = reference_report.result("gives_up").runs[0]
    assert sealed.gave_up_at is not None and sealed.gave_up_at < sealed.course_set.time_limit_for(sealed.course)
    assert sealed.result.message.startswith("gave up at")
    for name in ("gives_up", "gives_up_turtlebot"):  # it went round the pen before it gave up
        run = reference_report.result(name).runs[0]
        assert obstacles.swept_angle(run.trajectory, run.course.goal) >= obstacles.GIVE_UP_SWEEP
        assert "1 of 1 runs went round the unreachable goal" in reference_report.result(name).feedback


def test_reference_paths_are_within_twice_the_shortest(reference_report):
    for run in reference_report.result("path_length").runs:
        assert np.isfinite(run.shortest) and run.trajectory.path_length <= 2.0 * run.shortest


def test_the_ir_ring_gives_way_to_the_lidar_on_the_turtlebot(reference_report):
    epuck = reference_report.result("reaches_goal").runs[0]
    turtlebot = reference_report.result("turtlebot").runs[0]
    assert epuck.course.robot.ir.angles and not turtlebot.course.robot.ir.angles
    data = robot_dict(EPUCK)
    assert data["ir_bearings"] == list(EPUCK.ir.angles) and data["ir_range"] == EPUCK.ir.max_range
    assert robot_dict(TURTLEBOT3_BURGER)["ir_bearings"] == [] and robot_dict(TURTLEBOT3_BURGER)["lidar_range"] == 3.5


@pytest.mark.parametrize("name, course, test, mistake", [
    ("lab5_leaves_early", "trap", "reaches_goal", "leaves_too_early"),
    ("lab5_wrong_side", "trap", "reaches_goal", "wall_side"),
    ("lab5_oscillates", "wall", "reaches_goal", "oscillating"),
    ("lab5_world_frame", "wall", "reaches_goal", "wrong_frame"),
    ("lab5_ignores_bump", "field", "reaches_goal", "ignores_bump"),
])
def test_wrong_submission_gets_its_named_mistake(name, course, test, mistake):
    report = run_checks(_lab_on(course, (test,)), MISTAKES / f"{name}.py")
    result = report.result(test)
    assert not result.passed and result.mistakes[0] == mistake, result.feedback
    assert f"recognised mistake: {mistake}" in result.feedback
    assert result.hint == obstacles.MISTAKES[mistake]


def test_endless_circling_fails_the_sealed_course():
    report = run_checks(_lab_on("wall", ("gives_up",)), MISTAKES / "lab5_oscillates.py")
    result = report.result("gives_up")
    assert not result.passed and "did not give up within the 120 s limit" in result.feedback
    assert result.mistakes and result.hint


@pytest.mark.parametrize("name, tests, mistake", [
    ("lab5_never_moves", ("few_bumps", "gives_up"), "never_moves"),
    ("lab5_gives_up_at_once", ("few_bumps", "gives_up"), "gives_up_early"),
    ("lab5_gives_up_at_the_wall", ("gives_up",), "gives_up_early"),
])
def test_no_effort_earns_nothing_on_the_behaviour_tests(name, tests, mistake):
    """A robot that never moves has no bumps, and one that gives up at once (or at the first
    wall it sees) "gives up": neither is paid — few bumps count on runs with real progress,
    giving up only after going round the goal."""
    report = run_checks(_lab_on("wall", tests), MISTAKES / f"{name}.py")
    for test in tests:
        result = report.result(test)
        assert result.score == 0 and result.mistakes == (mistake,), result.feedback
        assert result.hint == obstacles.MISTAKES[mistake]
    if "few_bumps" in tests:
        assert "no real progress" in report.result("few_bumps").feedback
    if name != "lab5_never_moves":
        assert "without going round the goal first" in report.result("gives_up").feedback
    else:
        assert "did not give up" in report.result("gives_up").feedback


def test_gave_up_is_read_through_the_submission():
    submission = InProcessSubmission(LAB.solution_path)
    course_set = LAB.course_set("sealed")
    run = run_course(LAB, course_set, course_set.runs[0], submission, strict=False)
    assert run.error is None and run.gave_up_at is not None
    # the run ends when the student gives up: the record stops there (and a 0.5 s settle does not follow)
    assert run.trajectory.t[-1] == pytest.approx(run.gave_up_at, abs=0.06)


def test_a_run_is_the_same_twice():
    course_set = LAB.course_set("courses")
    first, second = (run_course(LAB, course_set, 0) for _ in range(2))
    assert first.trajectory.equals(second.trajectory)


def test_probes_tell_the_reference_from_the_mistakes():
    robot = EPUCK
    data = robot_dict(robot)
    reference = InProcessSubmission(LAB.solution_path)
    assert not obstacles.probe_ignores_bump(reference, "Controller", robot, data)
    assert not obstacles.probe_wrong_frame(reference, "Controller", robot, data)
    assert obstacles.probe_ignores_bump(InProcessSubmission(MISTAKES / "lab5_ignores_bump.py"), "Controller", robot, data)
    assert obstacles.probe_wrong_frame(InProcessSubmission(MISTAKES / "lab5_world_frame.py"), "Controller", robot, data)
    lidar = robot_dict(TURTLEBOT3_BURGER)
    assert obstacles.probe_wrong_frame(InProcessSubmission(MISTAKES / "lab5_world_frame.py"), "Controller",
                                       TURTLEBOT3_BURGER, lidar)
    assert not obstacles.probe_wrong_frame(reference, "Controller", TURTLEBOT3_BURGER, lidar)


def test_the_courses_are_clear_and_the_sealed_goal_unreachable():
    from sandbox.planning_reference import shortest_path

    for path in sorted(COURSES.glob("*.toml")):
        world = load_world(path)
        length = shortest_path(world, world.robot.radius).length
        assert (length == np.inf) == (world.name == "sealed"), (world.name, length)
        assert world.fitted_to("turtlebot3-burger").scale == pytest.approx(3.0)
