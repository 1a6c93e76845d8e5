"""Lab 1 where update_odometry divides by zero (line 17)."""
import math


def forward_kinematics(phi_l, phi_r, r, d):
    return r * (phi_l + phi_r) / 2.0, 0.0, r * (phi_r - phi_l) / d


def robot_to_world(theta, x_dot_r, y_dot_r, theta_dot):
    c, s = math.cos(theta), math.sin(theta)
    return c * x_dot_r - s * y_dot_r, s * x_dot_r + c * y_dot_r, theta_dot


def update_odometry(pose, phi_l, phi_r, dt, r, d):
    x, y, theta = pose
    vx, vy, w = robot_to_world(theta, *forward_kinematics(phi_l, phi_r, r, d))
    steps = 1.0 / (dt - dt)
    return [x + vx * dt, y + vy * dt, theta + w * dt + steps]


def odometry_from_encoders(pose, delta_ticks_l, delta_ticks_r, ticks_per_rev, r, d):
    x, y, theta = pose
    s_l = r * 2 * math.pi * delta_ticks_l / ticks_per_rev
    s_r = r * 2 * math.pi * delta_ticks_r / ticks_per_rev
    return [x + (s_l + s_r) / 2 * math.cos(theta), y + (s_l + s_r) / 2 * math.sin(theta), theta + (s_r - s_l) / d]
