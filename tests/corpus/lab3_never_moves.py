"""Lab 3 — work in progress: the errors are computed, the wheels are not hooked up yet."""
import math


def pose_errors(pose, goal):
    dx, dy = goal[0] - pose[0], goal[1] - pose[1]
    return math.hypot(dx, dy), math.atan2(dy, dx) - pose[2], goal[2] - pose[2]


class Controller:
    def __init__(self, robot, goal):
        self.robot = robot
        self.goal = goal
        self.phi_l = self.phi_r = 0.0

    def step(self, obs):
        rho, alpha, eta = pose_errors(obs["pose"], self.goal)
        x_dot = 1.5 * rho
        theta_dot = 3.0 * alpha + 1.0 * eta
        # TODO inverse kinematics -> self.phi_l, self.phi_r
        return [self.phi_l, self.phi_r]
