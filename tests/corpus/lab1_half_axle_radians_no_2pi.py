"""Lab 1: θ̇ over half the axle, θ converted to radians twice, encoder ticks not turned into radians."""
import math


def forward_kinematics(phi_l, phi_r, r, d):
    return r * (phi_l + phi_r) / 2, 0.0, r * (phi_r - phi_l) / (d / 2)


def robot_to_world(theta, x_dot_r, y_dot_r, theta_dot):
    th = math.radians(theta)
    return (math.cos(th) * x_dot_r - math.sin(th) * y_dot_r,
            math.sin(th) * x_dot_r + math.cos(th) * y_dot_r, theta_dot)


def update_odometry(pose, phi_l, phi_r, dt, r, d):
    x, y, theta = pose
    v, w = r * (phi_l + phi_r) / 2, r * (phi_r - phi_l) / d
    return [x + v * math.cos(theta) * dt, y + v * math.sin(theta) * dt, theta + w * dt]


def odometry_from_encoders(pose, delta_ticks_l, delta_ticks_r, ticks_per_rev, r, d):
    x, y, theta = pose
    s_l = r * delta_ticks_l / ticks_per_rev
    s_r = r * delta_ticks_r / ticks_per_rev
    s, dth = (s_l + s_r) / 2, (s_r - s_l) / d
    return [x + s * math.cos(theta + dth / 2), y + s * math.sin(theta + dth / 2), theta + dth]
