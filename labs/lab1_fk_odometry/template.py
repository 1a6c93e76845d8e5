"""Lab 1: forward kinematics and odometry — your solution.

Fill in the four functions below (replace each `raise NotImplementedError`). Plain Python only:
`math` (and `numpy` if you like); do not import `sandbox`. Conventions: x right, y up, z out of
the table, θ counter-clockwise from +x; metres, seconds, radians.

Copy it:  cp labs/lab1_fk_odometry/template.py my_lab1.py   (git ignores my_lab*.py)
Try it:   sandbox lab run 1 --solution my_lab1.py --step
Check it: sandbox lab check 1 --solution my_lab1.py
"""

import math


def forward_kinematics(phi_l, phi_r, r, d):
    """Wheel speeds → the robot's velocity in its own frame.

    phi_l, phi_r: left and right wheel speeds [rad/s]
    r: wheel radius [m];  d: axle length, wheel to wheel [m]
    Returns (x_dot_r [m/s], y_dot_r [m/s], theta_dot [rad/s]).
    """
    raise NotImplementedError("forward_kinematics: your code here")


def robot_to_world(theta, x_dot_r, y_dot_r, theta_dot):
    """A velocity in the robot frame → the same velocity in the world frame, ξ̇_I = T(θ)·ξ̇_R.

    theta: the robot's heading [rad]
    Returns (x_dot_i [m/s], y_dot_i [m/s], theta_dot [rad/s]).
    """
    raise NotImplementedError("robot_to_world: your code here")


def update_odometry(pose, phi_l, phi_r, dt, r, d):
    """One Euler step: the pose after driving with these wheel speeds for dt seconds.

    pose: [x, y, theta] (m, m, rad) at the start of the step
    phi_l, phi_r: wheel speeds [rad/s];  dt: the step [s];  r, d as above
    Returns the new pose [x, y, theta].
    """
    raise NotImplementedError("update_odometry: your code here")


def odometry_from_encoders(pose, delta_ticks_l, delta_ticks_r, ticks_per_rev, r, d):
    """Dead reckoning: the pose after the wheels turned by these encoder increments.

    pose: [x, y, theta] before;  delta_ticks_l, delta_ticks_r: encoder ticks since the last reading
    ticks_per_rev: encoder ticks per wheel revolution;  r, d as above
    Returns the new pose [x, y, theta].
    """
    raise NotImplementedError("odometry_from_encoders: your code here")
