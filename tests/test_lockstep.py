"""Closed-loop runs driven in lockstep: one exchange with the student's process per control tick
for every run of a course set (sandbox.labs.run_courses, IsolatedSubmission.call_methods).

Lockstep must change nothing but the time a grading takes: each run's trajectory is bit for bit
the one it gives alone, and a call that fails fails exactly as it would alone. A call of a batch
is held to its limit in CPU time, so a busy machine cannot fail it.
"""

from __future__ import annotations

import textwrap
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from sandbox.grading.isolation import IsolatedSubmission, Limits, bwrap_status
from sandbox.labs import InProcessSubmission, load_lab, run_course, run_courses

ROOT = Path(__file__).resolve().parent.parent
CORPUS = ROOT / "tests" / "corpus"
BWRAP_OK, _ = bwrap_status()
MODE = "bwrap" if BWRAP_OK else "landlock"
LIMITS = Limits(call_wall_s=5.0, import_wall_s=10.0, total_wall_s=120.0, cpu_s=60.0)


def _same_runs(batched, alone) -> None:
    assert len(batched) == len(alone)
    for b, a in zip(batched, alone):
        assert b.course.label == a.course.label
        assert b.error == a.error
        if a.result is None:
            assert b.result is None
            continue
        assert (b.result.outcome, b.result.time, b.result.message) == (a.result.outcome, a.result.time,
                                                                        a.result.message)
        for column in ("t", "pose", "requested", "applied", "encoders", "slip", "bumped", "target", "estimate",
                       "contacts", "phase"):
            left, right = getattr(b.trajectory, column), getattr(a.trajectory, column)
            assert np.array_equal(left, right, equal_nan=left.dtype.kind == "f"), column
        assert b.gave_up_at == a.gave_up_at


@pytest.mark.parametrize("lab, courses, solution", [
    (3, "poses", CORPUS / "lab3_stop_short.py"),  # stops short: runs end early at different ticks
    (3, "poses", CORPUS / "lab3_eta_flipped_atan.py"),  # raises on some courses (atan at dx = 0)
    (4, "courses", CORPUS / "lab4_never_switches.py"),
    (5, "courses", ROOT / "tests" / "mistakes" / "lab5_leaves_early.py"),  # gave_up read every tick
])
def test_lockstep_runs_are_the_runs_alone(lab, courses, solution):
    spec = load_lab(lab)
    course_set = spec.course_set(courses)
    alone = [run_course(spec, course_set, course, InProcessSubmission(solution), strict=False)
             for course in course_set.runs]
    _same_runs(run_courses(spec, course_set, InProcessSubmission(solution)), alone)


def test_lockstep_in_isolation_is_the_runs_alone():
    spec = load_lab(3)
    course_set = spec.course_set("poses")
    solution = CORPUS / "lab3_eta_flipped_atan.py"
    with IsolatedSubmission(solution, LIMITS, MODE) as student:
        alone = [run_course(spec, course_set, course, student, strict=False) for course in course_set.runs]
        calls = student.stats.calls
        batched = run_courses(spec, course_set, student)
        # the same calls were made (a create and the steps of every run) …
        assert student.stats.calls - calls == calls
    _same_runs(batched, alone)


STEPPER = textwrap.dedent("""
    import sys, time

    class Stepper:
        def __init__(self, mode):
            self.mode = mode

        def step(self, x):
            if self.mode == "raise":
                raise ValueError("no step for you")
            if self.mode == "spin":
                while True:
                    pass
            if self.mode == "exit":
                sys.exit(3)
            if self.mode == "sleep":
                time.sleep(30)
            return [x, self.mode]
""")


@pytest.fixture
def stepper(tmp_path):
    path = tmp_path / "stepper.py"
    path.write_text(STEPPER)
    return path


def _batch(sub, modes):
    handles = [sub.create("Stepper", mode) for mode in modes]
    return sub.call_methods([(h, "step", (k,)) for k, h in enumerate(handles)])


def test_a_batch_answers_each_call(stepper):
    with IsolatedSubmission(stepper, LIMITS, MODE) as sub:
        ok, raised, ok2 = _batch(sub, ["a", "raise", "b"])
        assert (ok.ok, ok.value) == (True, [0, "a"])
        assert raised.kind == "exception" and "ValueError: no step for you" in raised.error
        assert "Stepper.step" in raised.error and raised.line is not None
        assert (ok2.ok, ok2.value) == (True, [2, "b"])
        assert sub.alive  # an exception stops nothing


def test_a_call_over_its_cpu_time_is_named_and_stops_the_rest(stepper):
    with IsolatedSubmission(stepper, replace(LIMITS, call_wall_s=0.3), MODE) as sub:
        ok, spun, after = _batch(sub, ["a", "spin", "b"])
        assert ok.ok and ok.value == [0, "a"]
        assert spun.kind == "timeout" and spun.error == "Stepper.step did not return within 0.3 s of CPU time"
        assert after.kind == "timeout" and after.error.startswith("Stepper.step was not called: the submission was "
                                                                  "stopped")
        assert not sub.alive
        later = sub.call_method(sub.create("Stepper", "a"), "step", 1)
        assert not later.ok and "stopped earlier" in later.error


def test_an_exit_in_a_batch_stops_the_calls_after_it(stepper):
    with IsolatedSubmission(stepper, LIMITS, MODE) as sub:
        ok, exited, after = _batch(sub, ["a", "exit", "b"])
        assert ok.ok
        assert exited.kind == "crashed" and "sys.exit(3)" in exited.error
        assert "was not called" in after.error
        assert not sub.alive


def test_a_call_that_waits_is_stopped_by_the_wall_clock(stepper):
    limits = replace(LIMITS, call_wall_s=0.2)
    with IsolatedSubmission(stepper, limits, MODE) as sub:
        slept, = _batch(sub, ["sleep"])
        assert slept.kind == "timeout" and "did not return within" in slept.error
        assert not sub.alive


@pytest.mark.parametrize("body, ok", [
    ("import time\ntime.sleep(0.6)\n", True),  # waits: held to WAIT_FACTOR × the limit in wall time
    ("while True:\n    pass\n", False),  # computes: held to the limit in CPU time
])
def test_the_import_is_held_to_cpu_time(tmp_path, body, ok):
    path = tmp_path / "slow_import.py"
    path.write_text(body + "def f():\n    return 1\n")
    limits = replace(LIMITS, call_wall_s=0.4, import_wall_s=None)
    with IsolatedSubmission(path, limits, MODE) as sub:
        imp = sub.import_result
        if ok:
            assert imp.ok and sub.call("f").value == 1
        else:
            assert imp.kind == "timeout"
            assert imp.error == "slow_import.py did not finish importing within 0.4 s of CPU time"


def test_several_course_sets_step_together_as_they_run_alone():
    from sandbox.labs import run_course_sets

    spec = load_lab(4)
    sets = [spec.course_set(name) for name in spec.course_sets]  # waypoint and open-loop sets alike
    solution = CORPUS / "lab4_never_switches.py"
    together = run_course_sets(spec, sets, InProcessSubmission(solution))
    for course_set, runs in zip(sets, together):
        alone = [run_course(spec, course_set, course, InProcessSubmission(solution), strict=False)
                 for course in course_set.runs]
        _same_runs(runs, alone)


def _hanging_on(tmp_path, goal_xs):
    """The lab-3 reference, but its step loops forever after 1 s on the courses whose goal x is in
    ``goal_xs``."""
    source = (ROOT / "labs" / "lab3_feedback" / "solution.py").read_text()
    hang = (f"        if obs['t'] > 1.0 and any(abs(self.goal[0] - x) < 1e-9 for x in {list(goal_xs)!r}):\n"
            "            while True:\n                pass\n")
    marker = "    def step(self, obs):\n"
    assert marker in source
    path = tmp_path / "hangs.py"
    path.write_text(source.replace(marker, marker + hang, 1))
    return path


def test_a_step_that_hangs_on_one_course_costs_that_run_alone(tmp_path):
    spec = load_lab(3)
    course_set = spec.course_set("poses")
    hangs = _hanging_on(tmp_path, [0.7])  # the "goal behind" run
    limits = replace(LIMITS, call_wall_s=0.3)
    with IsolatedSubmission(hangs, limits, MODE) as student:
        runs = run_courses(spec, course_set, student)
    reference = [run_course(spec, course_set, course, None, strict=False) for course in course_set.runs]
    culprit = next(k for k, course in enumerate(course_set.runs) if course.goal.x == 0.7)
    assert runs[culprit].result is None
    assert runs[culprit].error == "Controller.step did not return within 0.3 s of CPU time (at t = 1.05 s)"
    _same_runs([r for k, r in enumerate(runs) if k != culprit],
               [r for k, r in enumerate(reference) if k != culprit])  # driven again in a fresh process


def test_a_second_hang_ends_the_runs_still_going(tmp_path):
    spec = load_lab(3)
    course_set = spec.course_set("poses")
    xs = [course.goal.x for course in course_set.runs[:2]]
    with IsolatedSubmission(_hanging_on(tmp_path, xs), replace(LIMITS, call_wall_s=0.3), MODE) as student:
        runs = run_courses(spec, course_set, student)
    errors = [run.error or "" for run in runs]
    assert sum("did not return within 0.3 s of CPU time (at t = 1.05 s)" in e for e in errors) == 2
    ended = [e for e in errors if e.startswith("not run to the end: the student's process was stopped (")]
    assert len(ended) == len(runs) - 2 and all(run.result is None for run in runs)


def test_a_run_whose_step_raised_keeps_what_it_drove_for_its_figure(tmp_path):
    """The report draws the worst failed run; one that stopped on an exception is drawn as far as
    it got (the grade itself never reads that part)."""
    source = (ROOT / "labs" / "lab3_feedback" / "solution.py").read_text()
    marker = "    def step(self, obs):\n"
    path = tmp_path / "raises.py"
    path.write_text(source.replace(marker, marker + "        if obs['pose'][1] > 1.55:\n"
                                   "            raise ValueError('no map up here')\n", 1))
    spec = load_lab(3)
    runs = run_courses(spec, spec.course_set("poses"), InProcessSubmission(path))
    failed = [run for run in runs if run.error]
    assert len(failed) == 1 and failed[0].result is None and "ValueError: no map up here" in failed[0].error
    partial = failed[0].partial
    assert partial.outcome == "code failed" and partial.trajectory.pose[-1][1] > 1.55
    assert partial.trajectory.meta["outcome"] == "code failed"
