"""Lab 1 whose forward_kinematics returns a list of 120 000 numbers (the rest is correct)."""
import math


def forward_kinematics(phi_l, phi_r, r, d):
    return [float(i) for i in range(120_000)]


def robot_to_world(theta, x_dot_r, y_dot_r, theta_dot):
    c, s = math.cos(theta), math.sin(theta)
    return c * x_dot_r - s * y_dot_r, s * x_dot_r + c * y_dot_r, theta_dot


def update_odometry(pose, phi_l, phi_r, dt, r, d):
    x, y, theta = pose
    v, w = r * (phi_l + phi_r) / 2.0, r * (phi_r - phi_l) / d
    return [x + v * math.cos(theta) * dt, y + v * math.sin(theta) * dt, theta + w * dt]


def odometry_from_encoders(pose, delta_ticks_l, delta_ticks_r, ticks_per_rev, r, d):
    x, y, theta = pose
    s_l = r * 2 * math.pi * delta_ticks_l / ticks_per_rev
    s_r = r * 2 * math.pi * delta_ticks_r / ticks_per_rev
    s, turn = (s_l + s_r) / 2, (s_r - s_l) / d
    return [x + s * math.cos(theta), y + s * math.sin(theta), theta + turn]
