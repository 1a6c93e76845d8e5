"""``sandbox lab validate``: is a lab's spec (and its hidden courses) fair to the students?

Loads every course, plans it, and runs the lab's own reference solution on it with every test,
hidden ones included. A course the reference cannot pass — unsolvable, too tight for the robot,
a time limit too short — is the instructor's error, never a student's: each is reported, once,
with the tests it fails and why.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from types import MappingProxyType

from ..labs import SpecError, fit_lab, load_lab, planned_waypoints, with_hidden
from .checks import InProcessSubmission, run_checks

__all__ = ["CourseProblem", "Validation", "ensure_fair_once", "refuse_unfair", "validate_lab", "validation_text"]


@dataclass(frozen=True)
class CourseProblem:
    """A course (or a function test) the lab's reference does not pass."""

    where: str  # "course set 'maze', run 1 (maze, e-puck)" or "test 'pose_errors'"
    tests: tuple[str, ...]  # the tests it fails
    reason: str  # one line

    def __str__(self) -> str:
        return f"{self.where}: {self.reason} (fails {', '.join(self.tests)})"


@dataclass(frozen=True)
class Validation:
    lab: object  # sandbox.labs.Lab, hidden tests included
    courses: int  # runs checked
    tests: int
    problems: tuple[CourseProblem, ...]

    @property
    def ok(self) -> bool:
        return not self.problems


def _course_name(run) -> str:
    course = run.course
    return (f"course set {run.course_set.name!r}, run {run.course_set.runs.index(course) + 1} "
            f"({course.label}: {course.world.name}, {course.robot.name})")


def _reason(run) -> str:
    if run.error is not None:
        return " ".join(run.error.split())
    return " ".join(run.result.message.split())


def _without_unplannable(lab, found: dict) -> object:
    """``lab`` without the courses the planner cannot solve (each noted in ``found``), so the
    reference can be run on the rest; a test left with no course is left out."""
    sets = dict(lab.course_sets)
    for name, course_set in lab.course_sets.items():
        if course_set.kind != "waypoints":
            continue
        keep = []
        for index, course in enumerate(course_set.runs):
            try:
                if not course.world.waypoints:
                    planned_waypoints(course, course_set)
                keep.append(course)
            except SpecError as exc:
                where = (f"course set {name!r}, run {index + 1} ({course.label}: {course.world.name}, "
                         f"{course.robot.name})")
                tests = [t.name for t in lab.tests if t.courses == name]
                found[where] = (tests, str(exc).split(": ", 1)[-1])
        sets[name] = replace(course_set, runs=tuple(keep))
    tests = tuple(t for t in lab.tests if not t.courses or sets[t.courses].runs)
    return replace(lab, course_sets=MappingProxyType(sets), tests=tests)


def validate_lab(lab, hidden_dir: str | Path | None = None, robot: str | None = None) -> Validation:
    """Run the reference on every course and test of ``lab`` (with ``hidden_dir``'s too), each
    course fitted to ``robot`` when one is given."""
    lab = load_lab(lab)
    if hidden_dir is not None:
        lab = with_hidden(lab, hidden_dir)
    lab = fit_lab(lab, robot)
    found: dict[str, tuple[list[str], str]] = {}
    lab = _without_unplannable(lab, found)
    reference = InProcessSubmission(lab.solution_path, capture_output=True)
    report = run_checks(lab, reference, include_hidden=True)
    runs = set()
    for test in report.tests:
        for run in test.runs:
            runs.add((run.course_set.name, run.course.label))
        if test.passed:
            continue
        failed = [run for run, ok in zip(test.runs, test.run_passed) if not ok]
        if not test.runs:  # a function test, or a file that does not load
            found.setdefault(f"test {test.name!r}", ([], (test.feedback or "").splitlines()[-1]))[0].append(test.name)
        for run in failed:
            found.setdefault(_course_name(run), ([], _reason(run)))[0].append(test.name)
    problems = tuple(CourseProblem(where, tuple(tests), reason) for where, (tests, reason) in found.items())
    return Validation(lab, len(runs), len(report.tests), problems)


def validation_text(result: Validation) -> str:
    lab = result.lab
    if result.ok:
        return (f"lab {lab.number}: the reference passes every test ({result.tests}) on every course "
                f"({result.courses} runs): the spec is fair")
    lines = [f"lab {lab.number}: the reference cannot pass {len(result.problems)} course(s) — the spec's fault, "
             f"not a student's:"]
    lines += [f"  {problem}" for problem in result.problems]
    return "\n".join(lines)


def refuse_unfair(result: Validation) -> None:
    """Raise :class:`~.grade.InstructorError` (one line naming the first course) when the
    reference cannot pass the lab's courses: grading would charge the spec's fault to students."""
    from .grade import InstructorError

    if result.ok:
        return
    first = result.problems[0]
    more = f" (and {len(result.problems) - 1} more)" if len(result.problems) > 1 else ""
    raise InstructorError(f"lab {result.lab.number}: {first}{more}: the lab's own reference cannot pass it, so "
                          f"no student could (`sandbox lab validate` lists every such course)")


def ensure_fair_once(lab, hidden_dir, digest: str, stamp: Path) -> None:
    """:func:`refuse_unfair` for a batch, once per spec: ``stamp`` remembers the digest of a
    spec (and hidden courses) the reference passed, so a resumed batch does not check again."""
    from .report import write_atomic

    try:
        if stamp.read_text(encoding="utf-8").strip() == digest:
            return
    except OSError:
        pass
    refuse_unfair(validate_lab(lab, hidden_dir))
    write_atomic(stamp, digest + "\n")
