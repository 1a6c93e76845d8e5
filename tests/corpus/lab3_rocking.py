"""Lab 3: turn-first when the goal is off to the side, otherwise steer to the goal heading."""
import math


def wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


class Controller:
    def __init__(self, robot, goal):
        self.r = robot["wheel_radius"]
        self.d = robot["axle_length"]
        self.limit = robot["max_wheel_speed"]
        self.goal = goal

    def step(self, obs):
        x, y, th = obs["pose"]
        rho = math.hypot(self.goal[0] - x, self.goal[1] - y)
        alpha = wrap(math.atan2(self.goal[1] - y, self.goal[0] - x) - th)
        eta = wrap(self.goal[2] - th)
        if rho < 0.004 and abs(eta) < 0.02:
            return [0.0, 0.0]
        if abs(alpha) > 0.4 and rho > 0.004:
            x_dot, theta_dot = 0.0, 3.0 * alpha  # face the goal first
        else:
            x_dot = min(1.5 * rho, 0.1)
            theta_dot = 1.0 * alpha + 4.0 * eta  # and the heading on the way
        left = (x_dot - theta_dot * self.d / 2) / self.r
        right = (x_dot + theta_dot * self.d / 2) / self.r
        m = max(abs(left), abs(right))
        if m > self.limit:
            left, right = left * self.limit / m, right * self.limit / m
        return [left, right]
