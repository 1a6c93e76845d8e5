"""Batch grading: a gradebook per folder, resumable after a SIGKILL, local or on a Dask cluster."""

import csv
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from sandbox.grading.batch import grade_batch
from sandbox.labs import load_lab

LAB = 2
ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def submissions(tmp_path_factory) -> Path:
    """Five submissions: the reference, the template, a syntax error, a mistake, a folder."""
    folder = tmp_path_factory.mktemp("submissions")
    lab = load_lab(LAB)
    shutil.copy(lab.solution_path, folder / "ada.py")
    shutil.copy(lab.template_path, folder / "bert.py")
    (folder / "cleo.py").write_text("def inverse_kinematics(x_dot, theta_dot, r, d)\n    return 0, 0\n")
    text = lab.solution_path.read_text().replace("math.atan2(", "_atan_(")
    (folder / "dana.py").write_text("import math\n\ndef _atan_(y, x):\n    return math.atan(y / x) if x else math.copysign(math.pi / 2, y)\n\n" + text)
    (folder / "emil").mkdir()
    shutil.copy(lab.solution_path, folder / "emil" / "solution.py")
    return folder


def read_gradebook(path: Path) -> list[list[str]]:
    with open(path, newline="") as fh:
        return list(csv.reader(fh))


@pytest.fixture(scope="module")
def uninterrupted(submissions, tmp_path_factory) -> list[list[str]]:
    out = tmp_path_factory.mktemp("uninterrupted")
    result = grade_batch(LAB, submissions, out, jobs=2, figures=False, progress=False)
    assert result.graded == 5 and result.skipped == 0
    return read_gradebook(result.gradebook)


def test_gradebook_has_a_row_per_submission_and_a_column_per_test(uninterrupted):
    header, *rows = uninterrupted
    assert header[0] == "submission" and header[-3:] == ["score", "max_score", "error"]
    assert [row[0] for row in rows] == ["ada", "bert", "cleo", "dana", "emil"]
    scores = {row[0]: float(row[-3]) for row in rows}
    maximum = float(rows[0][-2])
    assert scores["ada"] == scores["emil"] == maximum
    assert scores["bert"] == 0 and scores["cleo"] == 0
    assert 0 < scores["dana"] < maximum
    cleo = next(row for row in rows if row[0] == "cleo")
    assert "line 1" in cleo[-1] and "SyntaxError" in cleo[-1]


def test_rerun_grades_nothing_twice(submissions, tmp_path, uninterrupted):
    first = grade_batch(LAB, submissions, tmp_path, jobs=1, figures=False, progress=False)
    stale = tmp_path / "reports" / ".ada.json.x1y2.tmp"  # what a kill during write_atomic leaves
    stale.write_text('{"half": ')
    again = grade_batch(LAB, submissions, tmp_path, jobs=1, figures=False, progress=False)
    assert not stale.exists()
    assert (first.graded, again.graded, again.skipped) == (5, 0, 5)
    assert read_gradebook(again.gradebook) == uninterrupted
    # a changed submission is graded again, the rest are not
    (submissions / "bert.py").write_text((submissions / "ada.py").read_text())
    try:
        changed = grade_batch(LAB, submissions, tmp_path, jobs=1, figures=False, progress=False)
        assert (changed.graded, changed.skipped) == (1, 4)
    finally:
        shutil.copy(load_lab(LAB).template_path, submissions / "bert.py")


def test_sigkill_mid_batch_then_restart_gives_the_same_gradebook(submissions, tmp_path, uninterrupted):
    out = tmp_path / "out"
    command = [sys.executable, "-m", "sandbox", "grade-batch", str(LAB), str(submissions), "--out", str(out),
               "--jobs", "2", "--no-figures"]
    process = subprocess.Popen(command, cwd=ROOT, start_new_session=True, stdout=subprocess.DEVNULL,
                               stderr=subprocess.DEVNULL)
    reports = out / "reports"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and len(list(reports.glob("*.json"))) < 1:
        time.sleep(0.02)
    os.killpg(process.pid, signal.SIGKILL)
    process.wait()
    done_before = len(list(reports.glob("*.json")))
    assert 1 <= done_before < 5, "the kill should land mid-batch"
    assert not (out / "gradebook.csv").exists()
    restarted = subprocess.run(command, cwd=ROOT, capture_output=True, text=True)
    assert restarted.returncode == 0, restarted.stderr
    assert f"{5 - done_before} graded now, {done_before} already graded" in restarted.stdout
    assert read_gradebook(out / "gradebook.csv") == uninterrupted
    assert not list(out.rglob("*.tmp"))


def test_dask_backend_equals_local_even_when_a_worker_is_killed(submissions, tmp_path, uninterrupted):
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        plain = grade_batch(LAB, submissions, tmp_path / "plain", backend="dask", scheduler=cluster.scheduler_address,
                            figures=False, progress=False)
        assert read_gradebook(plain.gradebook) == uninterrupted

        recorded: list[str] = []
        pids = list(client.run(os.getpid).values())

        def kill_a_worker(record):
            recorded.append(record["submission"])
            if len(recorded) == 1:
                os.kill(pids[0], signal.SIGKILL)

        killed = grade_batch(LAB, submissions, tmp_path / "killed", backend="dask",
                             scheduler=cluster.scheduler_address, figures=False, progress=False,
                             on_record=kill_a_worker)
    assert sorted(recorded) == ["ada", "bert", "cleo", "dana", "emil"]  # each exactly once
    assert killed.graded == 5
    assert read_gradebook(killed.gradebook) == uninterrupted
