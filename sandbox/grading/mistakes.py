"""The catalogue of classic mistakes: what each looks like in a wrong answer, and the hint that
names it. :mod:`.function_checks` compares every wrong answer with the mistakes of its function
and the feedback names the ones it matches (the book's α sign convention, a missing angle wrap,
``atan`` for ``atan2``, wheel radius and axle length swapped, …).

A function that builds on another of the student's (update_odometry on forward_kinematics,
three_commands on inverse_kinematics and pose_errors) may be wrong only because that one is:
:data:`FOLLOW_ONS` redoes a wrong answer from the student's own helper (called with the same
inputs) and, when the answer is right given a helper that is itself wrong there, names the
helper instead — a function that follows its helper faithfully is never blamed for it."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Sequence

from .. import kinematics as K
from ..contracts import finite_numbers
from ..geometry import Pose
from .compare import (angle_diff, angle_is, bearing, close, errors_reference, integrators, play_kinematic, pose_equal,
                      three_parse, ticks_motion, update_motion, vector_equal)

__all__ = ["ATAN", "FOLLOW_ONS", "Cause", "HelperCall", "INVERSE_T", "LEFT_RIGHT", "MISTAKES", "Mistake", "NO_WRAP", "SIGN_CONVENTION", "SWAPPED_R_D"]

@dataclass(frozen=True)
class Mistake:
    """A classic mistake: ``matches(args, received)`` recognises it in a wrong answer."""

    name: str
    hint: str
    matches: Callable[[tuple, Any], bool]


SWAPPED_R_D = ("wheel radius and axle length are swapped: the arguments are (…, r, d) with r the wheel "
               "radius and d the axle length, wheel to wheel")


LEFT_RIGHT = ("left and right are swapped: θ̇ = r(φ̇_R − φ̇_L)/d is positive (counter-clockwise, z out of the "
              "table) when the right wheel turns faster")


INVERSE_T = ("you rotated with T⁻¹(θ); robot → world is T(θ): ẋ_I = cos θ·ẋ_R − sin θ·ẏ_R, "
             "ẏ_I = sin θ·ẋ_R + cos θ·ẏ_R")


SIGN_CONVENTION = ("α has the book's sign convention: α = θ_r − atan((y_r − y_g)/(x_r − x_g)) assumes the z axis "
                   "into the table; ours points out of the table, so α = atan2(y_g − y_r, x_g − x_r) − θ_r "
                   "(positive when the goal is to the robot's left)")


ATAN = ("use math.atan2(y_g − y_r, x_g − x_r), not math.atan(dy/dx): atan cannot tell a goal ahead from one "
        "behind (it is off by π whenever x_g < x_r)")


NO_WRAP = ("wrap the angles into (−π, π], e.g. math.atan2(math.sin(a), math.cos(a)); unwrapped, α and η can be "
           "up to 2π and the robot turns the long way round")


def _variant(fn: Callable, n: int) -> Callable[[tuple, Any], bool]:
    def matches(args: tuple, value: Any) -> bool:
        got = finite_numbers(value, n)
        return got is not None and vector_equal(got, list(fn(*args)))
    return matches


def _odometry_variant(motion: Callable[..., tuple[float, float]], transform: Callable | None = None):
    def matches(args: tuple, value: Any) -> bool:
        got = finite_numbers(value, 3)
        if got is None:
            return False
        distance, turn = motion(*args)
        candidates = integrators(args[0], distance, turn)
        if transform is not None:
            candidates = [transform(args[0], c) for c in candidates]
        return any(pose_equal(got, c, atol=1e-6) for c in candidates)
    return matches


def _mirror_y(pose, c):
    """The step rotated with T⁻¹(θ) instead of T(θ): the y displacement flips."""
    return [c[0], pose[1] - (c[1] - pose[1]), c[2]]


def _no_dt(args: tuple, value: Any) -> bool:
    """Δt left out of the step: of x and y, of θ, or of all three."""
    got = finite_numbers(value, 3)
    if got is None:
        return False
    pose, phi_l, phi_r, dt, r, d = args
    v, _, w = K.forward_kinematics(phi_l, phi_r, r, d)
    return any(pose_equal(got, c, atol=1e-6) for distance, turn in ((v, w), (v, w * dt), (v * dt, w))
               for c in integrators(pose, distance, turn))


def _component_mistake(index: int, variants: Callable[[list, list], tuple[float, ...]]):
    def matches(args: tuple, value: Any) -> bool:
        got = finite_numbers(value, 3)
        if got is None:
            return False
        expected = errors_reference(*args)
        if abs(got[index] - expected[index]) <= 1e-7:
            return False
        # a variant that equals the right angle modulo 2π is a wrapping matter, not this mistake
        distinct = [c for c in variants(*args) if math.isfinite(c) and angle_diff(c, expected[index]) > 1e-6]
        return angle_is(got[index], *distinct)
    return matches


def _no_wrap(args: tuple, value: Any) -> bool:
    got = finite_numbers(value, 3)
    if got is None:
        return False
    expected = errors_reference(*args)
    for i in (1, 2):
        if abs(got[i] - expected[i]) > 1e-7 and angle_diff(got[i], expected[i]) <= 1e-7:
            return True
    return False


def _rho_squared(args: tuple, value: Any) -> bool:
    got = finite_numbers(value, 3)
    pose, goal = args
    return got is not None and close(got[0], (goal[0] - pose[0]) ** 2 + (goal[1] - pose[1]) ** 2)


def _at(end, target: Sequence[float]) -> bool:
    """A pose at a target pose, as the three_commands check judges it (1 mm, 0.005 rad)."""
    return math.hypot(end.x - target[0], end.y - target[1]) <= 1e-3 and angle_diff(end.theta, target[2]) <= 0.005


ETA_SIGN = "η = θ_g − θ_r: how far the robot still has to turn to the goal heading"


def _three_mistake(kind: str):
    def matches(args: tuple, value: Any) -> bool:
        pose, goal, robot = args
        commands = three_parse(value)
        if commands is None:
            return False
        rho, alpha, eta = errors_reference(pose, goal)
        if kind == "beyond_limit":
            return any(max(abs(c[0]), abs(c[1])) > robot["max_wheel_speed"] * (1 + 1e-9) for c in commands)
        first = commands[0]
        turn = K.forward_kinematics(first[0], first[1], robot["wheel_radius"], robot["axle_length"])[2] * first[2]
        ends = play_kinematic(pose, commands, robot)
        swapped = _at(play_kinematic(pose, [[c[1], c[0], c[2]] for c in commands], robot)[-1], goal)
        if kind == "left_right":
            return swapped
        if swapped:  # every turn mirrored by the wheels: not a matter of α or η
            return False
        flipped_eta = angle_diff(ends[-1].theta, 2 * pose[2] - goal[2]) <= 0.005  # ends at θ_r − η
        if kind == "eta_sign":
            return (math.hypot(ends[-1].x - goal[0], ends[-1].y - goal[1]) <= 1e-3 and flipped_eta
                    and angle_diff(ends[-1].theta, goal[2]) > 0.005)
        if kind == "sign":  # −α, or the book's θ_r − atan2(y_r − y_g, x_r − x_g) = π − α
            return (angle_diff(-alpha, alpha) > 0.05 and angle_diff(turn, -alpha) <= 0.01) or (
                angle_diff(turn, math.pi - alpha) <= 0.01 and angle_diff(math.pi - alpha, alpha) > 0.05)
        if kind == "atan":
            return angle_diff(turn, alpha + math.pi) <= 0.01 and math.hypot(ends[-1].x - goal[0], ends[-1].y - goal[1]) > 1e-3
        if kind == "last_turn":  # at the goal position, the heading wrong, and not by η's sign
            at_goal = math.hypot(ends[-1].x - goal[0], ends[-1].y - goal[1]) <= 1e-3
            return at_goal and angle_diff(ends[-1].theta, goal[2]) > 0.005 and not flipped_eta
        if kind == "swapped_r_d":
            swapped = dict(robot, wheel_radius=robot["axle_length"], axle_length=robot["wheel_radius"])
            end = play_kinematic(pose, commands, swapped)[-1]
            return math.hypot(end.x - goal[0], end.y - goal[1]) <= 1e-3 and angle_diff(end.theta, goal[2]) <= 0.005
        return False
    return matches


#: Each student function's classic mistakes, in the order the feedback prefers them.
MISTAKES: dict[str, tuple[Mistake, ...]] = {
    "forward_kinematics": (Mistake("swapped_r_d", SWAPPED_R_D, _variant(lambda pl, pr, r, d: K.forward_kinematics(pl, pr, d, r), 3)),
     Mistake("left_right", LEFT_RIGHT, _variant(lambda pl, pr, r, d: K.forward_kinematics(pr, pl, r, d), 3)),
     Mistake("half_axle", "θ̇ = r(φ̇_R − φ̇_L)/d with d the whole axle length (wheel to wheel), not d/2",
             _variant(lambda pl, pr, r, d: K.forward_kinematics(pl, pr, r, d / 2), 3)),
     Mistake("no_half", "ẋ_R is the mean of the two rim speeds: r(φ̇_L + φ̇_R)/2",
             _variant(lambda pl, pr, r, d: (r * (pl + pr), 0.0, r * (pr - pl) / d), 3))),
    "robot_to_world": (Mistake("inverse_T", INVERSE_T, _variant(K.world_to_robot_velocity, 3)),
     Mistake("degrees", "θ is in radians: use math.cos(theta) directly, no conversion",
             _variant(lambda th, x, y, w: K.robot_to_world_velocity(math.radians(th), x, y, w), 3)),
     Mistake("ignores_y_dot_r", "ẏ_R is an input too: include the −sin θ·ẏ_R and cos θ·ẏ_R terms of T(θ)",
             _variant(lambda th, x, y, w: K.robot_to_world_velocity(th, x, 0.0, w), 3))),
    "update_odometry": (Mistake("swapped_r_d", SWAPPED_R_D, _odometry_variant(lambda p, pl, pr, dt, r, d: update_motion(p, pl, pr, dt, d, r))),
     Mistake("left_right", LEFT_RIGHT, _odometry_variant(lambda p, pl, pr, dt, r, d: update_motion(p, pr, pl, dt, r, d))),
     Mistake("no_dt", "multiply the world velocity by Δt, in x and y as in θ: pose(k+1) = pose(k) + T(θ)·ξ̇_R·Δt",
             _no_dt),
     Mistake("inverse_T", INVERSE_T, _odometry_variant(update_motion, _mirror_y))),
    "odometry_from_encoders": (Mistake("swapped_r_d", SWAPPED_R_D, _odometry_variant(lambda p, dl, dr, t, r, d: ticks_motion(p, dl, dr, t, d, r))),
     Mistake("left_right", LEFT_RIGHT, _odometry_variant(lambda p, dl, dr, t, r, d: ticks_motion(p, dr, dl, t, r, d))),
     Mistake("no_2pi", "ticks → radians: Δφ = 2π·Δticks/ticks_per_rev (one revolution is 2π rad)",
             _odometry_variant(lambda p, dl, dr, t, r, d: ticks_motion(p, dl, dr, t, r, d, scale=1.0))),
     Mistake("degrees", "work in radians: Δφ = 2π·Δticks/ticks_per_rev, not 360·Δticks/ticks_per_rev",
             _odometry_variant(lambda p, dl, dr, t, r, d: ticks_motion(p, dl, dr, t, r, d, scale=360.0))),
     Mistake("inverse_T", INVERSE_T, _odometry_variant(ticks_motion, _mirror_y))),
    "inverse_kinematics": (Mistake("swapped_r_d", SWAPPED_R_D, _variant(lambda x, w, r, d: K.inverse_kinematics(x, w, d, r), 2)),
     Mistake("left_right", LEFT_RIGHT, _variant(lambda x, w, r, d: K.inverse_kinematics(x, w, r, d)[::-1], 2)),
     Mistake("full_axle", "each wheel is d/2 from the centre: φ̇_L = (ẋ_R − θ̇·d/2)/r, φ̇_R = (ẋ_R + θ̇·d/2)/r",
             _variant(lambda x, w, r, d: K.inverse_kinematics(x, w, r, 2 * d), 2))),
    "pose_errors": (Mistake("alpha_sign", SIGN_CONVENTION, _component_mistake(1, lambda p, g: (
        p[2] - math.atan2(p[1] - g[1], p[0] - g[0]), p[2] - bearing(p, g),
        p[2] - math.atan((p[1] - g[1]) / (p[0] - g[0])) if p[0] != g[0] else math.nan))),
     Mistake("atan", ATAN, _component_mistake(1, lambda p, g: (
        math.atan((g[1] - p[1]) / (g[0] - p[0])) - p[2] if g[0] != p[0] else math.nan,))),
     Mistake("no_theta", "α is the bearing seen from the robot: subtract its heading, α = atan2(…) − θ_r",
             _component_mistake(1, lambda p, g: (bearing(p, g),))),
     Mistake("eta_sign", ETA_SIGN, _component_mistake(2, lambda p, g: (p[2] - g[2],))),
     Mistake("no_wrap", NO_WRAP, _no_wrap),
     Mistake("rho_squared", "ρ is the distance: take the square root, math.hypot(dx, dy)", _rho_squared)),
    "three_commands": (Mistake("beyond_limit", "keep every wheel speed within robot['max_wheel_speed']: beyond it the motor saturates "
                             "and the robot does not turn or drive as far as you computed (problem 1)",
             _three_mistake("beyond_limit")),
     Mistake("left_right", "the wheels of every command are swapped: " + LEFT_RIGHT, _three_mistake("left_right")),
     Mistake("sign", SIGN_CONVENTION, _three_mistake("sign")),
     Mistake("atan", ATAN, _three_mistake("atan")),
     Mistake("eta_sign", "the last turn has η the wrong way round: " + ETA_SIGN + "; the last turn is η − α",
             _three_mistake("eta_sign")),
     Mistake("last_turn", "after the first turn the heading is θ_r + α; the last turn must be η − α (wrapped) to end "
                          "at the goal heading", _three_mistake("last_turn")),
     Mistake("swapped_r_d", SWAPPED_R_D, _three_mistake("swapped_r_d"))),
}


# --- follow-on mistakes: a function right given the student's own, wrong, helper ------------------

#: Calls one of the student's functions: (name, args) → its answer (None when it has none or failed).
HelperCall = Callable[[str, tuple], Any]


@dataclass(frozen=True)
class Cause:
    """A wrong answer explained by a helper of the student's: the helper's inputs and its (wrong) answer."""

    helper: str
    args: tuple
    value: Any


def _wrong_fk(args: tuple, helper: HelperCall) -> list[float] | None:
    """The student's forward_kinematics on ``args`` when it differs from the reference there."""
    got = finite_numbers(helper("forward_kinematics", args), 3)
    return got if got is not None and not vector_equal(got, list(K.forward_kinematics(*args))) else None


def _steps(pose: Sequence[float], velocity: Sequence[float], dt: float) -> list[list[float]]:
    """The poses after ``dt`` at a robot-frame velocity (ẋ_R, ẏ_R, θ̇): every scheme we accept."""
    v, vy, w = velocity
    out = integrators(pose, v * dt, w * dt) if abs(vy) <= 1e-12 else []
    x_dot, y_dot, _ = K.robot_to_world_velocity(pose[2], v, vy, w)
    return out + [[pose[0] + x_dot * dt, pose[1] + y_dot * dt, pose[2] + w * dt]]


def _update_follows(args: tuple, value: Any, helper: HelperCall) -> tuple[Cause, ...]:
    """update_odometry right given the student's forward_kinematics (or robot_to_world)."""
    got = finite_numbers(value, 3)
    if got is None:
        return ()
    pose, phi_l, phi_r, dt, r, d = args
    fk_args = (phi_l, phi_r, r, d)
    fk = _wrong_fk(fk_args, helper)
    if fk is not None and any(pose_equal(got, c, atol=1e-6) for c in _steps(pose, fk, dt)):
        return (Cause("forward_kinematics", fk_args, fk),)
    velocity = K.forward_kinematics(*fk_args) if fk is None else tuple(fk)
    r2w_args = (pose[2], *velocity)
    world = finite_numbers(helper("robot_to_world", r2w_args), 3)
    if world is None or vector_equal(world, list(K.robot_to_world_velocity(*r2w_args))):
        return ()
    step = [pose[0] + world[0] * dt, pose[1] + world[1] * dt, pose[2] + world[2] * dt]
    if not pose_equal(got, step, atol=1e-6):
        return ()
    return ((Cause("forward_kinematics", fk_args, fk),) if fk is not None else ()) + (
        Cause("robot_to_world", r2w_args, world),)


def _ticks_follow(args: tuple, value: Any, helper: HelperCall) -> tuple[Cause, ...]:
    """odometry_from_encoders right given the student's forward_kinematics of the wheel turns."""
    got = finite_numbers(value, 3)
    if got is None:
        return ()
    pose, dl, dr, tpr, r, d = args
    fk_args = (2 * math.pi * dl / tpr, 2 * math.pi * dr / tpr, r, d)
    fk = _wrong_fk(fk_args, helper)
    if fk is not None and any(pose_equal(got, c, atol=1e-6) for c in _steps(pose, fk, 1.0)):
        return (Cause("forward_kinematics", fk_args, fk),)
    return ()


#: The probe of a student's inverse_kinematics: both terms non-zero, so every classic mistake shows.
IK_PROBE = (0.07, 1.3)


def _intended(commands, robot: dict, helper: HelperCall) -> tuple[Cause, Any] | None:
    """Where the commands go as the student's inverse_kinematics meant them — each command's wheel
    speeds turned back into (ẋ_R, θ̇) through that IK (read off as a linear map) — with the IK's
    cause; None when that IK is right, or not a linear map."""
    r, d = robot["wheel_radius"], robot["axle_length"]
    columns = [finite_numbers(helper("inverse_kinematics", (*unit, r, d)), 2) for unit in ((1.0, 0.0), (0.0, 1.0))]
    probe = (*IK_PROBE, r, d)
    mixed = finite_numbers(helper("inverse_kinematics", probe), 2)
    if any(c is None for c in columns) or mixed is None or vector_equal(mixed, list(K.inverse_kinematics(*probe))):
        return None
    (a, c), (b, e) = columns  # φ̇_L = a·ẋ + b·θ̇, φ̇_R = c·ẋ + e·θ̇
    if not vector_equal(mixed, [a * IK_PROBE[0] + b * IK_PROBE[1], c * IK_PROBE[0] + e * IK_PROBE[1]]):
        return None
    det = a * e - b * c
    if abs(det) < 1e-12:
        return None
    motions = []
    for left, right, duration in commands:
        x_dot, theta_dot = (e * left - b * right) / det, (a * right - c * left) / det
        motions.append((x_dot, theta_dot, duration))
    return Cause("inverse_kinematics", probe, mixed), motions


def _end_of(pose: Sequence[float], motions) -> Pose:
    """The pose after each (ẋ_R [m/s], θ̇ [rad/s], duration [s]) in turn, by exact kinematics."""
    p = Pose(*pose)
    for x_dot, theta_dot, duration in motions:
        p = K.integrate_arc(p, x_dot * duration, theta_dot * duration)
    return p


def _three_follow(args: tuple, value: Any, helper: HelperCall) -> tuple[Cause, ...]:
    """three_commands right given the student's inverse_kinematics and/or pose_errors: the commands,
    as that IK meant them, end where those errors put the goal."""
    pose, goal, robot = args
    commands = three_parse(value)
    if commands is None or any(max(abs(c[0]), abs(c[1])) > robot["max_wheel_speed"] * (1 + 1e-9) for c in commands):
        return ()
    r, d = robot["wheel_radius"], robot["axle_length"]
    plays: list[tuple[tuple[Cause, ...], Any]] = [((), _end_of(pose, [
        (K.forward_kinematics(left, right, r, d)[0], K.forward_kinematics(left, right, r, d)[2], t)
        for left, right, t in commands]))]
    intended = _intended(commands, robot, helper)
    if intended is not None:
        plays.append(((intended[0],), _end_of(pose, intended[1])))
    targets: list[tuple[tuple[Cause, ...], Sequence[float]]] = [((), goal)]
    errors = finite_numbers(helper("pose_errors", (pose, goal)), 3)
    reference = errors_reference(pose, goal)
    if errors is not None and not (close(errors[0], reference[0]) and angle_diff(errors[1], reference[1]) <= 1e-7
                                   and angle_diff(errors[2], reference[2]) <= 1e-7):
        rho, alpha, eta = errors
        where = [pose[0] + rho * math.cos(pose[2] + alpha), pose[1] + rho * math.sin(pose[2] + alpha), pose[2] + eta]
        targets.append(((Cause("pose_errors", (pose, goal), errors),), where))
    for play_causes, end in plays:
        for target_causes, target in targets:
            if (play_causes or target_causes) and _at(end, target):
                return play_causes + target_causes
    return ()


#: The functions that build on others of the student's, and how to redo their answers from them.
FOLLOW_ONS: dict[str, Callable[[tuple, Any, HelperCall], tuple[Cause, ...]]] = {
    "update_odometry": _update_follows,
    "odometry_from_encoders": _ticks_follow,
    "three_commands": _three_follow,
}
