"""The class report of grade-batch: numbers on a class with known scores, the LMS gradebook, the
figure, and the regrade diff after a spec change."""

import csv
import io
import json
import shutil

import numpy as np
import pytest

from sandbox.grading.batch import grade_batch
from sandbox.grading.class_report import (class_report_text, lms_gradebook, score_changes, summarise,
                                          write_class_report)
from sandbox.labs import load_lab


def _record(name, ik, errors, mistakes=(), seconds=1.0, error=None):
    tests = [{"name": "inverse_kinematics", "score": ik, "max_score": 20.0, "passed": ik == 20.0, "mistakes": []},
             {"name": "pose_errors", "score": errors, "max_score": 20.0, "passed": errors == 20.0,
              "mistakes": list(mistakes)}]
    return {"submission": name, "score": ik + errors, "max_score": 40.0, "passed": ik + errors == 40.0,
            "tests": [] if error else tests, "grading_seconds": seconds, "error": error}


# scores 0, 10, 20, 30, 40: mean 20, median 20, quartiles 10 and 30
CLASS = [
    _record("ana", 20.0, 20.0, seconds=2.0),
    _record("ben", 20.0, 10.0, mistakes=["alpha_sign"], seconds=9.5),
    _record("cai", 20.0, 0.0, mistakes=["alpha_sign", "no_wrap"], seconds=4.0),
    _record("dee", 10.0, 0.0, mistakes=["alpha_sign"], seconds=0.5),
    _record("=HYPERLINK(1)", 0.0, 0.0, seconds=3.0, error="RuntimeError: the grader broke"),
]


def test_class_numbers_on_known_scores():
    s = summarise(CLASS)
    assert (s.count, s.max_score, s.full_marks) == (5, 40.0, 1)
    assert (s.mean, s.median, s.q1, s.q3) == (20.0, 20.0, 10.0, 30.0)
    assert [(t.name, t.passed, t.total) for t in s.tests] == [("inverse_kinematics", 3, 5), ("pose_errors", 1, 5)]
    assert [(m.name, m.students) for m in s.mistakes] == [("alpha_sign", ("ben", "cai", "dee")), ("no_wrap", ("cai",))]
    assert s.slowest == (("ben", 9.5), ("cai", 4.0), ("=HYPERLINK(1)", 3.0))
    assert s.not_graded == ("=HYPERLINK(1)",)
    text = class_report_text(s)
    assert "mean 20, median 20, quartiles 10 – 30" in text
    assert "inverse_kinematics    3 of 5    60.0 %" in text
    assert "alpha_sign: 3 student(s) — ben, cai, dee" in text
    assert "slowest to grade: ben 9.5 s, cai 4.0 s" in text


def test_lms_gradebook_is_student_id_then_a_column_per_test_then_the_total():
    rows = list(csv.reader(io.StringIO(lms_gradebook(CLASS))))
    assert rows[0] == ["Student ID", "inverse_kinematics (20 pts)", "pose_errors (20 pts)", "Total (40 pts)"]
    assert rows[1:] == [["'=HYPERLINK(1)", "0", "0", "0"], ["ana", "20", "20", "40"], ["ben", "20", "10", "30"],
                        ["cai", "20", "0", "20"], ["dee", "10", "0", "10"]]


def test_score_changes_name_who_changed_and_by_how_much():
    changes = score_changes({"ana": 40.0, "ben": 20.0, "dee": 15.5, "gone": 3.0}, CLASS)
    assert [(c.submission, c.before, c.after, c.delta) for c in changes] == [("ben", 20.0, 30.0, 10.0),
                                                                             ("dee", 15.5, 10.0, -5.5)]
    assert "ben: 20 → 30 (+10)" in class_report_text(summarise(CLASS), changes)


def test_class_report_files_beside_the_gradebook(tmp_path):
    report = write_class_report(tmp_path, CLASS)
    assert [f.name for f in report.files] == ["class-report.txt", "class-report.json", "class-report.png",
                                              "gradebook-import.csv"]
    data = json.loads((tmp_path / "class-report.json").read_text())
    assert data["median"] == 20.0 and data["mistakes"][0]["students"] == ["ben", "cai", "dee"]
    from matplotlib.image import imread

    pixels = imread(tmp_path / "class-report.png")
    assert pixels.shape[1] == 1100 and len(np.unique(pixels[..., :3].reshape(-1, 3), axis=0)) > 8  # drawn
    with pytest.raises(ValueError):
        summarise([])


def test_regrade_after_a_spec_change_regrades_everyone_and_prints_the_change(tmp_path):
    """A lab folder outside labs/ whose spec changes between two batches: every record is graded
    again, carries the new spec digest, and the class report names whose score moved."""
    lab = tmp_path / "lab2"
    shutil.copytree(load_lab(2).directory, lab)
    folder = tmp_path / "class"
    folder.mkdir()
    shutil.copy(lab / "solution.py", folder / "ada.py")
    shutil.copy(lab / "template.py", folder / "bert.py")
    out = tmp_path / "out"
    first = grade_batch(lab, folder, out, jobs=1, figures=False, progress=False)
    assert first.graded == 2 and first.report.changes == ()
    digest = json.loads((out / "reports" / "ada.json").read_text())["spec_digest"]
    spec = lab / "lab.toml"
    spec.write_text(spec.read_text().replace("cases = 100\nseed = 201\npoints = 15", "cases = 100\nseed = 201\npoints = 30"))
    second = grade_batch(lab, folder, out, jobs=1, figures=False, progress=False)
    assert (second.graded, second.skipped) == (2, 0)
    assert json.loads((out / "reports" / "bert.json").read_text())["spec_digest"] != digest
    assert [(c.submission, c.delta) for c in second.report.changes] == [("ada", 15.0)]
    assert "ada: " in second.report.text and "(+15)" in second.report.text
    assert (out / "gradebook-import.csv").read_text().splitlines()[1].startswith("ada,30,")
