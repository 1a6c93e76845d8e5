"""The mistake catalogue's rule for functions that build on others: a hint never blames a function
that passed its own check, a failure that follows from a wrong helper names the helper, and an
odometry drive that fails leads with what its function's own test found."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from sandbox.grading import mistakes
from sandbox.grading.checks import run_checks

MISTAKES = Path(__file__).resolve().parent / "mistakes"
HELPERS = ("forward_kinematics", "robot_to_world", "inverse_kinematics", "pose_errors")


@pytest.mark.parametrize("number, name", [(1, "lab1_no_half"), (1, "lab1_no_dt_xy"), (2, "lab2_ik_left_right"),
                                          (2, "lab2_eta_sign"), (2, "lab2_alpha_book_sign")])
def test_a_hint_never_blames_a_function_that_passed_its_own_check(number, name):
    report = run_checks(number, MISTAKES / f"{name}.py")
    passed = {t.name for t in report.tests if t.check == "function" and t.passed}
    for test in report.tests:
        for helper in HELPERS:
            if helper in passed and test.hint:
                assert f"your {helper}" not in test.hint, (test.name, test.hint)
        if test.name == "three_commands":  # neither the α sign nor the last turn, when the helpers explain it
            assert not {"sign", "last_turn"} & set(test.mistakes), test.feedback


def test_an_odometry_drive_that_fails_names_the_mistake_its_function_test_found():
    report = run_checks(1, MISTAKES / "lab1_no_half.py")
    drive = report.result("euler_drive")
    assert not drive.passed and drive.mistakes == ("no_half",), drive.feedback
    assert "your forward_kinematics" in drive.hint and "update_odometry" in drive.hint
    assert "recognised mistake: no_half" in drive.feedback
    assert report.result("odometry_drive").passed  # the encoder step does not use it: nothing to blame


def test_no_dt_is_recognised_however_much_of_the_step_leaves_it_out():
    pose, phi_l, phi_r, dt, r, d = [0.3, -0.2, 0.7], 4.0, 6.0, 0.05, 0.02, 0.1
    v, w = r * (phi_l + phi_r) / 2, r * (phi_r - phi_l) / d
    right = [pose[0] + v * dt * math.cos(pose[2]), pose[1] + v * dt * math.sin(pose[2]), pose[2] + w * dt]
    no_dt = next(m for m in mistakes.MISTAKES["update_odometry"] if m.name == "no_dt")
    args = (pose, phi_l, phi_r, dt, r, d)
    assert not no_dt.matches(args, right)
    for position, turn in ((1.0, 1.0), (1.0, dt), (dt, 1.0)):  # all three, x and y only, θ only
        answer = [pose[0] + v * position * math.cos(pose[2]), pose[1] + v * position * math.sin(pose[2]),
                  pose[2] + w * turn]
        assert no_dt.matches(args, answer), (position, turn)


def test_a_helper_that_is_right_explains_nothing():
    """The follow-on rule asks the student's helper; a right helper (the reference's) never explains
    a wrong answer, so the function's own mistakes are looked for."""
    from sandbox import kinematics as K

    def reference(name, args):
        return {"forward_kinematics": K.forward_kinematics, "robot_to_world": K.robot_to_world_velocity}[name](*args)

    args = ([0.3, -0.2, 0.7], 4.0, 6.0, 0.05, 0.02, 0.1)
    assert mistakes.FOLLOW_ONS["update_odometry"](args, [0.5, 0.5, 0.5], reference) == ()
