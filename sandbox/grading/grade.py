"""Grade one submission: run the lab's checks on isolated student code; draw figures of failures.

The student's code runs in a separate, limited process (:mod:`.isolation`); the physics, the
checks and the score stay here. The result is a plain, JSON-able record — the same record,
to the last digit, each time the same submission is graded.
"""

from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass, replace
from pathlib import Path

from ..errors import InputError
from ..labs import LABS_DIR, load_lab, with_hidden
from .checks import run_checks
from .isolation import IsolatedSubmission, Limits, SandboxError
from .safe_text import clean_data, clean_text, safe_name

__all__ = ["FIGURE_POLICIES", "FigureJob", "GradingError", "draw_figures", "grade_report", "grade_submission",
           "plan_figures", "submission_digest", "submission_name"]

#: Which failed runs get a figure: the worst of each failed test (default), every one, or none.
FIGURE_POLICIES = ("worst", "all", "none")


class GradingError(InputError):
    """A grading request that cannot be carried out (bad lab, missing submission); one line."""


class InstructorError(GradingError):
    """The instructor's side is at fault (a bad spec or course, a bundle that cannot grade its own
    reference), never the student's: one line, exit status 3."""

    exit_status = 3


PACKAGE_DIR = Path(__file__).resolve().parents[1]  # the isolation hides the whole package by itself


def _outermost(paths: list[Path], hidden_already: Path) -> list[Path]:
    """The paths that lie neither inside another of them nor inside ``hidden_already``: bubblewrap
    cannot hide a folder within one it hides already (a wheel install keeps the labs in the package)."""
    kept: list[Path] = []
    for path in sorted(dict.fromkeys(paths), key=lambda p: len(p.parts)):
        if not path.is_relative_to(hidden_already) and not any(path.is_relative_to(k) for k in kept):
            kept.append(path)
    return kept


def submission_name(path: Path) -> str:
    """The submission's name for reports: its file stem or folder name, as clean text."""
    return safe_name(path.stem if path.is_file() else path.name)


def submission_digest(path: Path) -> str:
    """sha256 over the submission's files (names as bytes, and contents), to know a regraded one is
    unchanged. Names of any bytes are fine; symbolic links and files that cannot be read count by
    name only (the grader never follows or reads them either)."""
    digest = hashlib.sha256()
    base = path.parent if path.is_file() else path
    files = [path] if path.is_file() else sorted(
        (p for p in path.rglob("*") if not p.is_symlink() and p.is_file()), key=lambda p: os.fsencode(p))
    for f in files:
        digest.update(os.fsencode(f.relative_to(base)))
        digest.update(b"\0")
        try:
            digest.update(f.read_bytes())
        except OSError as exc:
            digest.update(f"unreadable: {exc.strerror}".encode())
        digest.update(b"\0")
    return digest.hexdigest()


def lab_limits(lab) -> Limits:
    """The isolation limits for a lab: the defaults, with what its ``[limits]`` table raises."""
    names = {"call_seconds": "call_wall_s", "total_seconds": "total_wall_s", "cpu_seconds": "cpu_s"}
    return replace(Limits(), **{names[key]: value for key, value in lab.limits.items()})


def grade_submission(lab, submission: str | Path, hidden_dir: str | Path | None = None,
                     isolation: str = "auto", figures_dir: str | Path | None = None,
                     videos: bool = False, limits: Limits | None = None, robot: str | None = None,
                     trusted: bool = False, figures: str = "worst") -> dict:
    """Grade ``submission`` (a .py file or a folder) on every test of ``lab``, hidden ones included.

    ``trusted=True`` lets the grading run without a kernel boundary when none is available (only
    for code the instructor trusts). Returns the record: lab, title, submission, digest, isolation, score, max_score, tests[]
    (name, score, max_score, passed, feedback, hint, hidden, figures). Never raises for what the
    student's code does. ``robot``: every course fitted to that robot (:func:`sandbox.labs.fit_lab`).
    With ``figures_dir``, failed runs are drawn by the ``figures`` policy (FIGURE_POLICIES) after
    grading; :func:`grade_report` leaves the drawing to the caller.
    """
    report, record = grade_report(lab, submission, hidden_dir, isolation, limits, robot, trusted)
    if figures_dir is not None:
        draw_figures(plan_figures(report, record, Path(figures_dir) / record["submission"], figures, videos), videos)
    return clean_data(record)


def grade_report(lab, submission: str | Path, hidden_dir: str | Path | None = None, isolation: str = "auto",
                 limits: Limits | None = None, robot: str | None = None, trusted: bool = False):
    """(the LabReport, its record) for ``submission``, graded in isolation; no figures drawn."""
    path = Path(submission)
    if not path.exists():
        raise GradingError(f"{path}: submission: expected a .py file or a folder, found nothing")
    lab = load_lab(lab)
    # never readable by the submission: every lab's reference and spec (this lab's folder too,
    # should it live outside the repository) and the hidden courses
    forbidden = [LABS_DIR.resolve(), lab.directory.resolve()] + ([Path(hidden_dir).resolve()] if hidden_dir else [])
    forbidden = _outermost(forbidden, hidden_already=PACKAGE_DIR)
    if hidden_dir is not None:
        lab = with_hidden(lab, hidden_dir)
    name = submission_name(path)
    try:
        with IsolatedSubmission(path, limits or lab_limits(lab), isolation, forbidden=forbidden,
                                trusted=trusted) as student:
            report = run_checks(lab, student, include_hidden=True, robot=robot)
            isolation_used = student.isolation_used
    except SandboxError as exc:
        raise GradingError(f"{path}: isolation: {exc}") from None
    record = report.to_dict()
    record.update(submission=name, digest=submission_digest(path), isolation=isolation_used)
    for entry in record["tests"]:
        entry["figures"], entry["viewers"] = [], []
    return report, record


@dataclass(frozen=True)
class FigureJob:
    """One failed run to draw: its summary figure, its step-through page, and on request its
    video (the file stem's ``.png``, ``.html``, ``.mp4``); ``entries`` are the record's tests
    that list it (a drawing that fails is noted there)."""

    run: object  # a LabRun
    stem: Path
    entries: list


def _drawable(run):
    """The run to draw: itself, or where the student's code failed, the run as far as it got
    (None: nothing to draw)."""
    if run.trajectory is not None:
        return run
    partial = getattr(run, "partial", None)
    return None if partial is None else replace(run, result=partial)


def _worst(test) -> list[int]:
    """Indices of a failed test's failed runs, worst first (least credit, then the first)."""
    verdicts = test.run_passed or (False,) * len(test.runs)
    credit = getattr(test, "run_credit", ()) or (0.0,) * len(test.runs)
    failed = [i for i, (run, ok) in enumerate(zip(test.runs, verdicts)) if not ok and _drawable(run) is not None]
    return sorted(failed, key=lambda i: (credit[i], i))


def plan_figures(report, record: dict, folder: Path, policy: str = "worst", videos: bool = False) -> list[FigureJob]:
    """Name the figures of failed runs in ``record`` (each failed test lists its own, and the run's
    own record points at them) and return what to draw. ``policy``: "worst" — the worst failed run
    of each failed test; "all" — every failed run; "none". A run is drawn once, however many tests
    chose it (``<course set>-<run>.png``, the run counted from 0; ``.html``, and ``.mp4`` with ``videos``)."""
    if policy not in FIGURE_POLICIES:
        raise GradingError(f"figures: expected one of {', '.join(FIGURE_POLICIES)}, got {policy!r}")
    jobs: dict[tuple[str, int], FigureJob] = {}
    for test, entry in zip(report.tests, record["tests"]):
        entry["figures"], entry["viewers"] = [], []
        if test.passed or policy == "none":
            continue
        chosen = _worst(test)
        for i in chosen[:1] if policy == "worst" else chosen:
            run = test.runs[i]
            key = (run.course_set.name, i)  # a test's runs are its course set's, in order
            if key not in jobs:
                # numbered from 0 by the run's place in its set, as the random runs' labels are ("empty #2")
                jobs[key] = FigureJob(_drawable(run), folder / f"{_safe_name(key[0])}-{key[1]}", [])
            jobs[key].entries.append(entry)
            stem = jobs[key].stem
            entry["figures"].append(str(stem.with_suffix(".png")))
            if videos:
                entry["figures"].append(str(stem.with_suffix(".mp4")))
            entry["viewers"].append(str(stem.with_suffix(".html")))
            if i < len(entry.get("runs", ())):  # the run's own record points at its pictures too
                entry["runs"][i].update(figure=str(stem.with_suffix(".png")), viewer=str(stem.with_suffix(".html")))
    return list(jobs.values())


def draw_figures(jobs: list[FigureJob], videos: bool = False) -> list[str]:
    """Draw what :func:`plan_figures` named: each run's summary PNG and step-through page (and its
    video with ``videos``). A drawing that fails costs that picture only, noted in its tests."""
    files = []
    for job in jobs:
        notes: dict = {}
        drawn, page = _draw(job.run, job.stem, videos, notes)
        files += drawn + ([page] if page else [])
        for entry in job.entries:
            entry.setdefault("figure_notes", []).extend(notes.get("figure_notes", []))
            if not entry["figure_notes"]:
                del entry["figure_notes"]
    return files


def _draw(run, stem: Path, videos: bool, entry: dict) -> tuple[list[str], str | None]:
    """The run's figure, viewer page (and video); a drawing that fails on the student's data (a
    wheel speed of 9e307 makes a singular matrix) costs that picture only, with a note, never the
    grade."""
    from ..render.summary import save_summary_figure
    from ..render.viewer import write_lab_viewer

    files, page = [], None
    if run.trajectory is not None:
        try:
            page = str(write_lab_viewer(run, stem.with_suffix(".html")))  # a step-through page
        except Exception as exc:  # the grader's own drawing failed: note it and go on
            entry.setdefault("figure_notes", []).append(_drawing_failed(stem.with_suffix(".html"), exc))
        try:
            files.append(str(save_summary_figure(run.course.world, run.trajectory, stem.with_suffix(".png"))))
            if videos:
                from ..render.video import render_video

                files.append(str(render_video(run.course.world, run.trajectory, stem.with_suffix(".mp4"),
                                              speedup=4.0, progress=False)))
        except Exception as exc:
            entry.setdefault("figure_notes", []).append(_drawing_failed(stem, exc))
    answers = getattr(run, "answers", None)  # lab 6: the student's paths on the map, OMPL's, the shortest
    if answers is not None:
        from ..render.paths_figure import run_paths, save_paths_figure

        paths = stem.with_name(stem.name + "-paths.png")
        try:
            files.append(str(save_paths_figure(answers.course.grid, run_paths(run), paths,
                                               f"{run.course.label}: your path, OMPL's and the shortest")))
        except Exception as exc:
            entry.setdefault("figure_notes", []).append(_drawing_failed(paths, exc))
    return files, page


def _drawing_failed(stem: Path, exc: Exception) -> str:
    return clean_text(f"the figure of {stem.name} could not be drawn ({type(exc).__name__}: {exc})",
                      lines=False)[:300]


def _safe_name(text: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in text) or "run"
