"""Kinematics of a differential-drive robot, as pure functions (no physics, no state).

Symbols follow the lecture notes: φ̇_L, φ̇_R wheel speeds [rad/s]; r wheel radius [m];
d axle length, wheel to wheel [m]; ẋ_R forward speed [m/s]; θ̇ yaw rate [rad/s], positive
counter-clockwise (z axis out of the table).

    ẋ_R = r(φ̇_L + φ̇_R)/2        θ̇ = r(φ̇_R − φ̇_L)/d          (forward kinematics)
    φ̇_L = (ẋ_R − θ̇·d/2)/r       φ̇_R = (ẋ_R + θ̇·d/2)/r      (inverse kinematics)
"""

from __future__ import annotations

import math

from .geometry import Pose, wrap_angle

__all__ = [
    "forward_kinematics", "integrate_arc", "inverse_kinematics", "odometry_arc", "odometry_euler",
    "odometry_from_ticks", "pose_errors", "robot_to_world_velocity", "ticks_to_radians", "world_to_robot_velocity",
]


def forward_kinematics(phi_l: float, phi_r: float, r: float, d: float) -> tuple[float, float, float]:
    """Wheel speeds φ̇_L, φ̇_R [rad/s] → robot-frame velocity (ẋ_R [m/s], ẏ_R [m/s], θ̇ [rad/s]).

    ẏ_R is always 0: the wheels do not slide sideways.

    >>> forward_kinematics(1.0, 1.0, r=0.02, d=0.05)
    (0.02, 0.0, 0.0)
    """
    return r * (phi_l + phi_r) / 2.0, 0.0, r * (phi_r - phi_l) / d


def inverse_kinematics(x_dot: float, theta_dot: float, r: float, d: float) -> tuple[float, float]:
    """Forward speed ẋ_R [m/s] and yaw rate θ̇ [rad/s] → wheel speeds (φ̇_L, φ̇_R) [rad/s].

    >>> inverse_kinematics(0.0, 1.0, r=0.5, d=1.0)
    (-1.0, 1.0)
    """
    half_turn = theta_dot * d / 2.0
    return (x_dot - half_turn) / r, (x_dot + half_turn) / r


def robot_to_world_velocity(theta: float, x_dot_r: float, y_dot_r: float, theta_dot: float) -> tuple[float, float, float]:
    """ξ̇_I = T(θ) ξ̇_R: a robot-frame velocity expressed in the world frame."""
    c, s = math.cos(theta), math.sin(theta)
    return c * x_dot_r - s * y_dot_r, s * x_dot_r + c * y_dot_r, theta_dot


def world_to_robot_velocity(theta: float, x_dot_i: float, y_dot_i: float, theta_dot: float) -> tuple[float, float, float]:
    """ξ̇_R = T⁻¹(θ) ξ̇_I: a world-frame velocity expressed in the robot frame."""
    c, s = math.cos(theta), math.sin(theta)
    return c * x_dot_i + s * y_dot_i, -s * x_dot_i + c * y_dot_i, theta_dot


def odometry_euler(pose: Pose, phi_l: float, phi_r: float, dt: float, r: float, d: float) -> Pose:
    """One Euler step of the notes: pose(k+1) = pose(k) + T(θ_k)·ξ̇_R·Δt. Heading wrapped."""
    v, _, w = forward_kinematics(phi_l, phi_r, r, d)
    return Pose(
        pose.x + math.cos(pose.theta) * v * dt,
        pose.y + math.sin(pose.theta) * v * dt,
        wrap_angle(pose.theta + w * dt),
    )


def odometry_arc(pose: Pose, phi_l: float, phi_r: float, dt: float, r: float, d: float) -> Pose:
    """Exact integration over Δt of constant wheel speeds: the robot moves along a circular arc."""
    v, _, w = forward_kinematics(phi_l, phi_r, r, d)
    return integrate_arc(pose, v * dt, w * dt)


def integrate_arc(pose: Pose, distance: float, turn: float) -> Pose:
    """Move a pose along an arc of length ``distance`` [m] that turns by ``turn`` [rad]."""
    theta = pose.theta
    if abs(turn) < 1e-9:
        # Straight-line limit of the arc, evaluated at the mid heading (second-order accurate).
        mid = theta + turn / 2.0
        dx, dy = distance * math.cos(mid), distance * math.sin(mid)
    else:
        radius = distance / turn
        dx = radius * (math.sin(theta + turn) - math.sin(theta))
        dy = -radius * (math.cos(theta + turn) - math.cos(theta))
    return Pose(pose.x + dx, pose.y + dy, wrap_angle(theta + turn))


def ticks_to_radians(ticks: float, ticks_per_revolution: float) -> float:
    """Encoder ticks → wheel rotation [rad]."""
    return ticks * 2.0 * math.pi / ticks_per_revolution


def odometry_from_ticks(
    pose: Pose, delta_ticks_l: float, delta_ticks_r: float, ticks_per_revolution: float, r: float, d: float
) -> Pose:
    """Dead reckoning from encoder increments: each wheel's arc length, then the exact arc."""
    s_l = r * ticks_to_radians(delta_ticks_l, ticks_per_revolution)
    s_r = r * ticks_to_radians(delta_ticks_r, ticks_per_revolution)
    return integrate_arc(pose, (s_l + s_r) / 2.0, (s_r - s_l) / d)


def pose_errors(pose: Pose, goal: Pose) -> tuple[float, float, float]:
    """The error terms of the notes, z axis out of the table:

    ρ = √((x_r − x_g)² + (y_r − y_g)²)          distance [m]
    α = atan2(y_g − y_r, x_g − x_r) − θ_r        bearing [rad], wrapped to (−π, π]
    η = θ_g − θ_r                                heading [rad], wrapped to (−π, π]

    >>> rho, alpha, eta = pose_errors(Pose(0, 0, 0), Pose(0, 1, math.pi))
    >>> round(rho, 6), round(alpha, 6), round(eta, 6)
    (1.0, 1.570796, 3.141593)
    """
    dx, dy = goal.x - pose.x, goal.y - pose.y
    rho = math.hypot(dx, dy)
    alpha = wrap_angle(math.atan2(dy, dx) - pose.theta) if rho > 0.0 else 0.0
    eta = wrap_angle(goal.theta - pose.theta)
    return rho, alpha, eta
