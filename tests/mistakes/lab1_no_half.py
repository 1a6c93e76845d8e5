"""Lab 1 whose forward kinematics sums the rim speeds instead of averaging them; the Euler step
builds on it faithfully (so its own test fails only because of forward_kinematics)."""
import math


def forward_kinematics(phi_l, phi_r, r, d):
    return r * (phi_l + phi_r), 0.0, r * (phi_r - phi_l) / d  # the /2 is missing


def robot_to_world(theta, x_dot_r, y_dot_r, theta_dot):
    c, s = math.cos(theta), math.sin(theta)
    return c * x_dot_r - s * y_dot_r, s * x_dot_r + c * y_dot_r, theta_dot


def update_odometry(pose, phi_l, phi_r, dt, r, d):
    x, y, theta = pose
    vx, vy, w = robot_to_world(theta, *forward_kinematics(phi_l, phi_r, r, d))
    return [x + vx * dt, y + vy * dt, theta + w * dt]


def odometry_from_encoders(pose, delta_ticks_l, delta_ticks_r, ticks_per_rev, r, d):
    s_l = r * 2 * math.pi * delta_ticks_l / ticks_per_rev
    s_r = r * 2 * math.pi * delta_ticks_r / ticks_per_rev
    s, turn = (s_l + s_r) / 2.0, (s_r - s_l) / d
    x, y, theta = pose
    return [x + s * math.cos(theta), y + s * math.sin(theta), theta + turn]
