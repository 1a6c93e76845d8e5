"""Lab 3 controller. IK helper from lab 2 (the axle term), constant approach speed."""
import math


def inverse_kinematics(x_dot, theta_dot, r, d):
    return (x_dot - theta_dot * d) / r, (x_dot + theta_dot * d) / r


def pose_errors(pose, goal):
    dx, dy = goal[0] - pose[0], goal[1] - pose[1]
    a = math.atan2(dy, dx) - pose[2]
    e = goal[2] - pose[2]
    return math.hypot(dx, dy), math.atan2(math.sin(a), math.cos(a)), math.atan2(math.sin(e), math.cos(e))


class Controller:
    def __init__(self, robot, goal):
        self.rb = robot
        self.goal = goal
        self.phase = "go"

    def step(self, obs):
        r, d, lim = self.rb["wheel_radius"], self.rb["axle_length"], self.rb["max_wheel_speed"]
        rho, alpha, eta = pose_errors(obs["pose"], self.goal)
        if self.phase == "go" and rho < 0.005:
            self.phase = "turn"
        if self.phase == "turn":
            if abs(eta) < 0.02:
                return [0.0, 0.0]
            v, w = 0.0, 1.5 * eta
        elif abs(alpha) > 0.8:
            v, w = 0.0, 2.0 * alpha
        else:
            v, w = 0.95 * r * lim, 2.0 * alpha
        left, right = inverse_kinematics(v, w, r, d)
        big = max(abs(left), abs(right))
        if big > lim:
            left, right = left / big * lim, right / big * lim
        return [left, right]
