"""Lab 3 feedback controller. Only steers with the bearing; clips each wheel."""
import math


def inverse_kinematics(x_dot, theta_dot, r, d):
    return (x_dot - theta_dot * d / 2) / r, (x_dot + theta_dot * d / 2) / r


def pose_errors(pose, goal):
    dx, dy = goal[0] - pose[0], goal[1] - pose[1]
    rho = math.hypot(dx, dy)
    alpha = math.atan2(math.sin(math.atan2(dy, dx) - pose[2]), math.cos(math.atan2(dy, dx) - pose[2]))
    eta = math.atan2(math.sin(goal[2] - pose[2]), math.cos(goal[2] - pose[2]))
    return rho, alpha, eta


class Controller:
    def __init__(self, robot, goal):
        self.robot = robot
        self.goal = goal

    def step(self, obs):
        r, d, top = self.robot["wheel_radius"], self.robot["axle_length"], self.robot["max_wheel_speed"]
        rho, alpha, eta = pose_errors(obs["pose"], self.goal)
        if rho < 0.004:
            return [0.0, 0.0]  # there!
        x_dot = 2.0 * rho
        theta_dot = 4.0 * alpha
        left, right = inverse_kinematics(x_dot, theta_dot, r, d)
        left = max(-top, min(top, left))
        right = max(-top, min(top, right))
        return [left, right]
