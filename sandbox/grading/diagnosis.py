"""Mistake diagnosis for closed-loop labs: what the student got wrong, from evidence.

Two kinds of evidence, and a diagnosis only when its evidence holds:

* **probes** — a fresh controller of the student's class is asked for its command on crafted
  inputs (the goal to the left, to the right, behind, straight above at dx = 0; the robot on the
  goal position with its heading off to one side; a robot whose wheels are slower, or twice as
  large; a waypoint list with the robot standing on a pass-through point). The command is
  turned into (ẋ_R, θ̇) by the forward kinematics of the robot the probe gave, so each probe
  asks one plain question ("does it turn left when the goal is to its left?").
* **trajectories** of the graded runs — whether the robot drove away, circled, rocked between
  two behaviours, came to rest short of the goal, pinned itself against a wall, passed a
  waypoint from afar or stopped on one.

Each :class:`Diagnosis` names the mistake in the student's terms, says what showed it and gives
the lecture's fix (the three problems of the notes are problems 1–3). Probes of one question
are only read when the questions they build on were answered right: an η probe is not read as
"η flipped" when α is already flipped, say, so a hint never blames a cause the evidence
contradicts.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from ..contracts import finite_numbers
from ..kinematics import forward_kinematics
from ..labs import robot_dict
from ..robots import Robot
from .protocol import created

__all__ = ["DIAGNOSED_KINDS", "Diagnosis", "MOTION", "NAMES", "Prober", "Reply", "SLOWER", "diagnose", "probe_robot"]

TAU = 2.0 * math.pi

#: Which closed-loop checks a mistake can make fail (a diagnosis is attached to those).
MOTION = ("reach", "path_length")
#: A pseudo-check: the mistake costs time even when every run passes (a test short only of time).
SLOWER = "time"
#: The course kinds whose student code the probes can question (a controller class).
DIAGNOSED_KINDS = ("controller", "waypoints")


@dataclass(frozen=True)
class Diagnosis:
    """One recognised mistake: ``name`` (an id), ``mistake`` (in the student's terms),
    ``evidence`` (what showed it), ``fix`` (the lecture's remedy), ``explains`` (the checks
    it can make fail)."""

    name: str
    mistake: str
    evidence: str
    fix: str
    explains: tuple[str, ...] = MOTION
    error: str = ""  # when the evidence is an error the code raised: its message (it explains runs that failed so)

    @property
    def hint(self) -> str:
        return f"{self.mistake} — {self.evidence}. {self.fix}"

    def to_dict(self) -> dict:
        return {"name": self.name, "mistake": self.mistake, "evidence": self.evidence, "fix": self.fix}


# --- the catalogue: the student's terms and the lecture's fix, one place ------------------------

_CATALOGUE: dict[str, tuple[str, str, tuple[str, ...]]] = {
    "eta_sign": ("η has its sign flipped (η = θ_r − θ_g)",
                 "η = θ_g − θ_r: how far the robot still has to turn to the goal heading, positive to the left",
                 MOTION),
    "eta_dropped": ("the goal heading is left out: the robot stops at the position whatever its heading "
                    "(η dropped from θ̇, or ignored once there)",
                    "θ̇ = p2·α + p3·η: near the goal let η take over (or turn on the spot to θ_g once the "
                    "position is reached) and stop only when |η| is small too", MOTION),
    "alpha_sign": ("α has the book's sign convention (z axis into the table)",
                   "with z out of the table α = atan2(y_g − y_r, x_g − x_r) − θ_r, positive when the goal is to "
                   "the robot's left", MOTION + ("collisions",)),
    "left_right": ("the left and right wheels are swapped in the inverse kinematics",
                   "φ̇_L = (ẋ_R − θ̇·d/2)/r and φ̇_R = (ẋ_R + θ̇·d/2)/r: a positive θ̇ (to the left) needs "
                   "the right wheel faster", MOTION + ("collisions",)),
    "atan": ("math.atan(dy/dx) is used where math.atan2(dy, dx) belongs",
             "α = atan2(y_g − y_r, x_g − x_r) − θ_r: atan cannot tell a goal ahead from one behind (it is off "
             "by π when x_g < x_r) and divides by zero when x_g = x_r", MOTION + ("collisions",)),
    "no_wrap": ("the angles are not wrapped",
                "wrap α and η into (−π, π], e.g. math.atan2(math.sin(a), math.cos(a)); unwrapped, a goal just "
                "across the ±π line looks almost a full turn away and the robot turns the long way round",
                MOTION),
    "ik_times_r": ("the inverse kinematics multiplies by the wheel radius r where it divides",
                   "φ̇ = (ẋ_R ∓ θ̇·d/2)/r: a wheel of radius r turns ẋ/r radians per second", MOTION),
    "ik_full_axle": ("the inverse kinematics uses the whole axle length d where d/2 belongs",
                     "each wheel is d/2 from the centre: φ̇_L = (ẋ_R − θ̇·d/2)/r, φ̇_R = (ẋ_R + θ̇·d/2)/r",
                     MOTION),
    "clipping": ("each wheel is clipped to the limit on its own (problem 1)",
                 "problem 1: when a wheel speed from the inverse kinematics exceeds max_wheel_speed, scale both "
                 "wheels by the same factor (limit / the larger one), so their ratio — the turn — is kept",
                 MOTION + ("collisions",)),
    "no_scaling": ("the wheel speeds go beyond max_wheel_speed (problem 1)",
                   "problem 1: the motors saturate; scale *both* wheels by the same factor (limit / the larger "
                   "one) whenever one would exceed the limit, so their ratio — the turn — is kept",
                   ("wheel_limit",) + MOTION + ("collisions",)),
    "no_slowdown": ("the robot does not slow down near the goal",
                    "ẋ = p1·ρ falls as the goal nears: cap it far away, but let it shrink close in (with a small "
                    "floor), so the robot stops in the tolerance instead of running through it", MOTION),
    "never_stops": ("the controller never commands zero at the goal: once there it keeps driving",
                    "ẋ = p1·ρ and θ̇ = p2·α + p3·η are zero on the goal pose by themselves: return [0, 0] once ρ "
                    "and |η| are inside the tolerance, and put that stop test before any minimum speed, so the robot "
                    "comes to rest in the goal instead of driving off it", MOTION),
    "stop_radius": ("the robot stops farther from the goal than the tolerance",
                    "stop driving only inside the position tolerance (aim tighter, e.g. half of it)", MOTION),
    "alpha_eta_fight": ("α and η fight over θ̇ (problem 3)",
                        "problem 3: α and η both steer θ̇ — weight α far from the goal and η only close to it "
                        "(or finish with a turn on the spot to θ_g), with some hysteresis between the branches",
                        MOTION),
    "xdot_dominates": ("ẋ_R ≫ θ̇, so the bearing gets ignored (problem 2)",
                       "problem 2: cap ẋ and multiply it by cos α, or turn on the spot first when |α| is large, so "
                       "the robot turns towards the goal before it drives", MOTION + ("collisions",)),
    "never_moves": ("the robot never moves",
                    "step must return the wheel speeds [phi_l, phi_r] (rad/s) from ẋ = p1·ρ, θ̇ = p2·α + p3·η and "
                    "the inverse kinematics", MOTION),
    "never_switched": ("a waypoint is reached but the state machine never switches to the next one",
                       "when the current waypoint is reached (your goal criterion), move on: index += 1, and "
                       "drive to the next waypoint on the same tick", MOTION),
    "heading_demanded": ("a heading is demanded at pass-through waypoints",
                         "an intermediate waypoint has heading None: drive through it (position only, ẋ kept up) "
                         "and use η only for the last waypoint, the goal pose", MOTION + (SLOWER,)),
    "stuck_against_obstacle": ("the robot keeps pushing against an obstacle",
                               "stay on the planner's path (it keeps clear of the obstacles): pass the waypoints in "
                               "order and turn on the spot at sharp corners; notice when no progress is made and stop",
                               MOTION + ("collisions",)),
    "skipped_waypoints": ("waypoints are skipped",
                          "count a waypoint as passed only close to it (a few cm) or once past the line through it "
                          "square to its leg, and pass them in order: cutting a corner is how the robot meets the "
                          "obstacle the planner went round", MOTION + ("collisions",)),
}

NAMES = tuple(_CATALOGUE)


def _diagnosis(name: str, evidence: str, error: str = "") -> Diagnosis:
    mistake, fix, explains = _CATALOGUE[name]
    return Diagnosis(name, mistake, evidence, fix, explains, error)


def _error_core(error: str) -> str:
    """The part of an error message that is the same on every call: the exception and its text,
    without the file and line."""
    core = error.split(" raised ", 1)[-1]
    return core.rsplit(" (", 1)[0].strip()


def _failure(error: str, call: str = "step") -> str:
    """A failed call's message as one clause that names the call once: an isolated submission's
    message says who raised ("Controller.step raised ZeroDivisionError: …"), an in-process one's
    starts with the exception ("ZeroDivisionError: …")."""
    if " raised " in error or not re.match(r"[A-Za-z_][\w.]*(Error|Exception|Exit|Interrupt)\b", error):
        return error
    return f"{call} raised {error}"


# --- probes --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Reply:
    """A controller's command on a probe, as (ẋ_R [m/s], θ̇ [rad/s]) for the probe's robot; or
    the error when it failed."""

    left: float = 0.0
    right: float = 0.0
    x_dot: float = 0.0
    theta_dot: float = 0.0
    error: str | None = None

    @property
    def ok(self) -> bool:
        return self.error is None

    def at_rest(self, limit: float) -> bool:
        """Both wheels at zero (to a millionth of the limit: a student who stops sends zeros)."""
        return self.ok and max(abs(self.left), abs(self.right)) <= 1e-6 * limit


def probe_robot(robot: Robot, **changes: float) -> dict:
    """The robot parameters a student's code receives, with probe ``changes`` applied."""
    return {**robot_dict(robot), **changes}


class Prober:
    """Asks fresh controllers of the student's class for commands on crafted inputs.

    ``kind`` is "controller" (``Class(robot, goal)``) or "waypoints" (``Class(robot, waypoints)``;
    a single-goal probe passes ``[goal]``). Each probe makes a new object, so no state carries
    over between probes; ``ticks`` > 1 repeats the same observation (a state machine may need a
    tick to switch) and keeps the last command; ``then``, a pose, is one more tick after those.
    """

    def __init__(self, submission, entry: str, kind: str, robot: Robot, dt: float = 0.05):
        self.submission, self.entry, self.kind, self.robot, self.dt = submission, entry, kind, robot, dt
        self.limit = robot.max_wheel_speed

    def ask(self, pose: Sequence[float], goal: Sequence[float] | None = None, *, robot: dict | None = None,
            waypoints: Sequence[Sequence[float | None]] | None = None, ticks: int = 1,
            then: Sequence[float] | None = None) -> Reply:
        robot = robot or probe_robot(self.robot)
        if waypoints is not None:
            target: Any = [list(w) for w in waypoints]
        elif self.kind == "waypoints":
            target = [list(goal)]
        else:
            target = list(goal)
        made = created(self.submission.create(self.entry, robot, target))
        if not made.ok:
            return Reply(error=made.error or "could not be created")
        reply = Reply(error="no tick")
        try:
            poses = [pose] * ticks + ([then] if then is not None else [])
            for k, at in enumerate(poses):
                obs = {"t": k * self.dt, "dt": self.dt, "encoders": [0, 0], "pose": [float(v) for v in at],
                       "bumped": False, "ir": [self.robot.ir.max_range] * len(self.robot.ir.angles), "lidar": []}
                result = self.submission.call_method(made.value, "step", obs)
                command = finite_numbers(result.value, 2) if result.ok else None
                if command is None:
                    return Reply(error=result.error or "did not return two finite numbers")
                x_dot, _, theta_dot = forward_kinematics(command[0], command[1], robot["wheel_radius"],
                                                         robot["axle_length"])
                reply = Reply(command[0], command[1], x_dot, theta_dot)
        finally:
            drop = getattr(self.submission, "drop", None)
            if drop is not None:
                drop(made.value)
        return reply


def _ahead(pose: Sequence[float], bearing: float, distance: float) -> list[float]:
    """The point ``distance`` [m] from ``pose`` at ``bearing`` [rad] relative to its heading."""
    x, y, theta = pose
    return [x + distance * math.cos(theta + bearing), y + distance * math.sin(theta + bearing)]


HOME = (1.0, 1.0, 0.0)  # a pose in the middle of a 2 m arena, facing +x


@dataclass
class _Answers:
    """What the probes found, read by the rules below."""

    replies: dict[str, Reply]
    turn_scale: float  # |θ̇| that counts as turning [rad/s]
    v_max: float  # [m/s]
    limit: float  # [rad/s] the wheel limit
    errors: dict[str, str] = field(default_factory=dict)  # diagnosis → the error message that showed it

    def get(self, key: str) -> Reply:
        return self.replies[key]

    def turns(self, key: str) -> int:
        """+1 left, −1 right, 0 neither (or the probe failed)."""
        reply = self.replies[key]
        if not reply.ok or abs(reply.theta_dot) < self.turn_scale:
            return 0
        return 1 if reply.theta_dot > 0 else -1


def _law_probes(prober: Prober, tolerance: float) -> _Answers:
    """The go-to-pose questions (lab 3, and lab 4 with one waypoint)."""
    robot = prober.robot
    v_max = robot.wheel_radius * robot.max_wheel_speed
    home = HOME
    q: dict[str, Reply] = {}

    def goal_at(bearing: float, distance: float, heading: float = 0.0, pose=home) -> list[float]:
        return _ahead(pose, bearing, distance) + [heading]

    q["left"] = prober.ask(home, goal_at(0.3, 0.4))
    q["right"] = prober.ask(home, goal_at(-0.3, 0.4))
    q["ahead"] = prober.ask(home, goal_at(0.0, 0.4))
    q["far_ahead"] = prober.ask(home, goal_at(0.0, 1.0))
    q["close_ahead"] = prober.ask(home, goal_at(0.0, 0.02))
    q["behind_left"] = prober.ask(home, goal_at(2.5, 0.4))
    q["behind"] = prober.ask(home, goal_at(math.pi - 0.15, 0.4))
    q["above"] = prober.ask(home, [home[0], home[1] + 0.4, 0.0])  # dx = 0 exactly
    q["side"] = prober.ask(home, goal_at(1.2, 0.3))
    q["fight"] = prober.ask(home, goal_at(0.4, 0.3, heading=-1.2))
    across = (home[0], home[1], 3.0)  # the goal just across the ±π line, 0.28 rad to the left
    q["alpha_wrap"] = prober.ask(across, goal_at(-3.0 - 3.0, 0.4, heading=3.0, pose=across))
    # on the goal position (1 mm behind it, facing it, so α = 0) with the heading off
    for name, start, heading in (("eta_left", 0.0, 0.4), ("eta_right", 0.0, -0.4), ("eta_wrap", 3.0, -3.0)):
        pose = (home[0], home[1], start)
        q[name] = prober.ask(pose, goal_at(0.0, 0.001, heading=heading, pose=pose), ticks=3)
    q["at_goal"] = prober.ask(home, list(home), ticks=3)  # on the goal pose: ρ = 0, η = 0
    for distance in (0.05, 0.03, 0.02, 0.015, 0.012):
        q[f"stop_{distance:g}"] = prober.ask(home, goal_at(0.0, distance))
    bigger = probe_robot(robot, wheel_radius=2.0 * robot.wheel_radius)
    q["small_ahead"] = prober.ask(home, goal_at(0.0, 0.05))
    q["small_ahead_2r"] = prober.ask(home, goal_at(0.0, 0.05), robot=bigger)
    slow = probe_robot(robot, max_wheel_speed=robot.max_wheel_speed / 4.0)
    q["saturating"] = prober.ask(home, goal_at(0.4, 1.0), robot=slow)
    # only the sign of a turn is asked, so a wrong scale (r where 1/r belongs) still reads
    turn_scale = 1e-7 * 2.0 * v_max / robot.axle_length
    return _Answers(q, turn_scale, v_max, robot.max_wheel_speed)


# --- what the trajectories show -----------------------------------------------------------------


def _runs_with_trajectories(runs) -> list:
    return [run for run in runs if run.result is not None]


def _heading_rate(run) -> np.ndarray:
    traj, robot = run.trajectory, run.course.robot
    left, right = traj.requested[:-1, 0], traj.requested[:-1, 1]
    return robot.wheel_radius * (right - left) / robot.axle_length


def _forward_rate(run) -> np.ndarray:
    traj, robot = run.trajectory, run.course.robot
    return robot.wheel_radius * (traj.requested[:-1, 0] + traj.requested[:-1, 1]) / 2.0


def _distance_to(run, x: float, y: float) -> np.ndarray:
    pose = run.trajectory.pose
    return np.hypot(pose[:, 0] - x, pose[:, 1] - y)


def _circles(run) -> bool:
    """The robot turned through more than a full turn while never reaching."""
    theta = np.unwrap(run.trajectory.pose[:, 2])
    return float(np.abs(np.diff(theta)).sum()) > 1.5 * TAU and not run.result.reached


def _rocking_switches(run) -> int:
    """How often the command switched between turning on the spot and driving, within 10 cm of the goal."""
    goal = run.course.goal
    near = _distance_to(run, goal.x, goal.y)[:-1] < 0.10
    forward, turn = np.abs(_forward_rate(run)), np.abs(_heading_rate(run))
    d = run.course.robot.axle_length
    spot = (forward < 0.1 * turn * d / 2.0) & (turn > 1e-6)
    driving = forward > 1e-6
    mode = np.where(spot, 1, np.where(driving, 2, 0))[near]
    mode = mode[mode > 0]
    return int(np.count_nonzero(np.diff(mode))) if len(mode) else 0


def _beyond_limit(runs) -> tuple[int, float]:
    """(runs with a wheel request beyond the limit, the largest request [rad/s])."""
    count, largest = 0, 0.0
    for run in runs:
        requested = np.abs(run.trajectory.requested)
        limit = run.course.robot.max_wheel_speed
        if requested.size and requested.max() > limit * (1 + 1e-6) + 1e-9:
            count += 1
            largest = max(largest, float(requested.max()))
    return count, largest


# --- the rules --------------------------------------------------------------------------------------


def _sign_rules(a: _Answers, found: dict[str, str]) -> tuple[bool, bool]:
    """α's sign, atan, swapped wheels. Returns whether α reads right for goals ahead (x_g > x_r),
    and for every goal (so later rules may build on them)."""
    left, right, ahead = a.turns("left"), a.turns("right"), a.get("ahead")
    eta_left, eta_right = a.turns("eta_left"), a.turns("eta_right")
    if left == -1 and right == 1:
        if eta_left == -1 and eta_right == 1:
            found["left_right"] = ("with the goal to its left it turns right, and on the goal position it turns "
                                   "away from the goal heading too: every turn comes out mirrored")
        else:
            found["alpha_sign"] = ("with the goal 0.3 rad to its left the controller turns right, and the other "
                                   "way round")
        return False, False
    if ahead.ok and left == 1 and right == -1 and ahead.x_dot <= 0.0 and a.turns("ahead") != 0:
        found["alpha_sign"] = ("with the goal straight ahead the controller turns on the spot or backs off, as if "
                               "the goal were behind it: α comes out off by π")
        return False, False
    above = a.get("above")
    behind_left = a.turns("behind_left")
    if left == 1 and right == -1:
        if not above.ok and "ZeroDivisionError" in (above.error or ""):
            found["atan"] = f"with the goal straight above the robot (x_g = x_r): {_failure(above.error)}"
            a.errors["atan"] = _error_core(above.error)
        elif behind_left == -1:
            found["atan"] = ("goals ahead are fine, but with the goal behind it to the left (x_g < x_r) the "
                             "controller turns right, away from it")
        return True, "atan" not in found
    return False, False


def _eta_rules(a: _Answers, found: dict[str, str], tolerance: float, alpha_ok: bool) -> bool:
    eta_left, eta_right = a.get("eta_left"), a.get("eta_right")
    if not (eta_left.ok and eta_right.ok):
        return False
    if a.turns("eta_left") == -1 and a.turns("eta_right") == 1 and alpha_ok:
        found["eta_sign"] = ("on the goal position with the goal heading 0.4 rad to the left, the controller turns "
                             "right, away from it (and the other way round)")
        return False
    if a.turns("eta_left") == 0 and a.turns("eta_right") == 0:
        found["eta_dropped"] = ("on the goal position with the heading 0.4 rad off, the controller does not turn "
                                "(θ̇ ≈ 0 either way)")
        return False
    return a.turns("eta_left") == 1 and a.turns("eta_right") == -1


def _wrap_rules(a: _Answers, found: dict[str, str], alpha_ok: bool, eta_ok: bool) -> None:
    # the α probe has x_g < x_r, so it is read only when α is right for goals behind too
    if alpha_ok and a.turns("alpha_wrap") == -1:
        found["no_wrap"] = ("with the robot facing θ = 3.0 rad and the goal 0.28 rad to its left, just across the "
                            "±π line, the controller turns right: the long way round")
    elif eta_ok and a.turns("eta_wrap") == -1:
        found["no_wrap"] = ("on the goal position facing θ = 3.0 rad with the goal heading −3.0 rad (0.28 rad to "
                            "the left), the controller turns right: the long way round")


def _ik_rules(a: _Answers, submission, robot: Robot, found: dict[str, str]) -> None:
    small, big = a.get("small_ahead"), a.get("small_ahead_2r")
    if small.ok and big.ok and small.left + small.right > 1e-9 and big.left + big.right > 1e-9:
        ratio = (small.left + small.right) / (big.left + big.right)
        if ratio < 0.75:
            found["ik_times_r"] = (f"given a wheel twice as large, the controller commands {1 / ratio:.1f}× the "
                                   f"wheel speed for the same goal 5 cm ahead; it should be half")
    if not submission.has("inverse_kinematics"):
        return
    r, d = 0.02, 0.1
    result = submission.call("inverse_kinematics", 0.1, 1.0, r, d)
    got = finite_numbers(result.value, 2) if result.ok else None
    if got is None:
        return
    right_answer = ((0.1 - 1.0 * d / 2) / r, (0.1 + 1.0 * d / 2) / r)
    if _close_pair(got, ((0.1 - 1.0 * d / 2) * r, (0.1 + 1.0 * d / 2) * r)):
        found["ik_times_r"] = (f"your inverse_kinematics(0.1, 1.0, r=0.02, d=0.1) returned {_pair(got)}; "
                               f"dividing by r gives {_pair(right_answer)}")
    elif _close_pair(got, ((0.1 - 1.0 * d) / r, (0.1 + 1.0 * d) / r)):
        found["ik_full_axle"] = (f"your inverse_kinematics(0.1, 1.0, r=0.02, d=0.1) returned {_pair(got)}; with "
                                 f"d/2 it is {_pair(right_answer)}")


def _close_pair(a: Sequence[float], b: Sequence[float]) -> bool:
    return all(abs(x - y) <= 1e-6 * max(1.0, abs(y)) for x, y in zip(a, b))


def _pair(p: Sequence[float]) -> str:
    return f"[{p[0]:.4g}, {p[1]:.4g}]"


#: Where the clipping probe stands the robot: (ρ [m], the goal's bearing α [rad], the goal heading η [rad]),
#: close in with the heading far off, so θ̇ is large while ẋ = p1·ρ is still below any cap.
CLIP_PROBES = ((0.03, 0.2, 2.0), (0.01, 0.2, 1.0), (0.03, 0.2, -1.0), (0.1, 0.5, 1.0))


def _clip(pair: Sequence[float], limit: float) -> list[float]:
    return [max(-limit, min(limit, v)) for v in pair]


def _scaled(pair: Sequence[float], limit: float) -> list[float]:
    biggest = max(abs(v) for v in pair)
    return list(pair) if biggest <= limit else [v * limit / biggest for v in pair]


def _clip_probe(prober: Prober, robots: Sequence[Robot]) -> str | None:
    """Per-wheel clipping from a command whose unscaled wheels exceed the limit (problem 1).

    The same question is asked with the robot's limit and with the limit raised 2× and 4×: the
    raised limit shows the wheels the controller wants. When the real command is exactly those
    wheels clipped one by one — and scaling both by one factor would give a different command —
    the ratio φ̇_R/φ̇_L, and so the turn, was bent by clipping."""
    for robot in robots:
        limit = robot.max_wheel_speed
        for rho, alpha, eta in CLIP_PROBES:
            goal = _ahead(HOME, alpha, rho) + [eta]
            got = prober.ask(HOME, goal, robot=probe_robot(robot))
            if not got.ok or abs(max(abs(got.left), abs(got.right)) - limit) > 1e-9 * limit:
                continue  # no wheel at the limit: nothing was cut here
            for k in (2.0, 4.0):
                free = prober.ask(HOME, goal, robot=probe_robot(robot, max_wheel_speed=k * limit))
                wanted = (free.left, free.right)
                if not free.ok or max(map(abs, wanted)) <= limit * (1 + 1e-6):
                    continue
                clipped, scaled = _clip(wanted, limit), _scaled(wanted, limit)
                if (max(abs(x - y) for x, y in zip((got.left, got.right), clipped)) <= 1e-6 * limit
                        and max(abs(x - y) for x, y in zip(clipped, scaled)) > 0.05 * limit):
                    side = "left" if alpha > 0 else "right"
                    turn = "left" if eta > 0 else "right"
                    return (f"{robot.name} {rho * 100:g} cm from the goal ({abs(alpha):g} rad to its {side}, the goal "
                            f"heading {abs(eta):g} rad to the {turn}): with the limit raised to {k * limit:.2f} rad/s "
                            f"the controller asks for {_pair(wanted)} rad/s, at the real limit {limit:.2f} it sends "
                            f"{_pair((got.left, got.right))}, each wheel cut on its own — φ̇_R/φ̇_L goes from "
                            f"{_ratio(wanted)} to {_ratio((got.left, got.right))} and the turn is bent (scaling both "
                            f"gives {_pair(scaled)})")
    return None


def _ratio(pair: Sequence[float]) -> str:
    return f"{pair[1] / pair[0]:.2f}" if abs(pair[0]) > 1e-12 else "±∞"


def _limit_rules(a: _Answers, prober: Prober, runs, robot: Robot, found: dict[str, str], turns_left: bool) -> None:
    sat = a.get("saturating")
    slow_limit = robot.max_wheel_speed / 4.0
    if (turns_left and sat.ok and abs(abs(sat.left) - slow_limit) < 1e-9 and abs(sat.left - sat.right) < 1e-9):
        found["clipping"] = (f"with wheels limited to {slow_limit:.2f} rad/s and the goal 0.4 rad to the left, both "
                             f"wheels came out at {sat.left:.2f} rad/s: a straight line, the turn lost")
    else:
        # the robots of failed runs first: the evidence is best shown where it cost a run
        failed = [run.course.robot for run in runs if not run.result.reached]
        robots = list({r.name: r for r in failed + [robot] + [run.course.robot for run in runs]}.values())
        clipped = _clip_probe(prober, robots)
        if clipped:
            found["clipping"] = clipped
    count, largest = _beyond_limit(runs)
    if count:
        found["no_scaling"] = (f"in {count} of {len(runs)} runs a wheel was commanded beyond the limit, up to "
                               f"{largest:.2f} rad/s (max_wheel_speed {robot.max_wheel_speed:.2f})")


def _speed_rules(a: _Answers, runs, failed, tolerance: float, found: dict[str, str], alpha_ok: bool) -> None:
    far, close = a.get("far_ahead"), a.get("close_ahead")
    stops = [float(k.split("_")[1]) for k, r in a.replies.items()
             if k.startswith("stop_") and r.at_rest(a.limit)]
    stops = [s for s in stops if s > tolerance * 1.05]
    if stops:
        radius = max(stops)
        ends = [run.result.final_rho for run in failed if run.result.final_rho > tolerance]
        if ends and any(abs(rho - radius) < radius for rho in ends):
            found["stop_radius"] = (f"with the goal {radius * 1000:.0f} mm straight ahead the controller already "
                                    f"stops (the tolerance is {tolerance * 1000:g} mm), and failed runs end "
                                    f"{min(ends) * 1000:.0f}–{max(ends) * 1000:.0f} mm short")
    if far.ok and close.ok and far.x_dot > 0.05 * a.v_max and close.x_dot >= 0.7 * far.x_dot:
        through = [run for run in failed if _distance_to(run, run.course.goal.x, run.course.goal.y).min()
                   <= 2 * tolerance]
        if through:
            found["no_slowdown"] = (f"2 cm from the goal it still drives at {close.x_dot * 1000:.0f} mm/s, as fast "
                                    f"as 1 m away ({far.x_dot * 1000:.0f} mm/s); in '{through[0].course.label}' it "
                                    f"came within {2 * tolerance * 1000:g} mm of the goal and did not stop there")
    if not alpha_ok:
        return
    behind, side = a.get("behind"), a.get("side")
    circling = [run for run in failed if _circles(run)]
    if behind.ok and behind.x_dot > 0.3 * a.v_max and circling:
        found["xdot_dominates"] = (f"with the goal behind it the controller drives forward at "
                                   f"{behind.x_dot * 1000:.0f} mm/s, away from it; '{circling[0].course.label}' "
                                   f"circled without reaching")
    elif side.ok and side.x_dot > 0 and circling:
        needed = 0.3 / (2.0 * math.sin(1.2))  # the arc through the goal 0.3 m away at 1.2 rad
        radius = side.x_dot / abs(side.theta_dot) if abs(side.theta_dot) > 1e-9 else math.inf
        if radius > 2.0 * needed:
            found["xdot_dominates"] = (f"with the goal 0.3 m away 1.2 rad to the side it drives an arc of "
                                       f"{radius:.2f} m radius where {needed:.2f} m would reach it; "
                                       f"'{circling[0].course.label}' circled without reaching")


#: A command this far above zero on the goal pose is not a stop [fraction of the wheel limit].
STOP_FRACTION = 0.01


def _stop_rules(a: _Answers, failed, found: dict[str, str]) -> None:
    """The controller does not command zero on the goal pose, and a run shows it driving while
    on the goal pose (within both tolerances)."""
    at_goal = a.get("at_goal")
    if not at_goal.ok or max(abs(at_goal.left), abs(at_goal.right)) <= STOP_FRACTION * a.limit:
        return
    driven = sorted(((_driven_on_goal(run), run) for run in failed), key=lambda er: -er[0])
    if not driven or driven[0][0] == 0:
        return
    episodes, run = driven[0]
    found["never_stops"] = (f"standing on the goal pose (ρ = 0, η = 0) the controller still commands "
                            f"{_pair((at_goal.left, at_goal.right))} rad/s "
                            f"({max(abs(at_goal.left), abs(at_goal.right)) / a.limit:.0%} of the limit); in "
                            f"'{run.course.label}' the robot was on the goal pose (inside both tolerances) "
                            f"{episodes} time{'s' if episodes > 1 else ''} and each time drove on instead of "
                            f"stopping")


def _driven_on_goal(run) -> int:
    """How often the robot came onto the goal pose (inside the position and heading tolerances)
    and was commanded to move there (a wheel above STOP_FRACTION of the limit)."""
    goal, traj = run.course.goal, run.trajectory
    position, heading = run.course_set.tolerances_for(run.course)
    on = _distance_to(run, goal.x, goal.y)[:-1] <= position
    if math.isfinite(goal.theta):
        on &= np.abs(np.remainder(traj.pose[:-1, 2] - goal.theta + math.pi, TAU) - math.pi) <= heading
    wheels = np.abs(traj.requested[:-1]).max(axis=1) / run.course.robot.max_wheel_speed if len(traj) > 1 else \
        np.zeros(0)
    moving = on & (wheels > STOP_FRACTION)
    return int(np.count_nonzero(np.diff(np.concatenate([[0], moving.astype(np.int8)])) == 1))


def _opposed_steering(run) -> tuple[int, int]:
    """Within 10 cm of the goal, on ticks where α and η point opposite ways (each beyond 0.05 rad):
    (ticks whose θ̇ followed α, ticks whose θ̇ followed η) — the evidence that the two fight."""
    traj = run.trajectory
    goal = run.course.goal
    if not math.isfinite(goal.theta):
        return 0, 0
    pose = traj.pose[:-1]
    near = _distance_to(run, goal.x, goal.y)[:-1] < 0.10
    alpha = np.remainder(np.arctan2(goal.y - pose[:, 1], goal.x - pose[:, 0]) - pose[:, 2] + math.pi, TAU) - math.pi
    eta = np.remainder(goal.theta - pose[:, 2] + math.pi, TAU) - math.pi
    turn = _heading_rate(run)
    opposed = near & (np.sign(alpha) != np.sign(eta)) & (np.abs(alpha) > 0.05) & (np.abs(eta) > 0.05) \
        & (np.abs(turn) > 1e-6)
    return (int(np.count_nonzero(opposed & (np.sign(turn) == np.sign(alpha)))),
            int(np.count_nonzero(opposed & (np.sign(turn) == np.sign(eta)))))


def _fight_rules(a: _Answers, failed, found: dict[str, str], alpha_ok: bool, eta_ok: bool) -> None:
    if not (alpha_ok and eta_ok):
        return
    if a.turns("fight") == -1 and failed:
        found["alpha_eta_fight"] = ("30 cm from the goal, with the goal 0.4 rad to the left and the goal heading "
                                    "1.2 rad to the right, the controller turns right, away from the goal: η "
                                    "outweighs α far from the goal")
        return
    if {"no_scaling", "clipping", "never_stops"} & set(found):
        return  # saturated turns rock too (problem 1 first), and so does a robot that drives off the goal
    rocking = sorted(((_rocking_switches(run), _opposed_steering(run), run) for run in failed),
                     key=lambda nr: -nr[0])
    # rocking is read as a fight only where α and η pulled opposite ways and θ̇ obeyed each in turn
    rocking = [(n, steer, run) for n, steer, run in rocking if n >= 6 and min(steer) >= 3]
    if rocking:
        n, (by_alpha, by_eta), run = rocking[0]
        found["alpha_eta_fight"] = (f"in '{run.course.label}' the command switched {n} times between turning on the "
                                    f"spot and driving within 10 cm of the goal; where α and η pointed opposite ways "
                                    f"θ̇ followed α on {by_alpha} ticks and η on {by_eta}: two branches rocking")


def _never_moves(a: _Answers, runs, found: dict[str, str]) -> bool:
    """Every probe answered zero wheels and every run stayed where it started."""
    if not all(reply.at_rest(a.limit) for reply in a.replies.values()):
        return False
    if not all(run.trajectory.path_length < 0.005 and
               abs(float(np.remainder(run.trajectory.pose[-1, 2] - run.trajectory.pose[0, 2] + math.pi, TAU)
                         - math.pi)) < 0.02 for run in runs):
        return False
    where = f"; in all {len(runs)} runs the robot stayed where it started" if runs else ""
    found["never_moves"] = f"on every probe (goal ahead, left, right, behind) step returned [0, 0]{where}"
    return True


# --- lab 4: the state machine ---------------------------------------------------------------------


def _waypoint_rules(prober: Prober, runs, failed, found: dict[str, str], errors: dict[str, str]) -> None:
    # the robot on waypoint 1 (heading None), facing waypoint 2 one radian to the left of +x
    w1 = [HOME[0], HOME[1], None]
    w2 = _ahead((HOME[0], HOME[1], 1.0), 0.0, 0.4) + [None]
    goal = _ahead((w2[0], w2[1], 1.0), 0.0, 0.4) + [1.0]
    on_w1 = prober.ask((HOME[0], HOME[1], 1.0), waypoints=[w1, w2, goal], ticks=3)
    limit = prober.limit
    # three ticks on waypoint 1, then 6 mm past it along the leg (3 mm to the right), still facing
    # waypoint 2 (ahead) with waypoint 1 behind to the left: a machine that switched drives on
    past = [HOME[0] + 0.006 * math.cos(1.0) + 0.003 * math.sin(1.0),
            HOME[1] + 0.006 * math.sin(1.0) - 0.003 * math.cos(1.0), 1.0]
    back = prober.ask((HOME[0], HOME[1], 1.0), waypoints=[w1, w2, goal], ticks=3, then=past)
    v_max = prober.robot.wheel_radius * limit
    turned_back = back.ok and back.x_dot < 0.1 * v_max and back.theta_dot > 1e-3
    hovering = [(run, _hovers_at_waypoint(run)) for run in failed]
    hovering = [(run, kt) for run, kt in hovering if kt is not None]
    if turned_back and hovering:
        run, (k, seconds) = hovering[0]
        start = run.course.start
        where = " (where it started)" if math.hypot(run.waypoints[k].x - start.x, run.waypoints[k].y - start.y) < 0.03 \
            else ""
        found["never_switched"] = (f"after three ticks on waypoint 1 the controller, moved 6 mm past it and facing "
                                   f"waypoint 2, turns back to waypoint 1 instead of driving on; in "
                                   f"'{run.course.label}' the robot stayed within 10 cm of waypoint {k + 1}{where} "
                                   f"for the last {seconds:.1f} s and never went on to waypoint {k + 2}")
    if "never_switched" in found:
        pass  # its turn on waypoint 1 is the turn back to it, not to a heading
    elif not on_w1.ok and "None" in (on_w1.error or ""):
        # the probe gives a pose, so a None the code trips over is a waypoint's heading
        found["heading_demanded"] = (f"given waypoints whose heading is None (pass through points): "
                                     f"{_failure(on_w1.error)}")
        errors["heading_demanded"] = _error_core(on_w1.error)
    elif on_w1.ok and on_w1.at_rest(limit):
        stopped = [(run, _rests_on_waypoint(run)) for run in failed]
        stopped = [(run, k) for run, k in stopped if k is not None]
        evidence = ("standing on waypoint 1 (a pass-through point), facing waypoint 2, the controller keeps the "
                    "wheels at zero")
        if stopped:
            run, k = stopped[0]
            evidence += f"; in '{run.course.label}' the robot came to rest on waypoint {k + 1} and stayed there"
        found["never_switched"] = evidence
    elif on_w1.ok and abs(on_w1.x_dot) < 0.1 * prober.robot.wheel_radius * limit and abs(on_w1.theta_dot) > 1e-3:
        found["heading_demanded"] = ("standing on waypoint 1 (heading None), already facing waypoint 2, the "
                                     "controller turns on the spot instead of driving on")
    for run in failed:
        pinned = _pinned_against(run)
        if pinned:
            found["stuck_against_obstacle"] = f"in '{run.course.label}' {pinned}"
            break
    _skip_probes(prober, found)
    if "skipped_waypoints" not in found:
        for run in runs:
            skipped = _skipped(run)
            if skipped:
                found["skipped_waypoints"] = f"in '{run.course.label}' {skipped}"
                break


def _skip_probes(prober: Prober, found: dict[str, str]) -> None:
    """The robot on waypoint 1 with waypoint 2 one radian to its left and the goal one radian to
    its right: it should turn left, to waypoint 2 — first with waypoint 2 far (0.4 m), then near (8 cm)."""
    home = HOME
    goal = _ahead(home, -1.0, 0.5) + [0.0]
    for distance in (0.4, 0.08):
        w2 = _ahead(home, 1.0, distance) + [None]
        reply = prober.ask(home, waypoints=[[home[0], home[1], None], w2, goal], ticks=2)
        if not reply.ok or reply.theta_dot >= -1e-9:
            continue
        if distance > 0.1:
            found["skipped_waypoints"] = ("on waypoint 1, with waypoint 2 0.4 m to its left and the goal to its right, "
                                          "the controller turns right: it heads for the goal, not waypoint 2")
        else:
            found["skipped_waypoints"] = ("on waypoint 1, with waypoint 2 8 cm to its left and the goal to its right, "
                                          "the controller turns right: it counts waypoint 2 as passed from 8 cm away")
        return


def _rests_on_waypoint(run) -> int | None:
    """The index of the intermediate waypoint the run ended at rest on (within 3 cm), if any."""
    if run.result.reached or not run.waypoints or run.result.outcome not in ("stalled", "stopped", "stuck"):
        return None
    traj = run.trajectory
    limit = run.course.robot.max_wheel_speed
    if np.abs(traj.applied[-1]).max() > 0.05 * limit:
        return None
    x, y = traj.pose[-1, 0], traj.pose[-1, 1]
    for k, w in enumerate(run.waypoints[:-1]):
        if math.hypot(w.x - x, w.y - y) < 0.03:
            return k
    return None


def _hovers_at_waypoint(run) -> tuple[int, float] | None:
    """(the intermediate waypoint the run reached (within 3 cm) and then never left by more than
    10 cm, the seconds it stayed so until the run ended), when at least 2 s."""
    if run.result.reached or len(run.waypoints) < 2:
        return None
    t = run.trajectory.t
    for k, w in enumerate(run.waypoints[:-1]):
        distance = _distance_to(run, w.x, w.y)
        close = np.flatnonzero(distance < 0.03)
        if not len(close):
            continue
        first = int(close[0])
        if distance[first:].max() < 0.10 and t[-1] - t[first] >= 2.0:
            return k, float(t[-1] - t[first])
    return None


def _pinned_against(run) -> str | None:
    traj = run.trajectory
    if run.result.reached or not len(traj) or not traj.bumped[-5:].any():
        return None
    wheels = np.abs(traj.requested[-5:-1])
    if not len(wheels) or wheels.max() < 0.05 * run.course.robot.max_wheel_speed:
        return None
    contacts = traj.contacts
    obstacles = run.course.world.obstacles
    what = "a wall"
    if len(contacts):
        index = int(contacts[-1][1])
        if 0 <= index < len(obstacles):
            what = obstacles[index].label
    first = float(traj.t[np.flatnonzero(traj.bumped)[0]]) if traj.bumped.any() else float(traj.t[-1])
    return (f"the robot pushed against {what} with its wheels driven until the run ended at "
            f"{traj.t[-1]:.1f} s (first contact at {first:.1f} s)")


def _skipped(run) -> str | None:
    """A waypoint the robot passed no closer than 10 cm, though after the waypoint before it (or
    from the start) it went on: at least 25 cm closer to a later waypoint, and nearer to that one
    than it ever came to the skipped one. (Nearer by distance alone is no evidence: a robot that
    stays on a waypoint is often nearer some later one of a winding path than the next.)"""
    if not run.waypoints or len(run.waypoints) < 3:
        return None
    distances = [_distance_to(run, w.x, w.y) for w in run.waypoints]
    closest = [float(d.min()) for d in distances]
    for k in range(len(run.waypoints) - 1):
        if closest[k] <= 0.10:
            continue
        since = int(np.argmin(distances[k - 1])) if k else 0  # at the waypoint before (or the start)
        for j in range(k + 1, len(run.waypoints)):
            after = distances[j][since:]
            gain = float(after[0] - after.min())
            if gain >= 0.25 and float(after.min()) < closest[k] - 0.05:
                w = run.waypoints[k]
                return (f"waypoint {k + 1} of {len(run.waypoints)} at ({w.x:.2f}, {w.y:.2f}): the robot passed no "
                        f"closer than {closest[k] * 100:.0f} cm, yet {f'after waypoint {k}' if k else 'from the start'} "
                        f"it drove {gain * 100:.0f} cm closer to waypoint {j + 1}")
    return None


# --- the entry point --------------------------------------------------------------------------------


def diagnose(submission, entry: str, kind: str, robot: Robot, runs: Sequence = (),
             tolerance: float = 0.01) -> tuple[Diagnosis, ...]:
    """The mistakes the evidence shows, most basic first (a sign before a gain).

    ``runs`` are the graded LabRuns of the lab's closed-loop course sets (their trajectories are
    read); ``tolerance`` [m] the position tolerance. The probes only ask plain questions of fresh objects, so this never
    changes a run; it never raises for what the student's code does.
    """
    prober = Prober(submission, entry, kind, robot)
    with_traj = _runs_with_trajectories(runs)
    failed = [run for run in with_traj if not run.result.reached]
    answers = _law_probes(prober, tolerance)
    found: dict[str, str] = {}
    _ik_rules(answers, submission, robot, found)
    if "ik_times_r" not in found and _never_moves(answers, with_traj, found):
        return (_diagnosis("never_moves", found["never_moves"]),)  # every other answer would be a zero
    alpha_ahead_ok, alpha_ok = _sign_rules(answers, found)
    eta_ok = _eta_rules(answers, found, tolerance, alpha_ahead_ok)
    _wrap_rules(answers, found, alpha_ok, eta_ok)
    _limit_rules(answers, prober, with_traj, robot, found, answers.turns("left") == 1)
    _speed_rules(answers, with_traj, failed, tolerance, found, alpha_ok)
    _stop_rules(answers, failed, found)
    _fight_rules(answers, failed, found, alpha_ok, eta_ok)
    if kind == "waypoints":
        _waypoint_rules(prober, with_traj, failed, found, answers.errors)
    return tuple(_diagnosis(name, found[name], answers.errors.get(name, "")) for name in NAMES if name in found)
