"""Grade reports: the readable text, the JSON record, and Gradescope's ``results.json``.

Everything here is a pure function of a graded submission's record (a plain dict), so a report
written by a batch worker and one written by ``sandbox grade`` are the same to the last digit.
Every output cleans the record's strings first (:mod:`.safe_text`): a submission's text can
never move a terminal's cursor, recolour it, or inject markup.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any

from .safe_text import clean_data, clean_text

__all__ = ["gradescope_failure", "gradescope_results", "text_report", "write_atomic", "write_json"]


# Gradescope's test visibilities: hidden tests show once the grades are published.
VISIBLE, HIDDEN = "visible", "after_published"


def write_atomic(path: str | Path, text: str) -> Path:
    """Write a file so that a reader (or a restart after a kill) sees all of it or none of it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.fchmod(fd, 0o666 & ~_umask())  # mkstemp's 0600 → the umask's, as every other output file
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    return path


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def write_json(path: str | Path, data: Any) -> Path:
    """Pretty, sorted JSON; control characters escaped by the encoder, any string cleaned."""
    return write_atomic(path, json.dumps(clean_data(data), indent=2, sort_keys=True, ensure_ascii=False) + "\n")


def _header_notes(record: dict, verbose: bool = False) -> list[str]:
    """The lines above the tests: isolation used (its name; ``verbose``: in full), a file that did
    not load, a grader failure."""
    notes = []
    if record.get("isolation"):
        notes.append(f"isolation: {record['isolation'] if verbose else record['isolation'].split(' (')[0]}")
    if record.get("load_error"):
        notes.append(f"cannot load the submission: {record['load_error']}")
        notes.append("fix this first: no test could run")
    if record.get("error"):
        notes.append(f"grading failed: {record['error']}")
    return notes


def text_report(record: dict, verbose: bool = False) -> str:
    """The report a student reads: per test PASS/FAIL, points, feedback and a hint (``verbose``:
    the isolation in full, as the JSON record has it)."""
    record = clean_data(record)
    lines = [f"Lab {record['lab']}: {record['title']} — {record['submission']}"]
    lines += [f"  {line}" for line in _header_notes(record, verbose)]
    tests = record.get("tests", [])
    width = max([len(t["name"]) for t in tests] + [10])
    said: dict[str, str] = {}  # a hint or picture already printed → the test it is under
    for t in tests:
        mark = "PASS" if t["passed"] else "FAIL"
        hidden = " (hidden)" if t.get("hidden") else ""
        lines.append(f"  {mark}  {t['name']:<{width}} {t['score']:5.1f} / {t['max_score']:<4g}{hidden}")
        if record.get("load_error") and t.get("feedback") == record["load_error"]:
            continue  # said once above
        for line in (t.get("feedback") or "").splitlines():
            lines.append(f"        {line}")
        if t.get("hint") and not t["passed"]:
            earlier = said.setdefault(t["hint"], t["name"])
            lines.append(f"        hint: {t['hint']}" if earlier == t["name"] else f"        hint: as under {earlier}")
        pictures = [("figure", f) for f in t.get("figures", [])] + [("viewer", v) for v in t.get("viewers", [])]
        shown = [(kind, path) for kind, path in pictures if said.setdefault(path, t["name"]) == t["name"]]
        lines += [f"        {kind}: {path}" for kind, path in shown]
        repeated = [(kind, path) for kind, path in pictures if (kind, path) not in shown]
        if repeated:
            kinds = " and ".join(sorted({kind for kind, _ in repeated}))
            lines.append(f"        {kinds}: the same run as under {said[repeated[0][1]]}")
        for note in t.get("figure_notes", []):
            lines.append(f"        figure: {note}")
    lines.append(f"  score {record['score']:g} / {record['max_score']:g}")
    return "\n".join(line.rstrip() for line in lines)


def gradescope_results(record: dict, execution_time: float) -> dict:
    """Gradescope's autograder ``results.json`` for one graded submission (plain text output)."""
    record = clean_data(record)
    tests = []
    for t in record.get("tests", []):
        output = t.get("feedback") or ""
        if t.get("hint") and not t["passed"]:
            output += f"\nhint: {t['hint']}"
        tests.append({
            "name": t["name"],
            "score": t["score"],
            "max_score": t["max_score"],
            "status": "passed" if t["passed"] else "failed",
            "output": output.strip(),
            "visibility": HIDDEN if t.get("hidden") else VISIBLE,
            "output_format": "text",
        })
    header = [f"Lab {record['lab']}: {record['title']}", *_header_notes(record)]
    return {
        "score": record["score"],
        "execution_time": round(execution_time, 3),
        "output": "\n".join(header),
        "output_format": "text",
        "test_output_format": "text",
        "visibility": "visible",
        "stdout_visibility": "hidden",
        "tests": tests,
    }


def gradescope_failure(message: str, execution_time: float) -> dict:
    """Gradescope's ``results.json`` when the submission could not be graded at all (no tests)."""
    return {
        "score": 0.0,
        "execution_time": round(execution_time, 3),
        "output": f"The submission could not be graded: {clean_text(message)}",
        "output_format": "text",
        "visibility": "visible",
        "stdout_visibility": "hidden",
        "tests": [],
    }


def gradescope_config_failure(reason: str, execution_time: float) -> dict:
    """Gradescope's ``results.json`` when the instructor's side is at fault (a bad spec or course,
    a broken bundle): the student reads that it is not their fault; the reason is in a test only
    instructors see (Gradescope's ``hidden`` visibility)."""
    return {
        "score": 0.0,
        "execution_time": round(execution_time, 3),
        "output": ("Grading failed through no fault of yours: the autograder is misconfigured. Your submission "
                   "was received but not graded; your instructor can see why and will regrade it."),
        "visibility": "visible",
        "stdout_visibility": "hidden",
        "tests": [{"name": "autograder configuration (instructors only)", "score": 0.0, "max_score": 0.0,
                   "status": "failed", "output": reason, "visibility": "hidden"}],
    }
