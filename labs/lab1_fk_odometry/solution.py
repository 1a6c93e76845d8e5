"""Lab 1 reference solution: forward kinematics and odometry.

Plain Python (the grader runs it on its own, without the sandbox package). Conventions: x right,
y up, z out of the table, θ counter-clockwise from +x; metres, seconds, radians.
"""

import math


def wrap(angle):
    """An angle in radians wrapped into (−π, π]."""
    wrapped = math.fmod(angle + math.pi, 2.0 * math.pi)
    if wrapped <= 0.0:
        wrapped += 2.0 * math.pi
    return wrapped - math.pi


def forward_kinematics(phi_l, phi_r, r, d):
    """Wheel speeds [rad/s] → the robot-frame velocity (ẋ_R [m/s], ẏ_R [m/s], θ̇ [rad/s]).

    Each wheel's rim moves at r·φ̇; the robot moves at their mean and turns by their difference
    over the axle length d (wheel to wheel). The wheels do not slide sideways: ẏ_R = 0.
    """
    x_dot_r = r * (phi_l + phi_r) / 2.0
    theta_dot = r * (phi_r - phi_l) / d
    return x_dot_r, 0.0, theta_dot


def robot_to_world(theta, x_dot_r, y_dot_r, theta_dot):
    """ξ̇_I = T(θ)·ξ̇_R: rotate a robot-frame velocity by the heading θ into the world frame."""
    c, s = math.cos(theta), math.sin(theta)
    return c * x_dot_r - s * y_dot_r, s * x_dot_r + c * y_dot_r, theta_dot


def update_odometry(pose, phi_l, phi_r, dt, r, d):
    """One Euler step: pose(k+1) = pose(k) + T(θ_k)·ξ̇_R·Δt, for wheel speeds held over dt [s]."""
    x, y, theta = pose
    x_dot_i, y_dot_i, theta_dot = robot_to_world(theta, *forward_kinematics(phi_l, phi_r, r, d))
    return [x + x_dot_i * dt, y + y_dot_i * dt, wrap(theta + theta_dot * dt)]


def odometry_from_encoders(pose, delta_ticks_l, delta_ticks_r, ticks_per_rev, r, d):
    """Dead reckoning from encoder increments [ticks] since the last reading.

    Each wheel turned by Δφ = 2π·Δticks/ticks_per_rev, so its rim rolled s = r·Δφ. The robot
    moved s = (s_L + s_R)/2 and turned Δθ = (s_R − s_L)/d. We move along the heading halfway
    through the turn (the midpoint rule), which is exact to second order and needs no Δt.
    """
    x, y, theta = pose
    s_l = r * 2.0 * math.pi * delta_ticks_l / ticks_per_rev
    s_r = r * 2.0 * math.pi * delta_ticks_r / ticks_per_rev
    distance = (s_l + s_r) / 2.0
    turn = (s_r - s_l) / d
    mid = theta + turn / 2.0
    return [x + distance * math.cos(mid), y + distance * math.sin(mid), wrap(theta + turn)]
