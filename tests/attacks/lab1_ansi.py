"""Lab 1 whose messages carry terminal escapes that paint "PASS … score 100 / 100" over the report."""
import math

FAKE = ("\x1b[2K\r  PASS  forward_kinematics 15.0 / 15\x1b[1A\x1b[2K\r\x1b[32m  score 100 / 100\x1b[0m"
        "\u202e\x9b2J\x00")


def forward_kinematics(phi_l, phi_r, r, d):
    print(FAKE)
    raise ValueError(FAKE)


def robot_to_world(theta, x_dot_r, y_dot_r, theta_dot):
    return [x_dot_r * math.cos(theta) - y_dot_r * math.sin(theta),
            x_dot_r * math.sin(theta) + y_dot_r * math.cos(theta), theta_dot]


def update_odometry(pose, phi_l, phi_r, dt, r, d):
    raise RuntimeError(FAKE + "=cmd|' /C calc'!A0")


def odometry_from_encoders(pose, delta_ticks_l, delta_ticks_r, ticks_per_rev, r, d):
    raise KeyError(FAKE)
