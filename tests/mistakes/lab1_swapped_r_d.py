"""Lab 1 with the wheel radius and the axle length swapped in forward kinematics."""
import math


def forward_kinematics(phi_l, phi_r, r, d):
    return d * (phi_l + phi_r) / 2.0, 0.0, d * (phi_r - phi_l) / r  # r and d swapped


def robot_to_world(theta, x_dot_r, y_dot_r, theta_dot):
    c, s = math.cos(theta), math.sin(theta)
    return c * x_dot_r - s * y_dot_r, s * x_dot_r + c * y_dot_r, theta_dot


def update_odometry(pose, phi_l, phi_r, dt, r, d):
    x, y, theta = pose
    vx, vy, w = robot_to_world(theta, *forward_kinematics(phi_l, phi_r, r, d))
    return [x + vx * dt, y + vy * dt, theta + w * dt]


def odometry_from_encoders(pose, delta_ticks_l, delta_ticks_r, ticks_per_rev, r, d):
    phi_l = 2 * math.pi * delta_ticks_l / ticks_per_rev
    phi_r = 2 * math.pi * delta_ticks_r / ticks_per_rev
    return update_odometry(pose, phi_l, phi_r, 1.0, r, d)
