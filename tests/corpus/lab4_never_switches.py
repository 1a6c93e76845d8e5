"""Lab 4 — waypoints. Go to the current waypoint with my lab 3 controller."""
import math


def wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


class WaypointController:
    def __init__(self, robot, waypoints):
        self.r, self.d = robot["wheel_radius"], robot["axle_length"]
        self.top = robot["max_wheel_speed"]
        self.waypoints = waypoints
        self.index = 0

    def step(self, obs):
        x, y, th = obs["pose"]
        gx, gy, gth = self.waypoints[self.index]
        rho = math.hypot(gx - x, gy - y)
        alpha = wrap(math.atan2(gy - y, gx - x) - th)
        if rho < 0.008:
            return [0.0, 0.0]  # arrived
        if rho < 0.008 and self.index < len(self.waypoints) - 1:
            self.index += 1
        if abs(alpha) > 0.5:
            v, w = 0.0, 3.0 * alpha
        else:
            v, w = max(0.01, min(1.0 * rho, 0.09)) * math.cos(alpha), 3.0 * alpha
        left = (v - w * self.d / 2) / self.r
        right = (v + w * self.d / 2) / self.r
        k = max(1.0, abs(left) / self.top, abs(right) / self.top)
        return [left / k, right / k]
