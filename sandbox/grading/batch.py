"""Grade a folder of submissions in parallel, resumably, into a gradebook.

Every submission's record is written atomically to ``OUT/reports/<name>.json`` the moment it is
graded, with the digest of its files and of the lab, and a MAC keyed by a secret kept in
``OUT/.grader-key`` (mode 0600; no submission's process can reach OUT). A batch killed half-way
and started again skips what is already graded — a record whose MAC, submission digest and spec
digest all still match — and grades the rest: nothing lost, nothing graded twice, nothing
forged kept. Staging folders a killed batch left are removed at the next start. The gradebook CSV is rebuilt from the records at the end, atomically too. Work runs on a
local process pool by default, or on a Dask cluster (:mod:`.distributed`).
"""

from __future__ import annotations

import csv
import hashlib
import hmac
import io
import json
import os
import secrets
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path
from typing import Callable, Iterable

from ..labs import load_lab, with_hidden
from ..progress import Progress
from .distributed import run_on_dask
from .grade import FIGURE_POLICIES, GradingError, grade_submission, submission_digest, submission_name
from .class_report import ClassReport, write_class_report
from .isolation import SandboxError, boundary_for
from .report import text_report, write_atomic, write_json
from .safe_text import clean_data, csv_cell, safe_name
from .staging import clean_stale

__all__ = [
    "BatchResult", "Job", "already_graded", "find_submissions", "grade_batch", "grade_job", "nothing_to_grade",
    "lab_digest", "plan_jobs", "remove_stale_temporaries", "save_record", "write_gradebook",
]


@dataclass(frozen=True)
class Job:
    """One submission to grade."""

    name: str
    path: str
    key: str  # digest of the submission and the lab; a record with this key is final
    digest: str = ""  # the submission's own digest
    spec: str = ""  # the lab's digest (spec, reference, hidden courses)


@dataclass(frozen=True)
class BatchResult:
    gradebook: Path
    graded: int  # graded in this call
    skipped: int  # already graded before (resumed)
    failed: int  # the grader itself failed on these (recorded with the reason)
    report: "ClassReport | None" = None  # the class report written beside the gradebook


def find_submissions(folder: Path) -> list[Path]:
    """Each .py file and each sub-folder of ``folder`` is one submission (hidden names skipped)."""
    if not folder.is_dir():
        raise GradingError(f"{folder}: submissions: expected a folder of .py files or sub-folders")
    return sorted(p for p in folder.iterdir()
                  if not p.name.startswith((".", "_")) and (p.is_dir() or p.suffix == ".py"))


def nothing_to_grade(folder: Path) -> str:
    """The one line for a submissions folder without a submission in it: what it holds instead."""
    others = sorted(safe_name(p.name) for p in folder.iterdir())  # names from the class: shown clean
    held = "it is empty" if not others else (f"it holds only {', '.join(others[:3])}"
                                            f"{f' and {len(others) - 3} more' if len(others) > 3 else ''}")
    return (f"{folder}: submissions: expected one .py file or sub-folder per submission (names not starting with "
            f"'.' or '_'), found none ({held})")


def lab_digest(lab, hidden_dir: str | Path | None) -> str:
    """Digest of the lab's spec, reference and hidden courses: a change regrades everything."""
    digest = hashlib.sha256()
    files = sorted(p for p in lab.directory.rglob("*") if p.is_file() and "__pycache__" not in p.parts)
    if hidden_dir:
        files += sorted(p for p in Path(hidden_dir).rglob("*") if p.is_file())
    for f in files:
        digest.update(f.name.encode() + b"\0" + f.read_bytes())
    return digest.hexdigest()


def plan_jobs(lab, submissions: Iterable[Path], hidden_dir) -> list[Job]:
    lab_key = lab_digest(lab, hidden_dir)
    jobs, seen = [], set()
    for path in submissions:
        name = submission_name(path)
        if name in seen:
            raise GradingError(f"{path}: submission: two submissions are named {name!r}")
        seen.add(name)
        digest = submission_digest(path)
        key = hashlib.sha256((lab_key + digest).encode()).hexdigest()
        jobs.append(Job(name, str(path), key, digest, lab_key))
    return jobs


def _record_path(out: Path, name: str) -> Path:
    return out / "reports" / f"{name}.json"


def batch_secret(out: Path) -> bytes:
    """The batch's MAC key (made on first use): only the grader ever reads it."""
    path = out / ".grader-key"
    try:
        key = path.read_bytes()
        if len(key) >= 32:
            return key
    except OSError:
        pass
    out.mkdir(parents=True, exist_ok=True)
    key = secrets.token_bytes(32)
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    with os.fdopen(fd, "wb") as fh:
        fh.write(key)
    return key


def record_mac(secret: bytes, record: dict) -> str:
    body = {k: v for k, v in record.items() if k != "mac"}
    text = json.dumps(clean_data(body), sort_keys=True, ensure_ascii=False, separators=(",", ":"))
    return hmac.new(secret, text.encode(), hashlib.sha256).hexdigest()


def already_graded(out: Path, job: Job, secret: bytes | None = None) -> bool:
    """A record of this very submission and spec, written by this batch's grader (MAC checks)."""
    path = _record_path(out, job.name)
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError, UnicodeDecodeError):
        return False
    if not isinstance(record, dict) or record.get("key") != job.key:
        return False
    if secret is not None and not (
            isinstance(record.get("mac"), str) and hmac.compare_digest(record["mac"], record_mac(secret, record))
            and record.get("digest") == job.digest and record.get("spec_digest") == job.spec):
        return False
    return True


def grade_job(lab_name: int | str | Path, job: Job, hidden_dir: str | None, isolation: str, figures: str | None,
              trusted: bool = False, policy: str = "worst") -> dict:
    """Grade one job (runs in a worker process). A grader failure becomes a record, not a crash."""
    started = time.perf_counter()
    try:
        record = grade_submission(lab_name, job.path, hidden_dir=hidden_dir, isolation=isolation, figures_dir=figures,
                                  trusted=trusted, figures=policy)
    except Exception as exc:  # the batch goes on; the record says why
        lab = load_lab(lab_name)
        if hidden_dir is not None:  # the same maximum as the records graded on the hidden tests too
            try:
                lab = with_hidden(lab, hidden_dir)
            except Exception:
                pass
        record = {"lab": lab.number, "title": lab.title, "submission": job.name, "score": 0.0,
                  "max_score": lab.points, "tests": [], "passed": False,
                  "error": f"the grader failed: {type(exc).__name__}: {exc}"}
    record.update(key=job.key, digest=job.digest, spec_digest=job.spec)
    record["grading_seconds"] = round(time.perf_counter() - started, 2)  # measured, not part of the grade
    return clean_data(record)


def save_record(out: Path, record: dict, secret: bytes | None = None) -> None:
    if secret is not None:
        record = dict(record, mac=record_mac(secret, record))
    write_json(_record_path(out, record["submission"]), record)
    write_atomic(out / "reports" / f"{record['submission']}.txt", text_report(record) + "\n")


def remove_stale_temporaries(out: Path) -> None:
    """Delete the half-written temporary files a killed batch left behind (``write_atomic``'s
    ``.NAME.XXXX.tmp``): they were never renamed into place, so nothing graded is lost."""
    if out.is_dir():
        for stale in out.rglob(".*.tmp"):
            stale.unlink(missing_ok=True)


def previous_scores(out: Path, jobs: Iterable[Job]) -> dict[str, float]:
    """The scores in the records these jobs will replace (a regrade), by submission."""
    scores = {}
    for job in jobs:
        try:
            scores[job.name] = float(json.loads(_record_path(out, job.name).read_text())["score"])
        except (OSError, ValueError, KeyError, TypeError):
            pass
    return scores


def write_gradebook(out: Path, jobs: list[Job]) -> Path:
    """One row per submission, a column per test (scores), then the total; sorted by name."""
    records = [json.loads(_record_path(out, job.name).read_text()) for job in jobs]
    test_names: list[str] = []
    for record in records:
        for t in record.get("tests", []):
            if t["name"] not in test_names:
                test_names.append(t["name"])
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow([csv_cell(c) for c in ["submission", *test_names, "score", "max_score", "error"]])
    for record in sorted(records, key=lambda r: r["submission"]):
        scores = {t["name"]: t["score"] for t in record.get("tests", [])}
        writer.writerow([csv_cell(record["submission"]), *(f"{scores.get(n, 0.0):g}" for n in test_names),
                         f"{record['score']:g}", f"{record['max_score']:g}",
                         csv_cell(record.get("error") or record.get("load_error") or "")])
    return write_atomic(out / "gradebook.csv", buffer.getvalue())


def grade_batch(lab, folder: str | Path, out: str | Path, jobs: int = 2, hidden_dir: str | Path | None = None,
                isolation: str = "auto", trusted: bool = False, figures: bool | str = True, backend: str = "local", scheduler: str | None = None,
                progress: bool | None = None, on_record: Callable[[dict], None] | None = None) -> BatchResult:
    """Grade every submission in ``folder`` into ``out`` (reports/, figures/, gradebook.csv)."""
    if scheduler is not None and backend != "dask":
        raise GradingError(f"--scheduler {scheduler}: expected only with --backend dask")
    lab = load_lab(lab)
    try:  # no boundary for untrusted code: refuse the whole batch up front, in one line
        boundary_for(isolation, trusted=trusted)
    except SandboxError as exc:
        raise GradingError(f"--isolation {isolation}: {exc}") from None
    submissions = find_submissions(Path(folder))
    if not submissions:  # refused before anything is written
        raise GradingError(nothing_to_grade(Path(folder)))
    out = Path(out)
    remove_stale_temporaries(out)
    clean_stale()  # staging folders of a batch that was killed with its reapers
    secret = batch_secret(out)
    all_jobs = plan_jobs(lab, submissions, hidden_dir)
    todo = [job for job in all_jobs if not already_graded(out, job, secret)]
    previous = previous_scores(out, todo)
    spec_digest = lab_digest(lab, hidden_dir)
    if todo:  # a spec whose own reference fails a course is refused before any student is graded
        from .validate import ensure_fair_once

        ensure_fair_once(lab, hidden_dir, spec_digest, out / "spec-validated.txt")
    skipped = len(all_jobs) - len(todo)
    hidden = str(hidden_dir) if hidden_dir else None
    policy = {True: "worst", False: "none"}[figures] if isinstance(figures, bool) else figures
    if policy not in FIGURE_POLICIES:
        raise GradingError(f"figures: expected one of {', '.join(FIGURE_POLICIES)}, got {policy!r}")
    figures = policy != "none"
    figures_dir = str(out / "figures") if figures else None
    bar = Progress(len(todo), f"grading lab {lab.number}", sys.stderr.isatty() if progress is None else progress,
                   unit="submissions", rate_unit="per s")
    failed = 0

    def finish(record: dict) -> None:
        nonlocal failed
        failed += bool(record.get("error"))
        record["spec_digest"] = spec_digest  # a changed spec changes every key: everyone is regraded
        save_record(out, record, secret)
        bar.update()
        if on_record is not None:
            on_record(record)

    # workers load the lab from its folder: a lab spec outside labs/ is graded as given
    args = (str(lab.directory), hidden, isolation, figures_dir, trusted, policy)
    if backend not in ("local", "dask"):
        raise GradingError(f"--backend: expected 'local' or 'dask', got {backend!r}")
    if backend == "dask" and todo:
        run_on_dask(grade_job, todo, args, finish, scheduler=scheduler, workers=jobs)
    elif jobs <= 1 or not todo:
        for job in todo:
            finish(grade_job(args[0], job, *args[1:]))
    else:
        with ProcessPoolExecutor(max_workers=jobs, mp_context=get_context("spawn")) as pool:
            futures = [pool.submit(grade_job, args[0], job, *args[1:]) for job in todo]
            for future in as_completed(futures):
                finish(future.result())
    bar.close()
    gradebook = write_gradebook(out, all_jobs)
    records = [json.loads(_record_path(out, job.name).read_text()) for job in all_jobs]
    report = write_class_report(out, records, previous, figure=figures) if records else None
    return BatchResult(gradebook, len(todo), skipped, failed, report)
