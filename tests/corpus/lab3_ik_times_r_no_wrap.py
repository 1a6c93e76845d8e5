"""Lab 3 go-to-goal. IK from my notes; angles straight from atan2."""
import math


def inverse_kinematics(x_dot, theta_dot, r, d):
    phi_l = (x_dot - theta_dot * d / 2) * r
    phi_r = (x_dot + theta_dot * d / 2) * r
    return phi_l, phi_r


def pose_errors(pose, goal):
    rho = math.hypot(goal[0] - pose[0], goal[1] - pose[1])
    alpha = math.atan2(goal[1] - pose[1], goal[0] - pose[0]) - pose[2]
    eta = goal[2] - pose[2]
    return rho, alpha, eta


class Controller:
    def __init__(self, robot, goal):
        self.robot = robot
        self.goal = goal

    def step(self, obs):
        rho, alpha, eta = pose_errors(obs["pose"], self.goal)
        if rho < 0.005 and abs(eta) < 0.02:
            return [0, 0]
        if rho < 0.005:
            x_dot, theta_dot = 0, 2 * eta
        else:
            x_dot = 1.2 * rho * math.cos(alpha)
            theta_dot = 3 * alpha
        return list(inverse_kinematics(x_dot, theta_dot, self.robot["wheel_radius"], self.robot["axle_length"]))
