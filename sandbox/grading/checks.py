"""The check engine: a lab's tests run against a :class:`~sandbox.grading.protocol.Submission`.

The same checks run in this process (:class:`~sandbox.labs.InProcessSubmission`, what ``sandbox
lab check`` uses) and on isolated student code (:mod:`.isolation`): they only ever call the
student's functions and methods with plain data and judge the plain data that comes back.

* ``function`` tests (:mod:`.function_checks`) compare a student function with the reference on
  seeded inputs; a wrong answer is compared with the classic mistakes (:mod:`.mistakes`).
* closed-loop tests (:mod:`.closed_loop`: ``odometry``, ``reach``, ``wheel_limit``,
  ``collisions``, ``path_length``) run the lab's courses in the physics.

Everything is seeded: the same lab and file give the same report every time.
"""

from __future__ import annotations

from pathlib import Path

from ..labs import (InProcessSubmission, Lab, LabError, LabRun, fit_lab, load_lab, run_course_sets, submission_for,
                    with_hidden)
from . import obstacles, paths
from .closed_loop import closed_loop_test, judged_test
from .diagnosis import DIAGNOSED_KINDS, diagnose
from .function_checks import FUNCTION_CHECKS, follow_ons, function_test
from .protocol import filename_of, load_error_of
from .results import LabReport, TestResult

__all__ = ["FUNCTION_CHECKS", "InProcessSubmission", "LabReport", "TestResult", "check_lab", "check_supported",
           "run_checks"]


#: Course kinds whose runs have their own judge (lab 5's obstacles, lab 6's maps): (evaluate, summaries).
JUDGES = {"obstacles": (obstacles.evaluate, obstacles.SUMMARIES), "map": (paths.evaluate, paths.SUMMARIES)}


def check_supported(lab: Lab) -> None:
    """LabError when a test of ``lab`` asks for a function check the engine does not have."""
    for index, spec in enumerate(lab.tests):
        if spec.check == "function" and spec.function not in FUNCTION_CHECKS:
            raise LabError(f"{lab.source}: tests[{index}] '{spec.name}'.function: expected a function the engine can "
                           f"check ({', '.join(FUNCTION_CHECKS)}), got {spec.function!r}")


def run_checks(lab: Lab | int | str, submission, include_hidden: bool = False,
               hidden_dir: str | Path | None = None, robot: str | None = None) -> LabReport:
    """Run a lab's tests on a submission (a Submission, or a path imported in-process).

    Hidden tests (``hidden = true`` in lab.toml, and every test of ``hidden_dir/<lab>.toml``)
    run only with ``include_hidden``. Never raises for what the student's code does: a file that
    does not load gets a report with every test at zero and the reason.
    """
    lab = load_lab(lab)
    if hidden_dir is not None:
        lab = with_hidden(lab, hidden_dir)
    lab = fit_lab(lab, robot)  # --robot: every course fitted to it, the hidden ones too
    check_supported(lab)
    if isinstance(submission, (str, Path)):
        submission = InProcessSubmission(submission)
    filename = filename_of(submission)
    specs = [s for s in lab.tests if include_hidden or not s.hidden]
    skipped = tuple(s for s in lab.tests if s.hidden and not include_hidden)
    load_error = load_error_of(submission)
    if load_error:
        results = tuple(TestResult(name=s.name, check=s.check, score=0.0, max_score=s.points, passed=False,
                                   feedback=load_error, hint="fix this first: the file must import without errors",
                                   hidden=s.hidden, description=s.description) for s in specs)
        return LabReport(lab, filename, results, load_error, skipped)

    cache: dict[str, list[LabRun]] = {}
    names = list(dict.fromkeys(spec.courses for spec in specs if spec.check != "function"))

    def runs_of(name: str) -> list[LabRun]:
        if not cache:  # every closed-loop test's runs at once: one lockstep for all of them
            cache.update(zip(names, run_course_sets(lab, [lab.course_set(n) for n in names], submission)))
        return cache[name]

    # in the spec's order (a submission that hangs is stopped where it first hangs): the function
    # tests, and at the first closed-loop test the runs of all of them; then the diagnosis, which
    # reads all the runs
    done: dict[int, TestResult] = {}
    for k, spec in enumerate(specs):
        if spec.check == "function":
            done[k] = function_test(spec, submission, filename)
        else:
            runs_of(spec.courses)
    found = _diagnoses(lab, submission, cache)
    for k, spec in enumerate(specs):
        if spec.check == "function":
            continue
        judge = JUDGES.get(lab.course_set(spec.courses).kind)
        if judge is None:
            done[k] = closed_loop_test(spec, runs_of(spec.courses), lab.signatures, found)
        else:
            evaluate, summaries = judge
            done[k] = judged_test(spec, runs_of(spec.courses), submission, lab.signatures, evaluate,
                                  summaries[spec.check])
    return LabReport(lab, filename, follow_ons(specs, [done[k] for k in range(len(specs))]), None, skipped)


def _diagnoses(lab: Lab, submission, cache: dict[str, list[LabRun]]):
    """The student's mistakes, from probes of their controller and the runs made (controller and
    waypoint labs; none for the others)."""
    sets = [lab.course_set(name) for name in cache if lab.course_set(name).kind in DIAGNOSED_KINDS]
    if not sets:
        return ()
    first = sets[0]
    runs = [run for course_set in sets for run in cache[course_set.name]]
    return diagnose(submission, first.entry, first.kind, first.runs[0].robot, runs,
                    first.tolerances_for(first.runs[0])[0])


def check_lab(lab: Lab | int | str, solution=None, include_hidden: bool = False, hidden_dir=None) -> LabReport:
    """Run a lab's checks on a solution file (default: the reference) → LabReport."""
    lab = load_lab(lab)
    return run_checks(lab, submission_for(lab, solution), include_hidden=include_hidden, hidden_dir=hidden_dir)
