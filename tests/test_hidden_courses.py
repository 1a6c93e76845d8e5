"""The instructor's courses: ``--hidden DIR``, paths in a spec, ``sandbox lab validate`` and grading
that refuses a course the lab's own reference cannot pass (the spec's fault, never a student's)."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from sandbox.grading.batch import grade_batch
from sandbox.grading.grade import InstructorError
from sandbox.grading.validate import validate_lab
from sandbox.labs import load_lab

ROOT = Path(__file__).resolve().parent.parent

# a hidden test lab 2's reference cannot pass: three commands in half a second
RUSHED_LAB2 = """
[courses.rushed]
kind = "three_commands"
position_tolerance = 0.02
heading_tolerance = 0.05
time_limit = 0.5
runs = [{ world = "empty", label = "too little time", start = [0.5, 0.5, 0.0], goal = [1.5, 1.2, 1.5708] }]

[[tests]]
name = "rushed"
check = "reach"
courses = "rushed"
points = 5
"""


def sandbox_cli(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "sandbox", *args], capture_output=True, text=True, cwd=cwd,
                          timeout=600)


@pytest.fixture
def rushed(tmp_path) -> Path:
    folder = tmp_path / "hidden"
    folder.mkdir()
    (folder / "lab2_ik_three_command.toml").write_text(RUSHED_LAB2)
    return folder


def test_lab_validate_names_the_course_the_reference_cannot_pass(rushed):
    result = validate_lab(2, rushed)
    assert not result.ok and [p.tests for p in result.problems] == [("rushed",)]
    assert "course set 'rushed', run 1 (too little time" in str(result.problems[0])
    run = sandbox_cli("lab", "validate", "2", "--hidden", str(rushed))
    assert run.returncode == 3, run.stderr
    assert "cannot pass 1 course(s)" in run.stdout and "too little time" in run.stdout and "(fails rushed)" in run.stdout
    fair = sandbox_cli("lab", "validate", "2")
    assert fair.returncode == 0 and "the spec is fair" in fair.stdout


def test_grade_batch_refuses_an_unfair_spec_before_grading_anyone(rushed, tmp_path):
    folder = tmp_path / "class"
    folder.mkdir()
    shutil.copy(load_lab(2).solution_path, folder / "ada.py")
    with pytest.raises(InstructorError, match="course set 'rushed', run 1 .*no student could"):
        grade_batch(2, folder, tmp_path / "out", jobs=1, hidden_dir=rushed, figures=False, progress=False)
    assert not (tmp_path / "out" / "reports").exists()
