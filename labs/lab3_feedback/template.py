"""Lab 3: a feedback controller to a pose — your solution.

Fill in Controller.step (and the two helpers, copied from your lab 2). Plain Python only:
`math` (and `numpy` if you like); do not import `sandbox`. Conventions: x right, y up, z out of
the table, θ counter-clockwise from +x; metres, seconds, radians.

Copy it:  cp labs/lab3_feedback/template.py my_lab3.py   (git ignores my_lab*.py)
Try it:   sandbox lab run 3 --solution my_lab3.py --step
Check it: sandbox lab check 3 --solution my_lab3.py
"""

import math


def inverse_kinematics(x_dot, theta_dot, r, d):
    """From lab 2: (x_dot [m/s], theta_dot [rad/s]) → (phi_l, phi_r) [rad/s]."""
    raise NotImplementedError("inverse_kinematics: copy yours from lab 2")


def pose_errors(pose, goal):
    """From lab 2: (rho [m], alpha [rad], eta [rad]), angles wrapped into (−π, π]."""
    raise NotImplementedError("pose_errors: copy yours from lab 2")


class Controller:
    """Drives the robot to `goal`, one control tick at a time."""

    def __init__(self, robot, goal):
        """robot: {"name", "wheel_radius", "axle_length", "max_wheel_speed", "max_wheel_accel",
                   "encoder_ticks_per_rev", "radius"};  goal: [x, y, theta] (m, m, rad)."""
        self.robot = robot
        self.goal = goal

    def step(self, obs):
        """Called every control tick (obs["dt"] seconds apart) with the observation:
        {"t", "dt", "encoders": [l, r], "pose": [x, y, theta], "bumped", "ir": [...], "lidar": [...]}.
        Returns [phi_l, phi_r]: the wheel speeds [rad/s] to apply until the next tick.
        """
        raise NotImplementedError("Controller.step: your code here")
