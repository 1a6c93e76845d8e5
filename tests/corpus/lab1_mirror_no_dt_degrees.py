"""Lab 1, a whole file: wheels read the wrong way round, T(θ) transposed, Δt left out, ticks in degrees."""
import math


def forward_kinematics(phi_l, phi_r, r, d):
    x_dot = r * phi_l / 2 + r * phi_r / 2
    theta_dot = (phi_l * r - phi_r * r) / d
    return x_dot, 0.0, theta_dot


def robot_to_world(theta, x_dot_r, y_dot_r, theta_dot):
    # T(theta) from the slides
    x_dot_i = math.cos(theta) * x_dot_r + math.sin(theta) * y_dot_r
    y_dot_i = -math.sin(theta) * x_dot_r + math.cos(theta) * y_dot_r
    return x_dot_i, y_dot_i, theta_dot


def update_odometry(pose, phi_l, phi_r, dt, r, d):
    x, y, theta = pose
    v = r * (phi_l + phi_r) / 2
    w = r * (phi_r - phi_l) / d
    return [x + v * math.cos(theta), y + v * math.sin(theta), theta + w]


def odometry_from_encoders(pose, delta_ticks_l, delta_ticks_r, ticks_per_rev, r, d):
    x, y, theta = pose
    s_l = r * 360.0 * delta_ticks_l / ticks_per_rev
    s_r = r * 360.0 * delta_ticks_r / ticks_per_rev
    s, dth = (s_l + s_r) / 2, (s_r - s_l) / d
    return [x + s * math.cos(theta), y + s * math.sin(theta), theta + dth]
