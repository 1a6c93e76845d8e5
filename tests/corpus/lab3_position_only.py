"""Lab 3 — drives to the goal point; the heading I will do later."""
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
        gx, gy, _ = self.goal
        rho = math.hypot(gx - x, gy - y)
        alpha = wrap(math.atan2(gy - y, gx - x) - th)
        if rho < 0.004:
            return [0.0, 0.0]
        if abs(alpha) > 0.6:
            x_dot, theta_dot = 0.0, 3.0 * alpha
        else:
            x_dot = max(0.01, min(1.5 * rho, 0.1)) * math.cos(alpha)
            theta_dot = 3.0 * alpha
        left = (x_dot - theta_dot * self.d / 2) / self.r
        right = (x_dot + theta_dot * self.d / 2) / self.r
        s = max(1.0, abs(left) / self.limit, abs(right) / self.limit)
        return [left / s, right / s]
