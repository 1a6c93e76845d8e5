"""How the checks compare a student's answer with the reference: tolerances, angles modulo 2π,
the reference motions of the odometry and three-command functions, and values quoted in feedback."""

from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

from .. import kinematics as K
from ..contracts import finite_numbers, one_line
from ..geometry import Pose, angle_between, wrap_angle

__all__ = ["TAU", "angle_diff", "close", "errors_reference", "fmt", "integrators", "play_kinematic", "pose_equal",
           "three_parse", "ticks_motion", "update_motion", "vector_equal"]

TAU = 2.0 * math.pi


def fmt(value: Any) -> str:
    if isinstance(value, bool) or value is None:
        return repr(value)
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        return f"{float(value):.6g}"
    if isinstance(value, dict):
        return f"<robot {value['name']}>" if "name" in value else "{…}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(fmt(v) for v in value) + "]"
    return one_line(repr(value), 60)


def call_text(name: str, args: Sequence[Any]) -> str:
    return f"{name}({', '.join(fmt(a) for a in args)})"


def close(a: float, b: float, atol: float = 1e-9, rtol: float = 1e-6) -> bool:
    return abs(a - b) <= atol + rtol * abs(b)


def vector_equal(a: Sequence[float], b: Sequence[float]) -> bool:
    return all(close(x, y) for x, y in zip(a, b))


angle_diff = angle_between  # how far apart two headings are [rad], in [0, π]


def pose_equal(a: Sequence[float], b: Sequence[float], atol: float = 1e-7) -> bool:
    """Positions within ``atol`` [m], headings equal modulo 2π."""
    return (abs(a[0] - b[0]) <= atol + 1e-7 * abs(b[0]) and abs(a[1] - b[1]) <= atol + 1e-7 * abs(b[1])
            and angle_diff(a[2], b[2]) <= 1e-7)


def angle_is(value: float, *candidates: float) -> bool:
    """``value`` equals one of the candidates, wrapped into (−π, π] or left unwrapped."""
    return any(abs(value - c) <= 1e-7 or abs(value - wrap_angle(c)) <= 1e-7 for c in candidates)


def bearing(pose, goal) -> float:
    return math.atan2(goal[1] - pose[1], goal[0] - pose[0])


def integrators(pose: Sequence[float], distance: float, turn: float) -> list[list[float]]:
    """The pose after moving ``distance`` while turning by ``turn``, by every first-order-or-better
    scheme we accept: Euler (old heading), Euler with the new heading, the midpoint rule, the exact arc."""
    x, y, theta = pose
    out = []
    for heading in (theta, theta + turn, theta + turn / 2.0):
        out.append([x + distance * math.cos(heading), y + distance * math.sin(heading), theta + turn])
    out.append(list(K.integrate_arc(Pose(x, y, theta), distance, turn)))
    return out


def update_motion(pose, phi_l, phi_r, dt, r, d) -> tuple[float, float]:
    v, _, w = K.forward_kinematics(phi_l, phi_r, r, d)
    return v * dt, w * dt


def ticks_motion(pose, dl, dr, tpr, r, d, scale: float = TAU) -> tuple[float, float]:
    s_l, s_r = r * scale * dl / tpr, r * scale * dr / tpr
    return (s_l + s_r) / 2.0, (s_r - s_l) / d


def errors_reference(pose, goal) -> list[float]:
    return list(K.pose_errors(Pose(*pose), Pose(*goal)))


def play_kinematic(pose: Sequence[float], commands: Sequence[Sequence[float]], robot: dict) -> list[Pose]:
    """The poses after each [φ̇_L, φ̇_R, duration] command, by exact kinematics (no physics)."""
    p = Pose(*pose)
    out = []
    for left, right, duration in commands:
        v, _, w = K.forward_kinematics(left, right, robot["wheel_radius"], robot["axle_length"])
        p = K.integrate_arc(p, v * duration, w * duration)
        out.append(p)
    return out


def three_parse(value: Any) -> list[list[float]] | None:
    if not isinstance(value, list) or len(value) != 3:
        return None
    commands = [finite_numbers(c, 3) for c in value]
    if any(c is None or c[2] < 0 for c in commands):
        return None
    return commands  # type: ignore[return-value]
