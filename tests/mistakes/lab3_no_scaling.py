"""Lab 3 that ignores the wheel limit (problem 1): ẋ = p1·ρ uncapped, no scaling."""
import math


def wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


class Controller:
    def __init__(self, robot, goal):
        self.r, self.d = robot["wheel_radius"], robot["axle_length"]
        self.goal = goal

    def step(self, obs):
        (x, y, theta), (xg, yg, thg) = obs["pose"], self.goal
        rho = math.hypot(xg - x, yg - y)
        alpha, eta = wrap(math.atan2(yg - y, xg - x) - theta), wrap(thg - theta)
        if rho < 0.004:
            x_dot, theta_dot = 0.0, 3.0 * eta
        elif abs(alpha) > 0.6:
            x_dot, theta_dot = 0.0, 8.0 * alpha
        else:
            x_dot = 1.5 * rho * math.cos(alpha)
            weight = min(1.0, rho / 0.08)
            theta_dot = 3.0 * alpha * weight + 3.0 * eta * (1 - weight)
        return [(x_dot - theta_dot * self.d / 2) / self.r, (x_dot + theta_dot * self.d / 2) / self.r]
