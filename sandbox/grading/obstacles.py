"""Lab 5's judgement: what a run through unknown obstacles shows, and which classic mistake it is.

Measures of a run (from its :class:`~sandbox.trajectory.Trajectory`): bump episodes (each
stretch of ticks with the bump flag set counts once), how often the commanded turn swings from
one side to the other, how much of the time the footprint scrapes along an obstacle, and how
much of its driving goes over ground it had left far behind (it loops).

Two probes ask a fresh controller about made-up observations (through the submission, plain
data only, as every check does): with the bump flag set and nothing in sight, does it still drive
forward? And does it answer the same situation the same way when the whole scene is turned by a
quarter turn? A controller that reads its ranges in the robot frame must; one that adds its
heading to the sensor bearings (or forgets to) does not.

Effort before credit (as the closed-loop rubric of labs 3 and 4, :mod:`.rubric`): ``few_bumps``
pays only on runs with real progress (the robot reached the goal or ended at least half-way
closer to it than it started), ``path_length`` only on runs that reached the goal, and giving up
on the sealed goal counts only once the robot has gone round it: seen from the goal, the robot's
bearing must have swept at least :data:`GIVE_UP_SWEEP` (three quarters of a turn) before
``gave_up`` was set. A robot that never moves, or gives up at once, scores 0 on every test.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from ..kinematics import forward_kinematics
from ..robots import Robot
from .rubric import made_progress
from ..trajectory import Trajectory
from ..world import World

__all__ = [
    "GIVE_UP_SWEEP", "MISTAKES", "OSCILLATION_RATE", "RETRACED_SHARE", "SCRAPE_SHARE", "bump_episodes", "describe", "diagnose",
    "probe_ignores_bump", "probe_wrong_frame", "probes", "evaluate", "SUMMARIES", "retraced_share", "scrape_share",
    "swept_angle", "turn_reversals_per_second",
]

#: The classic mistakes of lab 5, by name: the hint a student gets when one is recognised.
MISTAKES: dict[str, str] = {
    "never_moves": ("the robot never moved: step returned wheel speeds that leave it where it started — drive "
                    "towards the goal (ẋ and θ̇ through inverse_kinematics) and go round what is in the way (Bug2)"),
    "gives_up_early": ("the robot gave up before it had gone round the obstacle: set self.gave_up = True only when "
                       "you are back at the hit point after following the obstacle all the way round (Bug2)"),
    "ignores_bump": ("the robot drove on with the bump flag set: obs['bumped'] means the chassis touched something "
                     "the range sensors missed (a thin peg slips between the IR beams) — back off and go round it"),
    "wrong_frame": ("your controller answers the same scene differently when the robot faces another way: the ranges "
                    "are in the robot frame (bearing 0 = straight ahead, counter-clockwise positive); turn them "
                    "into world directions with the robot's heading θ, or keep everything in the robot frame"),
    "wall_side": ("while following an obstacle the robot keeps turning into it (it scrapes or bumps along it): "
                  "keep the obstacle on one side — turn left when you meet it and hold it on your right — and "
                  "steer away when too close, towards it when too far"),
    "oscillating": ("the robot swings left and right over and over: it turns away at every sensor blip and back "
                    "to the goal the moment nothing is seen. Commit to a mode — follow the obstacle's boundary "
                    "until Bug2's leave rule holds"),
    "leaves_too_early": ("the robot goes round in a loop: it leaves the obstacle as soon as the goal's direction looks "
                         "free and drives straight back into the same trap. Leave only on the m-line (start to goal), "
                         "nearer the goal than where you met the obstacle, with the way clear (Bug2)"),
    "endless": ("the run ended neither at the goal nor given up: set self.gave_up = True when you are back where you "
                "met an obstacle after going all the way round it"),
}

OSCILLATION_RATE = 1.5  # [1/s] commanded turn reversals above this per second: swinging to and fro
RETRACED_SHARE = 0.3  # share of the driving over ground covered before: going round in loops
SCRAPE_SHARE = 0.2  # share of the run with the footprint within 0.2 radii of an obstacle: scraping along it
GIVE_UP_SWEEP = 1.5 * math.pi  # [rad] how far round the goal the robot must have gone before giving up counts
MOVED_DISTANCE = 0.25  # × the robot's radius: a run that drove less than this (and hardly turned) never moved
MOVED_TURN = 0.5  # [rad] of turning, summed over the run


def bump_episodes(trajectory: Trajectory) -> int:
    """How many separate stretches of ticks had the bump flag set."""
    bumped = np.asarray(trajectory.bumped, dtype=np.int8)
    return int((np.diff(np.concatenate([[0], bumped])) == 1).sum())


def turn_reversals_per_second(trajectory: Trajectory, robot: Robot) -> float:
    """Sign changes of the commanded turn rate (among ticks turning at > 30 % of the top rate), per second."""
    requested = np.asarray(trajectory.requested, dtype=float)
    if len(requested) < 2 or trajectory.duration <= 0:
        return 0.0
    turn = robot.wheel_radius * (requested[:, 1] - requested[:, 0]) / robot.axle_length
    signs = np.sign(turn[np.abs(turn) > 0.3 * robot.max_yaw_rate])
    return float((np.diff(signs) != 0).sum()) / trajectory.duration


def scrape_share(trajectory: Trajectory, world: World, robot: Robot) -> float:
    """Share of the ticks with the footprint within 0.2 radii of an obstacle or wall."""
    clearance = world.clearance(np.asarray(trajectory.pose)[:, :2]) - robot.radius
    return float((clearance < 0.2 * robot.radius).mean()) if len(clearance) else 0.0


def retraced_share(trajectory: Trajectory, robot: Robot) -> float:
    """Share of the driving spent within one radius of a place the robot had left at least 30 radii
    of driving earlier: near 0 for a run that goes somewhere, large for one that loops."""
    xy = np.asarray(trajectory.pose, dtype=float)[::5, :2]
    if len(xy) < 3:
        return 0.0
    steps = np.hypot(*np.diff(xy, axis=0).T)
    along = np.concatenate([[0.0], np.cumsum(steps)])
    if along[-1] <= 0:
        return 0.0
    radius = robot.radius
    back = np.zeros(len(xy), dtype=bool)
    for i in range(len(xy)):
        earlier = along <= along[i] - 30.0 * radius
        if earlier.any():
            back[i] = bool((np.hypot(*(xy[earlier] - xy[i]).T) < radius).any())
    return float(steps[back[1:]].sum() / along[-1])


def swept_angle(trajectory: Trajectory, goal) -> float:
    """How far round the goal the robot went [rad]: the extent of its bearing seen from the goal,
    unwrapped along the run (2π: all the way round; 0 for a robot that never moved)."""
    xy = np.asarray(trajectory.pose, dtype=float)[:, :2]
    if len(xy) < 2:
        return 0.0
    bearing = np.unwrap(np.arctan2(xy[:, 1] - goal.y, xy[:, 0] - goal.x))
    return float(bearing.max() - bearing.min())


def never_moved(trajectory: Trajectory, robot: Robot) -> bool:
    """The robot stayed where it started: it drove less than a quarter of its radius and turned
    less than half a radian in all."""
    theta = np.asarray(trajectory.pose, dtype=float)[:, 2]
    turned = float(np.abs(np.diff(np.unwrap(theta))).sum()) if len(theta) > 1 else 0.0
    return trajectory.path_length < MOVED_DISTANCE * robot.radius and turned < MOVED_TURN


# --- probes --------------------------------------------------------------------------------------


def _scene(robot: Robot, pose: Sequence[float], near: dict[float, float], bumped: bool = False,
           t: float = 0.0) -> dict:
    """An observation: every range at its maximum except the bearings [rad] in ``near`` (range [m])."""
    ir = [robot.ir.max_range] * len(robot.ir.angles)
    for bearing, distance in near.items():
        if ir:
            k = min(range(len(ir)), key=lambda i: abs(math.remainder(robot.ir.angles[i] - bearing, 2 * math.pi)))
            ir[k] = distance
    lidar: list[float] = []
    if not robot.ir.angles:
        lidar = [robot.lidar_range] * robot.lidar_beams
        for bearing, distance in near.items():
            k = round(bearing / (2 * math.pi) * robot.lidar_beams) % robot.lidar_beams
            for j in (k - 1, k, k + 1):  # a lidar sees an obstacle on neighbouring beams too
                lidar[j % robot.lidar_beams] = distance + robot.radius
    return {"t": t, "dt": 0.05, "encoders": [0, 0], "pose": [float(v) for v in pose], "bumped": bumped,
            "ir": ir, "lidar": lidar}


def _commands(submission, entry: str, robot_data: dict, goal: list, observations: list[dict]) -> list | None:
    """The controller's commands for a sequence of observations (None when it fails)."""
    made = submission.create(entry, robot_data, goal)
    from .protocol import created

    made = created(made)
    if not made.ok:
        return None
    out = []
    try:
        for obs in observations:
            result = submission.call_method(made.value, "step", obs)
            if not result.ok or not isinstance(result.value, list) or len(result.value) != 2:
                return None
            try:
                out.append([float(result.value[0]), float(result.value[1])])
            except (TypeError, ValueError):
                return None
    finally:
        drop = getattr(submission, "drop", None)
        if drop is not None:
            drop(made.value)
    return out


def probe_ignores_bump(submission, entry: str, robot: Robot, robot_data: dict) -> bool:
    """Goal straight ahead, nothing in sight, the bump flag set for three ticks: does it keep driving forward?"""
    pose, goal = [0.5, 0.5, 0.0], [1.5, 0.5, 0.0]
    scenes = [_scene(robot, pose, {}, t=0.0)] + [_scene(robot, pose, {}, bumped=True, t=0.05 * k) for k in (1, 2, 3)]
    commands = _commands(submission, entry, robot_data, goal, scenes)
    if commands is None:
        return False
    forward = [forward_kinematics(left, right, robot.wheel_radius, robot.axle_length)[0] for left, right in commands[1:]]
    return all(v > 1e-6 for v in forward)


def probe_wrong_frame(submission, entry: str, robot: Robot, robot_data: dict) -> bool:
    """The same scene (an obstacle ahead and to the left, the goal beyond it) seen facing +x and facing
    +y: a controller that reads its ranges in the robot frame answers both alike."""
    near = {math.radians(20.0): 0.4 * robot.radius, math.radians(-45.0): 0.8 * robot.radius}
    answers = []
    for turn in (0.0, math.pi / 2):
        c, s = math.cos(turn), math.sin(turn)

        def rotate(x: float, y: float) -> tuple[float, float]:
            return 1.0 + c * (x - 1.0) - s * (y - 1.0), 1.0 + s * (x - 1.0) + c * (y - 1.0)

        x, y = rotate(0.6, 1.0)
        gx, gy = rotate(0.6 + 40.0 * robot.radius, 1.0)
        pose = [x, y, math.remainder(turn, 2 * math.pi)]
        scenes = [_scene(robot, pose, near, t=0.05 * k) for k in range(4)]
        answers.append(_commands(submission, entry, robot_data, [gx, gy, turn], scenes))
    if answers[0] is None or answers[1] is None:
        return False
    scale = robot.max_wheel_speed
    return any(abs(a - b) > 1e-3 * scale for first, second in zip(*answers) for a, b in zip(first, second))


# --- diagnosis -----------------------------------------------------------------------------------


def diagnose(trajectory: Trajectory, world: World, robot: Robot, outcome: str, probes: dict[str, bool]) -> str:
    """The classic mistake a failed run shows (a key of :data:`MISTAKES`), or "" when none is clear.

    ``probes`` holds the answers of :func:`probe_ignores_bump` and :func:`probe_wrong_frame`
    (asked once per submission); they are decisive, the trajectory measures come after.
    """
    if never_moved(trajectory, robot):
        return "never_moves"
    if probes.get("ignores_bump") and bump_episodes(trajectory) > 0:
        return "ignores_bump"
    if probes.get("wrong_frame"):
        return "wrong_frame"
    if bump_episodes(trajectory) > 3 or scrape_share(trajectory, world, robot) > SCRAPE_SHARE:
        return "wall_side"
    if turn_reversals_per_second(trajectory, robot) > OSCILLATION_RATE:
        return "oscillating"
    if outcome == "timeout" and retraced_share(trajectory, robot) > RETRACED_SHARE:
        return "leaves_too_early"
    if outcome == "timeout":
        return "endless"
    return ""


def describe(trajectory: Trajectory, world: World, robot: Robot) -> str:
    """One line of the measures behind a diagnosis."""
    return (f"{bump_episodes(trajectory)} bump episode(s), {turn_reversals_per_second(trajectory, robot):.1f} turn "
            f"reversals/s, {100 * scrape_share(trajectory, world, robot):.0f}% of the time scraping, "
            f"{100 * retraced_share(trajectory, robot):.0f}% of the driving over ground already covered")



# --- the checks ----------------------------------------------------------------------------------

_probe_cache: dict[tuple[int, str], tuple[object, dict[str, bool]]] = {}


def probes(submission, run) -> dict[str, bool]:
    """Both probes' answers for a submission and robot (asked once: the answers are cached)."""
    from ..labs import robot_dict

    robot = run.course.robot
    key = (id(submission), robot.name)
    cached = _probe_cache.get(key)
    if cached is None or cached[0] is not submission:
        entry = run.course_set.entry
        data = robot_dict(robot)
        answers = {"ignores_bump": probe_ignores_bump(submission, entry, robot, data),
                   "wrong_frame": probe_wrong_frame(submission, entry, robot, data)}
        _probe_cache.clear()  # one submission at a time; do not keep old ones alive
        _probe_cache[key] = cached = (submission, answers)
    return cached[1]


def _failure(run, submission) -> tuple[str, str]:
    """(hint, mistake) for a run that did not do what the test asked."""
    result = run.result
    mistake = diagnose(result.trajectory, run.course.world, run.course.robot, result.outcome, probes(submission, run))
    if mistake and mistake != "never_moves":
        return MISTAKES[mistake], mistake
    if run.gave_up_at is not None and (mistake or swept_angle(result.trajectory, run.course.goal) < GIVE_UP_SWEEP):
        return MISTAKES["gives_up_early"], "gives_up_early"  # gave up before going round: that ended the run
    if mistake:
        return MISTAKES[mistake], mistake
    if run.gave_up_at is not None:
        return ("the robot gave up on a goal it could have reached: give up only when you are back at the hit point "
                "after going all the way round the obstacle"), ""
    return "watch the run step by step (sandbox lab run 5 … --step) to see where it goes wrong", ""


def _start_distance(run) -> float:
    start, goal = run.course.start, run.course.goal
    return math.hypot(goal.x - start.x, goal.y - start.y)


def _progressed(run) -> bool:
    """Real progress, as the rubric of labs 3 and 4 has it: reached, or ended at least half-way closer."""
    return made_progress(_start_distance(run), run.result.final_rho, run.result.reached)


def _no_progress_text(run) -> str:
    return (f"no credit: the robot made no real progress (it ended {run.result.final_rho * 1000:.0f} mm from the "
            f"goal, having started {_start_distance(run) * 1000:.0f} mm away; at least half-way closer counts)")


def evaluate(spec, run, submission, signatures=None) -> tuple[bool, str, str | None, str]:
    """Lab 5's judgement of one run for a test: (passed, text, hint, mistake)."""
    from .closed_loop import evaluate as closed_loop_evaluate

    label = run.course.label
    if run.error is not None or spec.check in ("wheel_limit", "collisions"):
        ok, _, text, hint = closed_loop_evaluate(spec, run, signatures)
        return ok, text, hint, ""
    result = run.result
    trajectory = result.trajectory
    if spec.check == "reach":
        ok = result.reached
        hint, mistake = (None, "") if ok else _failure(run, submission)
        return ok, f"{label}: {result.message}", hint, mistake
    if spec.check == "bumps":
        if not _progressed(run):
            hint, mistake = _failure(run, submission)
            return False, f"{label}: {_no_progress_text(run)}", hint, mistake
        count = bump_episodes(trajectory)
        ok = count <= spec.max_bumps
        text = f"{label}: {count} bump episode(s) (allowed {spec.max_bumps})"
        hint, mistake = (None, "") if ok else _failure(run, submission)
        return ok, text, hint, mistake
    if spec.check == "path_length":
        if not result.reached:
            hint, mistake = _failure(run, submission)
            return False, f"{label}: did not reach the goal, so the path does not count ({result.message})", hint, mistake
        driven, shortest = trajectory.path_length, run.shortest
        ratio = driven / shortest if shortest > 0 else math.inf
        ok = ratio <= spec.max_ratio
        text = (f"{label}: drove {driven:.2f} m, {ratio:.2f}× the shortest path's {shortest:.2f} m "
                f"(allowed {spec.max_ratio:g}×)")
        hint, mistake = (None, "") if ok else _failure(run, submission)
        if not ok and not mistake:
            hint = ("a long way round: follow the obstacle closely, leave it as soon as Bug2's rule allows, and "
                    "drive straight at the goal once you have left it")
        return ok, text, hint, mistake
    if spec.check == "gives_up":
        limit = run.course_set.time_limit_for(run.course)
        if run.gave_up_at is not None:
            swept, asked = math.degrees(swept_angle(trajectory, run.course.goal)), math.degrees(GIVE_UP_SWEEP)
            if swept >= asked:
                return True, (f"{label}: gave up at {run.gave_up_at:.1f} s (limit {limit:g} s), after going round the "
                              f"goal (seen from it, the robot's bearing swept {swept:.0f}°)"), None, ""
            return False, (f"{label}: gave up at {run.gave_up_at:.1f} s without going round the goal first (seen from "
                           f"it, the robot's bearing swept {swept:.0f}°; {asked:.0f}° counts), so it does not count"), \
                MISTAKES["gives_up_early"], "gives_up_early"
        if result.reached:
            return False, f"{label}: reached a goal that cannot be reached?! ({result.message})", None, ""
        hint, mistake = _failure(run, submission)
        if mistake in ("", "leaves_too_early"):
            mistake = mistake or "endless"
            hint = MISTAKES["endless"]
        return False, f"{label}: did not give up within the {limit:g} s limit ({result.message})", hint, mistake
    raise ValueError(f"lab 5 has no check {spec.check!r}")


SUMMARIES = {
    "reach": "{passed} of {n} runs reached the goal",
    "bumps": "{passed} of {n} runs with real progress and few bump episodes",
    "path_length": "{passed} of {n} runs reached the goal on a path close to the shortest",
    "gives_up": "{passed} of {n} runs went round the unreachable goal and gave up on it in time",
}
