"""Closed-loop evaluation: a lab's courses run in the physics with the student's code (each run
once per check session, shared by the tests on its course set), each run judged by a test
(``odometry``, ``reach``, ``wheel_limit``, ``collisions``, ``path_length``) and credited by the
rubric (:mod:`.rubric`: reach in parts, behaviour tests only on runs with real progress); the
hint of a failed test names the student's mistake when the diagnosis (:mod:`.diagnosis`) found
one that explains it."""

from __future__ import annotations

import math
from collections import Counter
from typing import Mapping, Sequence

import numpy as np

from ..geometry import wrap_angles
from ..labs import LabError, LabRun, TestSpec, robot_dict
from .compare import angle_diff, play_kinematic
from .diagnosis import SLOWER, Diagnosis
from .function_checks import signature, text_hint
from .results import TestResult
from .rubric import ReachShares, RunCredit, made_progress, reach_credit

__all__ = ["DEFAULT_HINTS", "closed_loop_test", "evaluate", "three_command_hint"]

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


def three_command_hint(run: LabRun) -> str:
    """A hint for a three-command run that missed its goal, from what the commands do on paper."""
    goal = run.course.goal
    end = play_kinematic(list(run.course.start), run.commands, robot_dict(run.course.robot))[-1]
    if math.hypot(end.x - goal.x, end.y - goal.y) > 1e-3 or angle_diff(end.theta, goal.theta) > 0.005:
        return "your commands do not end at the goal even without physics: see the three_commands test"
    if limit_excess(run)[0] > 0:
        return DEFAULT_HINTS["wheel_limit"]
    return ("the commands are right on paper, but motors take time to change speed (max_wheel_accel): each "
            "command starts and ends at rest, so choose speeds the motor reaches well within the command, "
            "e.g. ω ≤ √(max_wheel_accel·Φ) for a wheel travel Φ, or slower commands")


#: Mistakes a test's own rule does not cost points, though they are its subject: the feedback
#: names them anyway. wheel_limit pays for never commanding beyond max_wheel_speed (labs/README.md,
#: lab.toml), which a controller that clips each wheel on its own does not do; its bent turns cost
#: points where they show, in reaching and collisions.
NOTED = {"wheel_limit": ("clipping",)}

#: The hint of a behaviour test whose runs got nowhere: the mistake is the reach test's.
NOWHERE = "the robot got nowhere on these runs, so they earn nothing here: see the reach test first"
NO_DIAGNOSIS = "watch the run step by step (sandbox lab run … --step, or --view) to see where it goes wrong"


def _start_distance(run: LabRun) -> float:
    goal, start = run.course.goal, run.course.start
    return math.hypot(goal.x - start.x, goal.y - start.y)


def _progressed(run: LabRun) -> bool:
    result = run.result
    return made_progress(_start_distance(run), result.final_rho, result.reached)


def _no_progress_text(run: LabRun) -> str:
    return (f"no credit: the robot made no real progress (it ended {run.result.final_rho * 1000:.0f} mm from the "
            f"goal, having started {_start_distance(run) * 1000:.0f} mm away; at least half-way closer counts)")


def _reach_credit(spec: TestSpec, run: LabRun) -> RunCredit:
    result = run.result
    pos_tol, head_tol = run.course_set.tolerances_for(run.course)
    shares = ReachShares(spec.position_share, spec.heading_share, spec.time_share, spec.zero_at, spec.par_time)
    return reach_credit(result.reached, result.final_rho, result.final_eta, result.time, _start_distance(run),
                        pos_tol, head_tol, run.course_set.time_limit_for(run.course), shares,
                        has_heading=math.isfinite(run.course.goal.theta))


def evaluate(spec: TestSpec, run: LabRun, signatures: Mapping[str, str] | None = None,
             ) -> tuple[bool, float, str, str | None]:
    """(passed, the run's credit in [0, 1], what happened on this run, a hint when it failed).

    The hint of a closed-loop failure is left None when only the diagnosis can say why."""
    label = _run_label(run)
    if spec.check == "odometry":
        error = run.function_errors.get(spec.function)
        if error:
            return False, 0.0, f"{label}: {error}", text_hint(error, signature(spec.function, signatures))
        est, true = run.estimates[spec.function], run.trajectory.pose
        position = np.hypot(est[:, 0] - true[:, 0], est[:, 1] - true[:, 1])
        heading = np.abs(wrap_angles(est[:, 2] - true[:, 2]))
        k = int(np.argmax(position))
        worst_p, worst_h = float(position.max()), float(heading.max())
        ok = worst_p <= spec.position_tolerance and worst_h <= spec.heading_tolerance
        text = (f"{label}: drift up to {worst_p * 1000:.1f} mm and {worst_h:.3f} rad (allowed "
                f"{spec.position_tolerance * 1000:g} mm, {spec.heading_tolerance:g} rad), worst at t = "
                f"{run.trajectory.t[k]:.2f} s")
        return ok, float(ok), text, None if ok else (spec.hint or DEFAULT_HINTS["odometry"])
    if run.error is not None:
        return False, 0.0, f"{label}: {run.error}", text_hint(run.error, signature(run.course_set.entry, signatures))
    result = run.result
    three = run.course_set.kind == "three_commands"
    if spec.check == "reach":
        credit = _reach_credit(spec, run)
        text = f"{label}: {result.message}"
        if not result.reached:
            text += f" — credit {credit.total:.2f}" + (f" ({credit.describe()})" if credit.total else "")
        return result.reached, credit.total, text, None if result.reached else (
            spec.hint or (three_command_hint(run) if three else None))
    if not _progressed(run):  # the hint is the reach test's: why the robot got nowhere
        return False, 0.0, f"{label}: {_no_progress_text(run)}", spec.hint or NOWHERE
    if spec.check == "wheel_limit":
        time, largest = limit_excess(run)
        ok = time <= spec.max_saturation_time + 1e-9
        limit = run.course.robot.max_wheel_speed
        text = (f"{label}: commanded up to {largest:.2f} rad/s (limit {limit:.2f}); "
                f"{time:.2f} s beyond the limit (allowed {spec.max_saturation_time:g} s)")
        return ok, float(ok), text, None if ok else (spec.hint or DEFAULT_HINTS["wheel_limit"])
    if spec.check == "collisions":
        count = result.collisions
        ok = count <= spec.max_collisions
        text = f"{label}: {count} collision(s)" + (f", {collision_text(run)}" if count else "")
        return ok, float(ok), text, None if ok else (spec.hint or DEFAULT_HINTS["collisions"])
    if spec.check == "path_length":
        planned = run.plan.length if run.plan is not None else float("nan")
        driven = run.trajectory.path_length
        if not result.reached:
            return False, 0.0, f"{label}: did not reach the goal, so the path does not count ({result.message})", \
                spec.hint or None
        ratio = driven / planned if planned > 0 else float("inf")
        ok = ratio <= spec.max_ratio
        text = (f"{label}: drove {driven:.2f} m, {ratio:.2f}× the planner's {planned:.2f} m "
                f"(allowed {spec.max_ratio:g}×)")
        return ok, float(ok), text, None if ok else (spec.hint or DEFAULT_HINTS["path_length"])
    raise LabError(f"unknown check {spec.check!r}")


_SUMMARY = {
    "odometry": "{passed} of {n} drives within the drift tolerance",
    "reach": "{passed} of {n} runs reached the goal",
    "wheel_limit": "{passed} of {n} runs kept every wheel command within the limit",
    "collisions": "{passed} of {n} runs without collisions",
    "path_length": "{passed} of {n} runs reached the goal on a path close to the planner's",
}


def _explaining(diagnoses: Sequence[Diagnosis], failures) -> tuple[Diagnosis, ...]:
    """The diagnoses that explain these failed runs: any, when a run failed by what the robot did;
    when every run failed because the code raised, only those whose evidence is that error; when
    none failed (the test lost time), those that cost time."""
    if not failures:  # every run passed, yet the test is short: only time was lost
        return tuple(d for d in diagnoses if SLOWER in d.explains)
    if any(run.error is None for run, _, _ in failures):
        return tuple(diagnoses)
    return tuple(d for d in diagnoses if d.error and any(d.error in run.error for run, _, _ in failures))


def closed_loop_test(spec: TestSpec, runs: Sequence[LabRun], signatures: Mapping[str, str] | None = None,
                     diagnoses: Sequence[Diagnosis] = ()) -> TestResult:
    """One closed-loop test over the runs of its course set: the score is the points times the
    mean of the runs' credit. ``signatures``: the lab's, for hints; ``diagnoses``: the student's
    mistakes as found for the whole submission — those that can explain this test's failure are
    named in ``mistakes`` and lead the hint."""
    outcomes = [evaluate(spec, run, signatures) for run in runs]
    n, passed = len(outcomes), sum(ok for ok, _, _, _ in outcomes)
    credit = tuple(round(c, 6) for _, c, _, _ in outcomes)
    lines = [_SUMMARY[spec.check].format(passed=passed, n=n)]
    failures = [(run, text, hint) for run, (ok, _, text, hint) in zip(runs, outcomes) if not ok]
    # the same failure on several runs (a function that raises, say) is one line
    lines += _failure_lines(failures, n)
    score = round(spec.points * sum(credit) / n, 2) if n else 0.0
    checks = {spec.check} | ({"reach"} if any(h == NOWHERE for _, _, h in failures) else set())
    named = _explaining(tuple(d for d in diagnoses if checks & set(d.explains)), failures) \
        if score < spec.points else ()
    noted = [d for d in diagnoses if d.name in NOTED.get(spec.check, ()) and d not in named]
    lines += [f"noted, though it costs no points here: {d.name} — {d.hint}" for d in noted]
    if named:
        lines.append("recognised mistake: " + ", ".join(d.name for d in named))
        hint = " — and ".join(d.hint for d in named[:2])
    else:
        named = ()
        hint = next((h for _, _, h in failures if h), NO_DIAGNOSIS if failures else None)
    return TestResult(name=spec.name, check=spec.check, score=score, max_score=spec.points, passed=passed == n,
                      feedback="\n".join(lines), hint=hint, hidden=spec.hidden, description=spec.description,
                      cases=n, cases_passed=passed, mistakes=tuple(d.name for d in named), runs=tuple(runs),
                      run_passed=tuple(bool(ok) for ok, _, _, _ in outcomes), run_credit=credit)


def _failure_lines(failures: Sequence[tuple], n: int) -> list[str]:
    """One line per distinct failure text, naming the runs it happened on (at most three lines,
    then "… and N more"); ``failures`` holds (run, text, hint) of the failed runs out of ``n``."""
    groups: dict[str, list[str]] = {}
    for run, text, _ in failures:
        label = _run_label(run)
        detail = text[len(label) + 2:] if text.startswith(label + ": ") else text
        groups.setdefault(detail, []).append(label)
    lines = []
    for shown, (detail, labels) in enumerate(groups.items()):
        if shown == 3:
            lines.append(f"… and {sum(len(v) for v in list(groups.values())[3:])} more")
            break
        where = labels[0] if len(labels) == 1 else (f"all {n} runs" if len(labels) == n else
                                                    f"{len(labels)} runs ({', '.join(labels[:3])}{', …' if len(labels) > 3 else ''})")
        lines.append(f"{where}: {detail}")
    return lines


def judged_test(spec: TestSpec, runs: Sequence[LabRun], submission, signatures: Mapping[str, str] | None,
                judge, summary: str) -> TestResult:
    """A closed-loop test whose runs have their own judge (labs 5 and 6): ``judge(spec, run,
    submission, signatures)`` → (passed, text, hint, mistake); credit by the fraction of runs
    that pass; recognised mistakes are listed in the result and lead the hint."""
    outcomes = [tuple(judge(spec, run, submission, signatures)) for run in runs]
    mistakes = Counter(o[3] for o in outcomes if not o[0] and o[3])
    n, passed = len(outcomes), sum(bool(o[0]) for o in outcomes)
    lines = [summary.format(passed=passed, n=n)]
    failures = [(run, o[1], o[2]) for run, o in zip(runs, outcomes) if not o[0]]
    lines += _failure_lines(failures, n)
    top = tuple(name for name, _ in mistakes.most_common())
    if top:
        lines.append("recognised mistake: " + ", ".join(f"{name} ({mistakes[name]} of {n - passed} failed runs)"
                                                        for name in top))
    hint = failures[0][2] if failures else None
    return TestResult(name=spec.name, check=spec.check, score=round(spec.points * passed / n, 2) if n else 0.0,
                      max_score=spec.points, passed=passed == n, feedback="\n".join(lines), hint=hint,
                      hidden=spec.hidden, description=spec.description, cases=n, cases_passed=passed,
                      mistakes=top, runs=tuple(runs), run_passed=tuple(bool(o[0]) for o in outcomes))
