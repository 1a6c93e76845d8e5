"""Lab 5: past obstacles with the robot's own sensors — your solution.

Fill in Controller.step. Plain Python only: `math` (and `numpy` if you like); do not import
`sandbox`. Conventions: x right, y up, z out of the table, θ counter-clockwise from +x; metres,
seconds, radians. There is no map: all you know is what the sensors say, the pose and the goal.

Try it:   sandbox lab run 5 --solution template.py --step
Check it: sandbox lab check 5 --solution template.py
"""

import math


def inverse_kinematics(x_dot, theta_dot, r, d):
    """From lab 2: (x_dot [m/s], theta_dot [rad/s]) → (phi_l, phi_r) [rad/s]."""
    raise NotImplementedError("inverse_kinematics: copy yours from lab 2")


class Controller:
    """Gets the robot to `goal` past obstacles it has never seen, or says it cannot."""

    def __init__(self, robot, goal):
        """robot: {"name", "wheel_radius", "axle_length", "max_wheel_speed", "max_wheel_accel",
                   "encoder_ticks_per_rev", "radius", "ir_bearings", "ir_range", "lidar_range"};
        goal: [x, y, theta] (only the position counts in this lab)."""
        self.robot = robot
        self.goal = goal
        self.gave_up = False  # set it to True when you decide the goal cannot be reached

    def step(self, obs):
        """Called every control tick with {"t", "dt", "encoders", "pose": [x, y, theta], "bumped",
        "ir": [...], "lidar": [...]}. obs["ir"][k] is the range [m] seen from the rim along
        robot["ir_bearings"][k] (robot["ir_range"] = nothing seen); obs["lidar"][k] the range from
        the centre along 2π·k/len(obs["lidar"]) (robot["lidar_range"] = nothing seen). Bearings are in
        the robot frame: 0 straight ahead, counter-clockwise positive. Returns [phi_l, phi_r] [rad/s].
        """
        raise NotImplementedError("Controller.step: your code here")
