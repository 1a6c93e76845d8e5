"""The report model: one :class:`TestResult` per test, a :class:`LabReport` per submission."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..labs import Lab, LabRun, TestSpec
from .report import text_report

__all__ = ["LabReport", "TestResult"]

def _number(value: float, digits: int) -> float | None:
    return round(float(value), digits) if math.isfinite(value) else None


def run_record(run: LabRun, passed: bool, credit: float | None = None) -> dict:
    """One closed-loop run in a report, every run of every test (text reports may fold them):
    its label, course set, world, robot, outcome, final ρ [m] and η [rad], time [s], and the
    credit in [0, 1] the rubric gave it."""
    record = {"label": run.course.label, "course": run.course_set.name, "world": run.course.world.name,
              "robot": run.course.robot.name, "passed": bool(passed),
              **({"credit": credit} if credit is not None else {})}
    result = run.result
    if result is None:
        return {**record, "outcome": "error", "error": run.error, "rho": None, "eta": None, "time": None}
    return {**record, "outcome": result.outcome, "rho": _number(result.final_rho, 6),
            "eta": _number(result.final_eta, 6), "time": _number(result.time, 3), "collisions": result.collisions,
            **({"error": run.error} if run.error else {})}


@dataclass(frozen=True)
class TestResult:
    """The outcome of one test. ``feedback`` says what happened (the function, one failing input,
    expected vs received); ``hint`` what to try. ``runs`` keeps closed-loop runs for figures."""

    __test__ = False  # not a pytest class

    name: str
    check: str
    score: float
    max_score: float
    passed: bool
    feedback: str
    hint: str | None = None
    hidden: bool = False
    description: str = ""
    cases: int = 0  # inputs or runs tried
    cases_passed: int = 0
    mistakes: tuple[str, ...] = ()  # classic mistakes recognised
    runs: tuple[LabRun, ...] = ()
    run_passed: tuple[bool, ...] = ()  # closed-loop tests: whether each of ``runs`` passed
    run_credit: tuple[float, ...] = ()  # closed-loop tests: each run's credit in [0, 1] (the rubric's)

    def to_dict(self) -> dict:
        return {"name": self.name, "check": self.check, "score": self.score, "max_score": self.max_score,
                "passed": self.passed, "feedback": self.feedback, "hint": self.hint, "hidden": self.hidden,
                "description": self.description, "cases": self.cases, "cases_passed": self.cases_passed,
                "mistakes": list(self.mistakes),
                "runs": [run_record(run, ok, credit) for run, ok, credit in
                         zip(self.runs, self.run_passed, self.run_credit or (None,) * len(self.runs))]}


@dataclass(frozen=True)
class LabReport:
    """Every test's result for one submission."""

    lab: Lab
    solution: str
    tests: tuple[TestResult, ...]
    load_error: str | None = None
    skipped_hidden: tuple[TestSpec, ...] = ()  # hidden tests not run (lab check)

    @property
    def score(self) -> float:
        return round(sum(t.score for t in self.tests), 2)

    @property
    def max_score(self) -> float:
        return round(sum(t.max_score for t in self.tests), 2)

    @property
    def passed(self) -> bool:
        return self.load_error is None and all(t.passed for t in self.tests)

    def result(self, name: str) -> TestResult:
        for t in self.tests:
            if t.name == name:
                return t
        raise KeyError(name)

    def summary(self) -> str:
        """The readable report (the same text ``sandbox grade`` prints), plus a note on the hidden
        tests that were not run."""
        text = text_report({**self.to_dict(), "submission": self.solution})
        if self.skipped_hidden:
            points = sum(s.points for s in self.skipped_hidden)
            text += (f" (public tests); {len(self.skipped_hidden)} hidden test(s) worth {points:g} points "
                     f"are graded later")
        return text

    def to_dict(self) -> dict:
        return {"lab": self.lab.number, "title": self.lab.title, "solution": self.solution, "score": self.score,
                "max_score": self.max_score, "passed": self.passed, "load_error": self.load_error,
                "tests": [t.to_dict() for t in self.tests]}
