"""Lab 1 without odometry_from_encoders."""
import math


def forward_kinematics(phi_l, phi_r, r, d):
    return r * (phi_l + phi_r) / 2.0, 0.0, r * (phi_r - phi_l) / d


def robot_to_world(theta, x_dot_r, y_dot_r, theta_dot):
    c, s = math.cos(theta), math.sin(theta)
    return c * x_dot_r - s * y_dot_r, s * x_dot_r + c * y_dot_r, theta_dot


def update_odometry(pose, phi_l, phi_r, dt, r, d):
    x, y, theta = pose
    vx, vy, w = robot_to_world(theta, *forward_kinematics(phi_l, phi_r, r, d))
    return [x + vx * dt, y + vy * dt, theta + w * dt]
