"""Lab 4: a waypoint state machine — your solution.

Fill in WaypointController.step (reuse your lab 3 controller and lab 2 helpers by copying them
into this file). Plain Python only: `math` (and `numpy` if you like); do not import `sandbox`.
Conventions: x right, y up, z out of the table, θ counter-clockwise from +x; metres, seconds, radians.

Copy it:  cp labs/lab4_waypoints/template.py my_lab4.py   (git ignores my_lab*.py)
Try it:   sandbox lab run 4 --solution my_lab4.py --step
Check it: sandbox lab check 4 --solution my_lab4.py
"""

import math


def inverse_kinematics(x_dot, theta_dot, r, d):
    """From lab 2: (x_dot [m/s], theta_dot [rad/s]) → (phi_l, phi_r) [rad/s]."""
    raise NotImplementedError("inverse_kinematics: copy yours from lab 2")


def pose_errors(pose, goal):
    """From lab 2: (rho [m], alpha [rad], eta [rad]), angles wrapped into (−π, π]."""
    raise NotImplementedError("pose_errors: copy yours from lab 2")


class WaypointController:
    """Drives through `waypoints` in order; the last one is the goal pose."""

    def __init__(self, robot, waypoints):
        """robot: {"name", "wheel_radius", "axle_length", "max_wheel_speed", "max_wheel_accel",
                   "encoder_ticks_per_rev", "radius"}
        waypoints: [[x, y, theta_or_None], ...]; intermediate ones have theta None (pass through
        them), the last is the goal pose [x_g, y_g, theta_g]."""
        self.robot = robot
        self.waypoints = waypoints
        self.index = 0  # the waypoint you are driving to

    def step(self, obs):
        """Called every control tick with {"t", "dt", "encoders": [l, r], "pose": [x, y, theta] or
        None, "bumped", "ir": [...], "lidar": [...]}. On a course that withholds the pose, "pose"
        is the start pose at the first tick and None after that: keep your own estimate (lab 1).
        Returns [phi_l, phi_r] [rad/s].
        """
        raise NotImplementedError("WaypointController.step: your code here")
