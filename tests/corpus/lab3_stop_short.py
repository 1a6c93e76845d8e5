"""Lab 3. Turn, drive, turn. Stops when "close enough"."""
import math

CLOSE = 0.03  # m


def wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


class Controller:
    def __init__(self, robot, goal):
        self.r, self.d = robot["wheel_radius"], robot["axle_length"]
        self.top = robot["max_wheel_speed"]
        self.goal = goal
        self.arrived = False

    def wheels(self, v, w):
        l = (v - w * self.d / 2) / self.r
        r = (v + w * self.d / 2) / self.r
        k = max(1.0, abs(l) / self.top, abs(r) / self.top)
        return [l / k, r / k]

    def step(self, obs):
        x, y, th = obs["pose"]
        gx, gy, gth = self.goal
        rho = math.hypot(gx - x, gy - y)
        alpha = wrap(math.atan2(gy - y, gx - x) - th)
        eta = wrap(gth - th)
        if rho < CLOSE:
            self.arrived = True
        if self.arrived:
            if abs(eta) < 0.02:
                return [0.0, 0.0]
            return self.wheels(0.0, max(0.3, 2.0 * abs(eta)) * (1 if eta > 0 else -1))
        if abs(alpha) > 0.5:
            return self.wheels(0.0, 3.0 * alpha)
        return self.wheels(min(1.5 * rho, 0.1) * math.cos(alpha), 3.0 * alpha)
