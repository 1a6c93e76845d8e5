"""Lab 3 — go to the goal pose. Speed capped at 60 % of the top speed, wheels kept in range."""
import math

K_RHO, K_ALPHA, K_ETA = 1.5, 3.0, 3.0


def wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


def within(value, top):
    """Keep one wheel inside [-top, top]."""
    return max(-top, min(top, value))


class Controller:
    def __init__(self, robot, goal):
        self.r = robot["wheel_radius"]
        self.d = robot["axle_length"]
        self.top = robot["max_wheel_speed"]
        self.v_top = 0.6 * self.r * self.top
        self.goal = goal
        self.parked = False

    def step(self, obs):
        x, y, th = obs["pose"]
        gx, gy, gth = self.goal
        rho = math.hypot(gx - x, gy - y)
        alpha = wrap(math.atan2(gy - y, gx - x) - th)
        eta = wrap(gth - th)
        if self.parked and rho > 0.008:
            self.parked = False
        elif rho < 0.004:
            self.parked = True
        if self.parked:
            if abs(eta) < 0.02:
                return [0.0, 0.0]
            v = 0.0
            w = K_ETA * eta
            if abs(w) < 0.3:
                w = math.copysign(0.3, eta)
        elif abs(alpha) > 0.7:
            v, w = 0.0, K_ALPHA * alpha
        else:
            v = max(min(K_RHO * rho, self.v_top), 0.1 * self.v_top) * math.cos(alpha)
            # alpha far away, eta close in (once the goal is nearly straight ahead)
            blend = rho / 0.08 if rho < 0.08 and abs(alpha) < 0.3 else 1.0
            w = K_ALPHA * alpha * blend + K_ETA * eta * (1.0 - blend)
        left = (v - w * self.d / 2) / self.r
        right = (v + w * self.d / 2) / self.r
        return [within(left, self.top), within(right, self.top)]
