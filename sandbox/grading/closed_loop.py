"""Closed-loop evaluation: a lab's courses run in the physics with the student's code (each run
once per check session, shared by the tests on its course set), each run judged by a test
(``odometry``, ``reach``, ``wheel_limit``, ``collisions``, ``path_length``), credit by the
fraction of runs that pass, and a hint for a failed run from what its trajectory shows."""

from __future__ import annotations

import math
from typing import Mapping, Sequence

import numpy as np

from .. import kinematics as K
from ..contracts import finite_numbers
from ..geometry import wrap_angles
from ..labs import LabError, LabRun, TestSpec, robot_dict
from .compare import angle_diff, play_kinematic
from .function_checks import signature, text_hint
from .mistakes import SIGN_CONVENTION
from .protocol import created
from .results import TestResult

__all__ = ["DEFAULT_HINTS", "closed_loop_test", "diagnose", "evaluate"]

DEFAULT_HINTS = {
    "wheel_limit": ("problem 1: when a wheel speed from inverse kinematics exceeds max_wheel_speed, scale *both* "
                    "wheels by the same factor (limit / the larger one): the ratio, and so the turn, is kept"),
    "collisions": "keep clear of obstacles and walls: turn on the spot when |α| is large instead of driving wide arcs",
    "path_length": ("stay on the planned path: pass the waypoints in order, and slow down or turn on the spot at "
                    "sharp corners instead of cutting or overshooting them"),
    "odometry": ("the function tests above show which step is off; a wrong formula shows up here as drift that "
                 "grows with the distance driven"),
}


def _run_label(run: LabRun) -> str:
    return run.course.label


def limit_excess(run: LabRun) -> tuple[float, float]:
    """(time [s] with a request beyond the wheel limit, the largest request [rad/s])."""
    traj = run.trajectory
    limit = run.course.robot.max_wheel_speed
    requested = np.abs(traj.requested)
    beyond = (requested > limit * (1 + 1e-6) + 1e-9).any(axis=1)
    dt = np.diff(traj.t, append=traj.t[-1])
    return float(dt[beyond].sum()), float(requested.max()) if len(requested) else 0.0


def collision_text(run: LabRun) -> str:
    traj = run.trajectory
    if not len(traj.contacts):
        starts = np.flatnonzero(np.diff(np.concatenate([[0], traj.bumped.astype(np.int8)])) == 1)
        return f"the first at t = {traj.t[starts[0]]:.2f} s" if len(starts) else ""
    t, index, _ = traj.contacts[0]
    index = int(index)
    obstacles = run.course.world.obstacles
    what = "the arena wall" if index < 0 or index >= len(obstacles) else obstacles[index].label
    return f"the first at t = {t:.2f} s with {what}"


def _probe_obs(robot) -> dict:
    return {"t": 0.0, "dt": 0.05, "encoders": [0, 0], "pose": [0.0, 0.0, 0.0], "bumped": False,
            "ir": [robot.ir.max_range] * len(robot.ir.angles), "lidar": []}


def probe_direction(submission, run: LabRun) -> str | None:
    """Ask a fresh controller what it does at two simple poses; a hint when it turns or drives
    the wrong way (the classic sign-convention mistake)."""
    robot = run.course.robot
    entry = run.course_set.entry
    r, d = robot.wheel_radius, robot.axle_length
    for goal, want in (([0.5, 0.5 * math.tan(0.3), 0.0], "left"), ([0.5, 0.0, 0.0], "forward")):
        args = (robot_dict(robot), [goal + []] if run.course_set.kind == "waypoints" else goal)
        made = created(submission.create(entry, *args))
        if not made.ok:
            return None
        result = submission.call_method(made.value, "step", _probe_obs(robot))
        drop = getattr(submission, "drop", None)
        if drop is not None:
            drop(made.value)
        value = finite_numbers(result.value, 2) if result.ok else None
        if value is None:
            return None
        x_dot, _, theta_dot = K.forward_kinematics(value[0], value[1], r, d)
        if want == "left" and theta_dot < -1e-9:
            return "with the goal 0.3 rad to its left, your controller turns right. " + SIGN_CONVENTION
        if want == "forward" and x_dot <= 1e-9 and abs(theta_dot) > 1e-9:
            return "with the goal straight ahead, your controller turns on the spot instead of driving. " + SIGN_CONVENTION
    return None


def diagnose(run: LabRun, submission) -> str:
    """A hint for a run that did not reach its goal, from what the trajectory shows."""
    traj = run.trajectory
    goal = run.course.goal
    pos_tol, head_tol = run.course_set.tolerances_for(run.course)
    distance = np.hypot(traj.pose[:, 0] - goal.x, traj.pose[:, 1] - goal.y)
    initial, final, closest = float(distance[0]), float(distance[-1]), float(distance.min())
    heading = angle_diff(traj.pose[-1, 2], goal.theta) if math.isfinite(goal.theta) else 0.0
    beyond, _ = limit_excess(run)
    if run.course_set.kind == "three_commands":
        end = play_kinematic(list(run.course.start), run.commands, robot_dict(run.course.robot))[-1]
        if math.hypot(end.x - goal.x, end.y - goal.y) > 1e-3 or angle_diff(end.theta, goal.theta) > 0.005:
            return "your commands do not end at the goal even without physics: see the three_commands test"
        if beyond > 0:
            return DEFAULT_HINTS["wheel_limit"]
        return ("the commands are right on paper, but motors take time to change speed (max_wheel_accel): each "
                "command starts and ends at rest, so choose speeds the motor reaches well within the command, "
                "e.g. ω ≤ √(max_wheel_accel·Φ) for a wheel travel Φ, or slower commands")
    if final <= pos_tol and heading > head_tol:
        return ("problem 3: the robot got to the position but not the heading — α and η both steer θ̇; near the goal "
                "let η take over (or turn on the spot to the goal heading once the position is reached)")
    if final > initial + 0.05:
        return probe_direction(submission, run) or ("the robot drove away from the goal: check the signs of α and θ̇ "
                                           "(counter-clockwise is positive, z out of the table)")
    if run.result.collisions and run.result.outcome != "reached":
        return f"the robot hit something ({collision_text(run)}) and did not recover: " + DEFAULT_HINTS["collisions"]
    if closest < 0.05 and final > pos_tol and traj.path_length > 2.0 * initial + 0.3:
        return ("problem 2: ẋ_R ≫ θ̇ — the robot circles the goal instead of turning towards it; slow down when |α| "
                "is large (ẋ·cos α), or turn on the spot first")
    if beyond > 0:
        return DEFAULT_HINTS["wheel_limit"]
    if run.result.outcome == "timeout" and final < initial:
        return ("the robot approaches but too slowly or stops short: ẋ = p1·ρ becomes tiny near the goal; keep a "
                f"minimum speed until within {pos_tol * 1000:g} mm, then stop")
    probe = probe_direction(submission, run)
    return probe or "watch the run step by step (sandbox lab run … --step) to see where it goes wrong"


def evaluate(spec: TestSpec, run: LabRun, submission, signatures: Mapping[str, str] | None = None,
             ) -> tuple[bool, str, str | None]:
    """(passed, what happened on this run, a hint when it failed)."""
    label = _run_label(run)
    if spec.check == "odometry":
        error = run.function_errors.get(spec.function)
        if error:
            return False, f"{label}: {error}", text_hint(error, signature(spec.function, signatures))
        est, true = run.estimates[spec.function], run.trajectory.pose
        position = np.hypot(est[:, 0] - true[:, 0], est[:, 1] - true[:, 1])
        heading = np.abs(wrap_angles(est[:, 2] - true[:, 2]))
        k = int(np.argmax(position))
        worst_p, worst_h = float(position.max()), float(heading.max())
        ok = worst_p <= spec.position_tolerance and worst_h <= spec.heading_tolerance
        text = (f"{label}: drift up to {worst_p * 1000:.1f} mm and {worst_h:.3f} rad (allowed "
                f"{spec.position_tolerance * 1000:g} mm, {spec.heading_tolerance:g} rad), worst at t = "
                f"{run.trajectory.t[k]:.2f} s")
        return ok, text, None if ok else (spec.hint or DEFAULT_HINTS["odometry"])
    if run.error is not None:
        return False, f"{label}: {run.error}", text_hint(run.error, signature(run.course_set.entry, signatures))
    result = run.result
    if spec.check == "reach":
        ok = result.reached
        return ok, f"{label}: {result.message}", None if ok else (spec.hint or diagnose(run, submission))
    if spec.check == "wheel_limit":
        time, largest = limit_excess(run)
        ok = time <= spec.max_saturation_time + 1e-9
        limit = run.course.robot.max_wheel_speed
        text = (f"{label}: commanded up to {largest:.2f} rad/s (limit {limit:.2f}); "
                f"{time:.2f} s beyond the limit (allowed {spec.max_saturation_time:g} s)")
        return ok, text, None if ok else (spec.hint or DEFAULT_HINTS["wheel_limit"])
    if spec.check == "collisions":
        count = result.collisions
        ok = count <= spec.max_collisions
        text = f"{label}: {count} collision(s)" + (f", {collision_text(run)}" if count else "")
        return ok, text, None if ok else (spec.hint or DEFAULT_HINTS["collisions"])
    if spec.check == "path_length":
        planned = run.plan.length if run.plan is not None else float("nan")
        driven = run.trajectory.path_length
        if not result.reached:
            return False, f"{label}: did not reach the goal, so the path does not count ({result.message})", \
                spec.hint or diagnose(run, submission)
        ratio = driven / planned if planned > 0 else float("inf")
        ok = ratio <= spec.max_ratio
        text = (f"{label}: drove {driven:.2f} m, {ratio:.2f}× the planner's {planned:.2f} m "
                f"(allowed {spec.max_ratio:g}×)")
        return ok, text, None if ok else (spec.hint or DEFAULT_HINTS["path_length"])
    raise LabError(f"unknown check {spec.check!r}")


_SUMMARY = {
    "odometry": "{passed} of {n} drives within the drift tolerance",
    "reach": "{passed} of {n} runs reached the goal",
    "wheel_limit": "{passed} of {n} runs kept every wheel command within the limit",
    "collisions": "{passed} of {n} runs without collisions",
    "path_length": "{passed} of {n} runs reached the goal on a path close to the planner's",
}


def closed_loop_test(spec: TestSpec, runs: Sequence[LabRun], submission,
                     signatures: Mapping[str, str] | None = None) -> TestResult:
    """One closed-loop test over the runs of its course set; ``signatures``: the lab's, for hints."""
    outcomes = [evaluate(spec, run, submission, signatures) for run in runs]
    n, passed = len(outcomes), sum(ok for ok, _, _ in outcomes)
    lines = [_SUMMARY[spec.check].format(passed=passed, n=n)]
    failures = [(run, text, hint) for run, (ok, text, hint) in zip(runs, outcomes) if not ok]
    # the same failure on several runs (a function that raises, say) is one line
    groups: dict[str, list[str]] = {}
    for run, text, _ in failures:
        label = _run_label(run)
        detail = text[len(label) + 2:] if text.startswith(label + ": ") else text
        groups.setdefault(detail, []).append(label)
    shown = 0
    for detail, labels in groups.items():
        if shown == 3:
            lines.append(f"… and {sum(len(v) for v in list(groups.values())[3:])} more")
            break
        where = labels[0] if len(labels) == 1 else (f"all {n} runs" if len(labels) == n else
                                                    f"{len(labels)} runs ({', '.join(labels[:3])}{', …' if len(labels) > 3 else ''})")
        lines.append(f"{where}: {detail}")
        shown += 1
    hint = failures[0][2] if failures else None
    return TestResult(name=spec.name, check=spec.check, score=round(spec.points * passed / n, 2),
                      max_score=spec.points, passed=passed == n, feedback="\n".join(lines), hint=hint,
                      hidden=spec.hidden, description=spec.description, cases=n, cases_passed=passed,
                      runs=tuple(runs), run_passed=tuple(bool(ok) for ok, _, _ in outcomes))
