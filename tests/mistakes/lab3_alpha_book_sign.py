"""Lab 3 with the book's bearing, α = θ_r − atan2(y_r − y_g, x_r − x_g) (z axis into the table)."""
import math


def wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


def pose_errors(pose, goal):
    (x, y, theta), (xg, yg, thg) = pose, goal
    return math.hypot(xg - x, yg - y), wrap(theta - math.atan2(y - yg, x - xg)), wrap(thg - theta)


class Controller:
    def __init__(self, robot, goal):
        self.r, self.d, self.limit = robot["wheel_radius"], robot["axle_length"], robot["max_wheel_speed"]
        self.goal = goal

    def step(self, obs):
        rho, alpha, eta = pose_errors(obs["pose"], self.goal)
        v_max = self.r * self.limit
        if rho < 0.004:
            x_dot, theta_dot = 0.0, 3.0 * eta
        elif abs(alpha) > 0.6:
            x_dot, theta_dot = 0.0, 3.0 * alpha
        else:
            x_dot, theta_dot = max(min(1.5 * rho, 0.8 * v_max), 0.08 * v_max) * math.cos(alpha), 3.0 * alpha
        left = (x_dot - theta_dot * self.d / 2) / self.r
        right = (x_dot + theta_dot * self.d / 2) / self.r
        scale = max(1.0, abs(left) / self.limit, abs(right) / self.limit)
        return [left / scale, right / scale]
