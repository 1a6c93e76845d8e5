"""Lab 2: inverse kinematics, the error terms and three commands — your solution.

Fill in the three functions below (replace each `raise NotImplementedError`). Plain Python only:
`math` (and `numpy` if you like); do not import `sandbox`. Conventions: x right, y up, z out of
the table, θ counter-clockwise from +x; metres, seconds, radians.

Copy it:  cp labs/lab2_ik_three_command/template.py my_lab2.py   (git ignores my_lab*.py)
Try it:   sandbox lab run 2 --solution my_lab2.py --step
Check it: sandbox lab check 2 --solution my_lab2.py
"""

import math


def inverse_kinematics(x_dot, theta_dot, r, d):
    """The wheel speeds that make the robot drive at x_dot [m/s] while turning at theta_dot [rad/s].

    r: wheel radius [m];  d: axle length, wheel to wheel [m]
    Returns (phi_l, phi_r) [rad/s].
    """
    raise NotImplementedError("inverse_kinematics: your code here")


def pose_errors(pose, goal):
    """The error terms from the robot's pose to the goal pose.

    pose, goal: [x, y, theta] (m, m, rad)
    Returns (rho [m], alpha [rad], eta [rad]), with alpha and eta wrapped into (−π, π].
    Careful: our z axis points OUT of the table (the book's points into it).
    """
    raise NotImplementedError("pose_errors: your code here")


def three_commands(pose, goal, robot):
    """Three open-loop commands that take the robot from pose to goal: turn, drive, turn.

    robot: {"name", "wheel_radius", "axle_length", "max_wheel_speed", "max_wheel_accel",
            "encoder_ticks_per_rev", "radius"}
    Returns [[phi_l, phi_r, duration], [phi_l, phi_r, duration], [phi_l, phi_r, duration]]
    (rad/s, rad/s, s); every wheel speed within ±robot["max_wheel_speed"].
    """
    raise NotImplementedError("three_commands: your code here")
