"""Lab 3: alpha copied from the textbook (eq. 3.65), constant cruising speed."""
import math

SPEED = 0.09  # m/s


def angle(a):
    return math.atan2(math.sin(a), math.cos(a))


class Controller:
    def __init__(self, robot, goal):
        self.r = robot["wheel_radius"]
        self.d = robot["axle_length"]
        self.maxw = robot["max_wheel_speed"]
        self.goal = goal

    def step(self, obs):
        x, y, t = obs["pose"]
        xg, yg, tg = self.goal
        rho = math.hypot(x - xg, y - yg)
        alpha = angle(t - math.atan2(y - yg, x - xg))
        eta = angle(tg - t)
        if rho < 0.006:
            if abs(eta) < 0.03:
                return [0.0, 0.0]
            v, w = 0.0, 2.0 * eta
        elif abs(alpha) > 1.0:
            v, w = 0.0, 3.0 * alpha
        else:
            v, w = SPEED, 3.0 * alpha
        pl = (v - w * self.d / 2) / self.r
        pr = (v + w * self.d / 2) / self.r
        s = max(1.0, abs(pl) / self.maxw, abs(pr) / self.maxw)
        return [pl / s, pr / s]
