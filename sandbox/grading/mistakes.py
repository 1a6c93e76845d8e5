"""The catalogue of classic mistakes: what each looks like in a wrong answer, and the hint that
names it. :mod:`.function_checks` compares every wrong answer with the mistakes of its function
and the feedback names the ones it matches (the book's α sign convention, a missing angle wrap,
``atan`` for ``atan2``, wheel radius and axle length swapped, …)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable

from .. import kinematics as K
from ..contracts import finite_numbers
from .compare import (angle_diff, angle_is, bearing, close, errors_reference, integrators, play_kinematic, pose_equal,
                      three_parse, ticks_motion, update_motion, vector_equal)

__all__ = ["ATAN", "INVERSE_T", "LEFT_RIGHT", "MISTAKES", "Mistake", "NO_WRAP", "SIGN_CONVENTION", "SWAPPED_R_D"]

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


def _no_dt(args: tuple) -> tuple:
    pose, phi_l, phi_r, dt, r, d = args
    return pose, phi_l, phi_r, 1.0, r, d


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
        if kind == "sign":  # −α, or the book's θ_r − atan2(y_r − y_g, x_r − x_g) = π − α
            return (angle_diff(-alpha, alpha) > 0.05 and angle_diff(turn, -alpha) <= 0.01) or (
                angle_diff(turn, math.pi - alpha) <= 0.01 and angle_diff(math.pi - alpha, alpha) > 0.05)
        if kind == "atan":
            return angle_diff(turn, alpha + math.pi) <= 0.01 and math.hypot(ends[-1].x - goal[0], ends[-1].y - goal[1]) > 1e-3
        if kind == "last_turn":
            at_goal = math.hypot(ends[-1].x - goal[0], ends[-1].y - goal[1]) <= 1e-3
            return at_goal and angle_diff(ends[-1].theta, goal[2]) > 0.005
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
     Mistake("no_dt", "multiply the world velocity by Δt: pose(k+1) = pose(k) + T(θ)·ξ̇_R·Δt",
             _odometry_variant(lambda *a: update_motion(*_no_dt(a)))),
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
     Mistake("eta_sign", "η = θ_g − θ_r: how far the robot still has to turn to the goal heading",
             _component_mistake(2, lambda p, g: (p[2] - g[2],))),
     Mistake("no_wrap", NO_WRAP, _no_wrap),
     Mistake("rho_squared", "ρ is the distance: take the square root, math.hypot(dx, dy)", _rho_squared)),
    "three_commands": (Mistake("beyond_limit", "keep every wheel speed within robot['max_wheel_speed']: beyond it the motor saturates "
                             "and the robot does not turn or drive as far as you computed (problem 1)",
             _three_mistake("beyond_limit")),
     Mistake("sign", SIGN_CONVENTION, _three_mistake("sign")),
     Mistake("atan", ATAN, _three_mistake("atan")),
     Mistake("last_turn", "after the first turn the heading is θ_r + α; the last turn must be η − α (wrapped) to end "
                          "at the goal heading", _three_mistake("last_turn")),
     Mistake("swapped_r_d", SWAPPED_R_D, _three_mistake("swapped_r_d"))),
}
