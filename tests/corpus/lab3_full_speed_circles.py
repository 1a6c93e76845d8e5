"""Lab 3 — full speed ahead, steer with alpha and eta."""
import math


def pose_errors(pose, goal):
    x, y, t = pose
    dx, dy = goal[0] - x, goal[1] - y
    a = math.atan2(dy, dx) - t
    e = goal[2] - t
    return math.hypot(dx, dy), math.atan2(math.sin(a), math.cos(a)), math.atan2(math.sin(e), math.cos(e))


def inverse_kinematics(x_dot, theta_dot, r, d):
    return (x_dot - theta_dot * d / 2) / r, (x_dot + theta_dot * d / 2) / r


class Controller:
    def __init__(self, robot, goal):
        self.robot = robot
        self.goal = goal
        self.v = 0.9 * robot["wheel_radius"] * robot["max_wheel_speed"]

    def step(self, obs):
        rho, alpha, eta = pose_errors(obs["pose"], self.goal)
        if rho < 0.008:
            return [0.0, 0.0]
        x_dot = self.v
        theta_dot = 0.8 * alpha + 0.3 * eta
        l, r = inverse_kinematics(x_dot, theta_dot, self.robot["wheel_radius"], self.robot["axle_length"])
        lim = self.robot["max_wheel_speed"]
        k = max(1.0, abs(l) / lim, abs(r) / lim)
        return [l / k, r / k]
