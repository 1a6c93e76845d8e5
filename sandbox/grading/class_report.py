"""The class report at the end of a batch: how the class did, what it got wrong, what changed.

A pure summary of the batch's records (plain dicts, as :mod:`.batch` writes them): the score
distribution, the pass rate of each test, the named mistakes most common in the class with the
students who made them, and the submissions that took longest to grade. Beside it, a gradebook for
a learning-management system's grade import (student id first, one column per test, the total)
and, on a regrade after the spec changed, whose score changed and by how much.

Quartiles are the "inclusive" ones (``statistics.quantiles(method="inclusive")``, the same as
numpy's default linear interpolation): for scores 0, 10, 20, 30, 40 they are 10, 20, 30.
"""

from __future__ import annotations

import csv
import io
import statistics
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Mapping, Sequence

from .protocol import one_line
from .report import write_atomic, write_json
from .safe_text import csv_cell

__all__ = [
    "ClassReport", "ClassSummary", "MistakeCount", "NAMES_SHOWN", "SLOWEST", "ScoreChange", "TestRate",
    "class_report_text", "lms_gradebook", "score_changes", "summarise", "test_names", "write_class_report",
]

SLOWEST = 3  # submissions listed as the slowest to grade
NAMES_SHOWN = 8  # students listed per mistake in the text (the JSON lists them all)


@dataclass(frozen=True)
class TestRate:
    """How many submissions passed one test."""

    __test__ = False  # not a pytest class

    name: str
    passed: int
    total: int

    @property
    def rate(self) -> float:
        return self.passed / self.total if self.total else 0.0


@dataclass(frozen=True)
class MistakeCount:
    """A named mistake and the students whose code made it (each student once)."""

    name: str
    students: tuple[str, ...]


@dataclass(frozen=True)
class ScoreChange:
    """A submission whose score differs from its record of the previous batch."""

    submission: str
    before: float
    after: float

    @property
    def delta(self) -> float:
        return round(self.after - self.before, 2)


@dataclass(frozen=True)
class ClassSummary:
    count: int
    max_score: float
    mean: float
    median: float
    q1: float
    q3: float
    full_marks: int  # submissions with every test passed
    tests: tuple[TestRate, ...]
    mistakes: tuple[MistakeCount, ...]  # most common first
    slowest: tuple[tuple[str, float], ...]  # (submission, grading time [s]), slowest first
    not_graded: tuple[str, ...]  # the grader itself failed on these (scored 0 in the gradebook)

    def to_dict(self) -> dict:
        return {"count": self.count, "max_score": self.max_score, "mean": self.mean, "median": self.median,
                "q1": self.q1, "q3": self.q3, "full_marks": self.full_marks,
                "tests": [{"name": t.name, "passed": t.passed, "total": t.total, "rate": round(t.rate, 4)}
                          for t in self.tests],
                "mistakes": [{"name": m.name, "students": list(m.students)} for m in self.mistakes],
                "slowest": [{"submission": s, "seconds": t} for s, t in self.slowest],
                "not_graded": list(self.not_graded)}


def test_names(records: Iterable[Mapping]) -> list[str]:
    """Every test name in the records, in the order the lab lists them."""
    names: list[str] = []
    for record in records:
        for t in record.get("tests", []):
            if t["name"] not in names:
                names.append(t["name"])
    return names


def _quartiles(scores: Sequence[float]) -> tuple[float, float, float]:
    if len(scores) == 1:
        return scores[0], scores[0], scores[0]
    q1, q2, q3 = statistics.quantiles(scores, n=4, method="inclusive")
    return q1, q2, q3


def summarise(records: Sequence[Mapping]) -> ClassSummary:
    """The class's numbers from its records (one per submission)."""
    if not records:
        raise ValueError("a class report needs at least one graded submission")
    scores = [float(r["score"]) for r in records]
    q1, median, q3 = _quartiles(sorted(scores))
    names = test_names(records)
    tests = []
    for name in names:
        passed = sum(1 for r in records for t in r.get("tests", []) if t["name"] == name and t["passed"])
        tests.append(TestRate(name, passed, len(records)))
    students: dict[str, set[str]] = {}
    for r in records:
        for t in r.get("tests", []):
            for mistake in t.get("mistakes") or ():
                students.setdefault(str(mistake), set()).add(r["submission"])
    mistakes = sorted((MistakeCount(name, tuple(sorted(who))) for name, who in students.items()),
                      key=lambda m: (-len(m.students), m.name))
    timed = [(r["submission"], float(r["grading_seconds"])) for r in records if "grading_seconds" in r]
    slowest = tuple(sorted(timed, key=lambda st: (-st[1], st[0]))[:SLOWEST])
    return ClassSummary(
        count=len(records), max_score=max(float(r["max_score"]) for r in records),
        mean=round(statistics.fmean(scores), 2), median=round(median, 2), q1=round(q1, 2), q3=round(q3, 2),
        full_marks=sum(1 for r in records if r.get("passed")), tests=tuple(tests), mistakes=tuple(mistakes),
        slowest=slowest, not_graded=tuple(sorted(r["submission"] for r in records if r.get("error"))))


def score_changes(previous: Mapping[str, float], records: Iterable[Mapping]) -> list[ScoreChange]:
    """Submissions whose new score differs from ``previous`` (name → score), by name."""
    changes = []
    for r in records:
        name = r["submission"]
        if name in previous and round(float(previous[name]) - float(r["score"]), 2) != 0:
            changes.append(ScoreChange(name, float(previous[name]), float(r["score"])))
    return sorted(changes, key=lambda c: c.submission)


def _name(text: str) -> str:
    """A submission's name is the student's file name: shown on one line, never trusted."""
    return one_line(text, 60)


def class_report_text(summary: ClassSummary, changes: Sequence[ScoreChange] = ()) -> str:
    """The class report an instructor reads."""
    s = summary
    lines = [f"Class report: {s.count} submission(s), {s.full_marks} with full marks",
             f"  score (of {s.max_score:g}): mean {s.mean:g}, median {s.median:g}, quartiles {s.q1:g} – {s.q3:g}"]
    if s.tests:
        width = max(len(t.name) for t in s.tests)
        lines.append("  pass rate per test:")
        lines += [f"    {t.name:<{width}}  {t.passed:>3} of {t.total:<3} {100 * t.rate:5.1f} %" for t in s.tests]
    if s.mistakes:
        lines.append("  most common named mistakes:")
        for m in s.mistakes:
            shown = ", ".join(_name(n) for n in m.students[:NAMES_SHOWN])
            more = f" and {len(m.students) - NAMES_SHOWN} more" if len(m.students) > NAMES_SHOWN else ""
            lines.append(f"    {m.name}: {len(m.students)} student(s) — {shown}{more}")
    if s.slowest:
        lines.append("  slowest to grade: " + ", ".join(f"{_name(n)} {t:.1f} s" for n, t in s.slowest))
    if s.not_graded:
        lines.append("  the grader failed on (see their reports): " + ", ".join(map(_name, s.not_graded)))
    if changes:
        lines.append(f"  regraded: {len(changes)} score(s) changed")
        lines += [f"    {_name(c.submission)}: {c.before:g} → {c.after:g} ({c.delta:+g})" for c in changes]
    return "\n".join(lines)


def _cell(text: str) -> str:
    """A CSV cell a spreadsheet will not run: a leading = + - @ (a formula) is quoted with '."""
    return csv_cell(one_line(text, 120))


def lms_gradebook(records: Sequence[Mapping]) -> str:
    """The gradebook for an LMS grade import (Canvas, Moodle): ``Student ID`` (the submission's
    name), one column per test headed with its points, then ``Total``; one row per student."""
    names = test_names(records)
    points: dict[str, float] = {}
    for r in records:
        for t in r.get("tests", []):
            points.setdefault(t["name"], float(t["max_score"]))
    total = max((float(r["max_score"]) for r in records), default=0.0)
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(["Student ID", *(f"{n} ({points[n]:g} pts)" for n in names), f"Total ({total:g} pts)"])
    for r in sorted(records, key=lambda r: r["submission"]):
        scores = {t["name"]: float(t["score"]) for t in r.get("tests", [])}
        writer.writerow([_cell(r["submission"]), *(f"{scores.get(n, 0.0):g}" for n in names), f"{float(r['score']):g}"])
    return buffer.getvalue()


@dataclass(frozen=True)
class ClassReport:
    summary: ClassSummary
    changes: tuple[ScoreChange, ...]
    text: str
    files: tuple[Path, ...]  # the text, its JSON, the figure, the LMS gradebook


def write_class_report(out: str | Path, records: Sequence[Mapping], previous: Mapping[str, float] | None = None,
                       figure: bool = True) -> ClassReport:
    """Write ``class-report.txt``/``.json``/``.png`` and ``gradebook-import.csv`` into ``out``."""
    from ..render.class_figure import save_class_figure

    out = Path(out)
    summary = summarise(records)
    changes = tuple(score_changes(previous or {}, records))
    text = class_report_text(summary, changes)
    files = [write_atomic(out / "class-report.txt", text + "\n"),
             write_json(out / "class-report.json",
                        {**summary.to_dict(), "changes": [{"submission": c.submission, "before": c.before,
                                                           "after": c.after, "delta": c.delta} for c in changes]})]
    if figure:
        files.append(save_class_figure(summary, [float(r["score"]) for r in records], out / "class-report.png"))
    files.append(write_atomic(out / "gradebook-import.csv", lms_gradebook(records)))
    return ClassReport(summary, changes, text, tuple(files))
