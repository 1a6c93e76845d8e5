"""Lab 4. The goal is the last waypoint; drive there with the lab 3 controller."""
import math


def wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


class WaypointController:
    def __init__(self, robot, waypoints):
        self.robot = robot
        self.goal = waypoints[-1]

    def step(self, obs):
        r, d, top = self.robot["wheel_radius"], self.robot["axle_length"], self.robot["max_wheel_speed"]
        x, y, th = obs["pose"]
        rho = math.hypot(self.goal[0] - x, self.goal[1] - y)
        alpha = wrap(math.atan2(self.goal[1] - y, self.goal[0] - x) - th)
        eta = wrap(self.goal[2] - th)
        if rho < 0.004:
            if abs(eta) < 0.02:
                return [0.0, 0.0]
            v, w = 0.0, math.copysign(max(0.3, 3.0 * abs(eta)), eta)
        elif abs(alpha) > 0.6:
            v, w = 0.0, 3.0 * alpha
        else:
            v, w = max(0.01, min(1.5 * rho, 0.1)) * math.cos(alpha), 3.0 * alpha
        left, right = (v - w * d / 2) / r, (v + w * d / 2) / r
        k = max(1.0, abs(left) / top, abs(right) / top)
        return [left / k, right / k]
