"""Labs are data: a lab folder made here, in a temporary directory, is listed, checked, run and
graded without a line of Python changed — its number, student functions and classes, their
signatures and the odometry functions its open-loop runs call all come from its lab.toml."""

from __future__ import annotations

import contextlib
import io
import json
from pathlib import Path

import pytest

from sandbox.cli import main
from sandbox.grading.checks import run_checks
from sandbox.grading.grade import grade_submission
from sandbox.labs import LABS_DIR, lab_folders, load_lab, run_course, run_lab_course

STEER = "class Steer: __init__(self, robot, goal); step(self, obs) -> [phi_l, phi_r]"

SPEC = f"""\
number = 9
title = "Dead reckoning, then steering"
summary = "Odometry from the encoders, and a feedback controller named Steer."
robot = "e-puck"

[student]
functions = ["inverse_kinematics", "odometry_from_encoders"]
classes = ["Steer"]
odometry = {{ odometry_from_encoders = "encoder_ticks" }}
signatures = {{ Steer = "{STEER}" }}

[run]
courses = "hop"

[courses.drive]
kind = "open_loop"
true_pose = false
commands = "4,4,1.5;-2,2,1"
runs = [{{ world = "empty", label = "forward and turn", start = [0.5, 0.5, 0.0] }}]

[courses.hop]
kind = "controller"
entry = "Steer"
position_tolerance = 0.02
heading_tolerance = 0.1
time_limit = 20.0
runs = [{{ world = "empty", label = "a short hop", start = [1.0, 1.0, 0.0], goal = [1.3, 1.1, 0.0] }}]

[[tests]]
name = "ik"
check = "function"
function = "inverse_kinematics"
cases = 10
points = 10

[[tests]]
name = "odometry"
check = "odometry"
function = "odometry_from_encoders"
courses = "drive"
points = 10

[[tests]]
name = "reaches"
check = "reach"
courses = "hop"
points = 20
"""

TEMPLATE = '''"""Lab 9: write inverse_kinematics, odometry_from_encoders and class Steer."""


def inverse_kinematics(x_dot, theta_dot, r, d):
    raise NotImplementedError


def odometry_from_encoders(pose, delta_ticks_l, delta_ticks_r, ticks_per_rev, r, d):
    raise NotImplementedError
'''


@pytest.fixture(scope="module")
def lab_dir(tmp_path_factory) -> Path:
    """labs/lab9_steer/ in a temporary folder; its reference reuses the code of labs 1 and 3."""
    folder = tmp_path_factory.mktemp("labs") / "lab9_steer"
    folder.mkdir()
    (folder / "lab.toml").write_text(SPEC, encoding="utf-8")
    (folder / "README.md").write_text("# Lab 9\n\nDrive by dead reckoning, then steer to a pose.\n", encoding="utf-8")
    (folder / "template.py").write_text(TEMPLATE, encoding="utf-8")
    reference = [(LABS_DIR / slug / "solution.py").read_text(encoding="utf-8")
                 for slug in ("lab1_fk_odometry", "lab3_feedback")]
    (folder / "solution.py").write_text("\n\n".join(reference) + "\n\nSteer = Controller\n", encoding="utf-8")
    return folder


def cli(*argv: str) -> tuple[int, str]:
    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
        status = main(list(argv))
    return status, out.getvalue()


def test_the_folder_is_the_lab(lab_dir):
    lab = load_lab(lab_dir)
    assert (lab.number, lab.slug) == (9, "lab9_steer")
    assert lab.functions == ("inverse_kinematics", "odometry_from_encoders") and lab.classes == ("Steer",)
    assert dict(lab.odometry) == {"odometry_from_encoders": "encoder_ticks"}
    assert lab.signatures["Steer"] == STEER
    assert lab_folders(lab_dir.parent) == {9: lab_dir}
    assert load_lab(9, directory=lab_dir.parent).directory == lab_dir  # the number is the spec's, not the name's


def test_lab_check_passes_the_reference_and_names_the_template_s_gaps(lab_dir):
    status, text = cli("lab", "check", str(lab_dir), "--solution", str(lab_dir / "solution.py"), "--json")
    report = json.loads(text)
    assert status == 0, text
    assert report["lab"] == 9 and report["score"] == report["max_score"] == 40
    template = run_checks(load_lab(lab_dir), lab_dir / "template.py")
    reaches = template.result("reaches")
    assert template.score == 0 and not reaches.passed
    assert STEER in reaches.hint, reaches.hint  # the signature in the hint is the lab's own


def test_lab_run_drives_the_student_s_odometry_and_controller(lab_dir):
    solution = lab_dir / "solution.py"
    hop = run_lab_course(load_lab(lab_dir), solution)
    assert hop.result.reached and hop.trajectory.meta["lab"] == 9, hop.result.message
    status, text = cli("lab", "run", str(lab_dir), "--solution", str(solution))
    assert status == 0 and "lab 9 on 'empty' (a short hop)" in text, text
    lab = load_lab(lab_dir)
    drive = run_course(lab, "drive", 0, solution)
    estimate, pose = drive.estimates["odometry_from_encoders"], drive.trajectory.pose
    assert estimate.shape == pose.shape and abs(estimate[-1] - pose[-1])[:2].max() < 0.01


def test_grade_runs_the_new_lab_in_isolation(lab_dir, tmp_path):
    submission = tmp_path / "ada.py"
    submission.write_bytes((lab_dir / "solution.py").read_bytes())
    record = grade_submission(lab_dir, submission)
    assert record["lab"] == 9 and record["score"] == record["max_score"] == 40, record
