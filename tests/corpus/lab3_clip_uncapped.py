"""Lab 3: the notes' law as written, x_dot = p1*rho, theta_dot = p2*alpha + p3*eta."""
import math

p1, p2, p3 = 1.5, 4.0, 1.0


def wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


class Controller:
    def __init__(self, robot, goal):
        self.r = robot["wheel_radius"]
        self.d = robot["axle_length"]
        self.max = robot["max_wheel_speed"]
        self.goal = goal

    def step(self, obs):
        x, y, th = obs["pose"]
        gx, gy, gth = self.goal
        rho = math.hypot(gx - x, gy - y)
        alpha = wrap(math.atan2(gy - y, gx - x) - th)
        eta = wrap(gth - th)
        if rho < 0.004:
            if abs(eta) < 0.02:
                return [0.0, 0.0]
            x_dot, theta_dot = 0.0, 3.0 * eta
        else:
            x_dot = p1 * rho * math.cos(alpha)
            theta_dot = p2 * alpha + p3 * eta * (0.0 if rho > 0.1 else 1.0)
        left = (x_dot - theta_dot * self.d / 2) / self.r
        right = (x_dot + theta_dot * self.d / 2) / self.r
        if left > self.max:
            left = self.max
        if left < -self.max:
            left = -self.max
        if right > self.max:
            right = self.max
        if right < -self.max:
            right = -self.max
        return [left, right]
