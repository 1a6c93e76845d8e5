"""Lab 4: a pose at every waypoint, then the next one (no heading given -> face +x)."""
import math


def wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


def pose_errors(pose, goal):
    dx, dy = goal[0] - pose[0], goal[1] - pose[1]
    return math.hypot(dx, dy), wrap(math.atan2(dy, dx) - pose[2]), wrap(goal[2] - pose[2])


class WaypointController:
    def __init__(self, robot, waypoints):
        self.robot = robot
        self.waypoints = []
        for w in waypoints:
            self.waypoints.append([w[0], w[1], w[2] if w[2] is not None else 0.0])
        self.i = 0
        self.there = False

    def step(self, obs):
        r, d, top = self.robot["wheel_radius"], self.robot["axle_length"], self.robot["max_wheel_speed"]
        rho, alpha, eta = pose_errors(obs["pose"], self.waypoints[self.i])
        if rho < 0.004:
            self.there = True
        elif rho > 0.01:
            self.there = False
        if self.there and abs(eta) < 0.03:
            if self.i == len(self.waypoints) - 1:
                return [0.0, 0.0]
            self.i += 1
            self.there = False
            rho, alpha, eta = pose_errors(obs["pose"], self.waypoints[self.i])
        if self.there:
            v, w = 0.0, math.copysign(max(0.3, 2.0 * abs(eta)), eta)
        elif abs(alpha) > 0.6:
            v, w = 0.0, 3.0 * alpha
        else:
            v, w = max(0.01, min(1.5 * rho, 0.1)) * math.cos(alpha), 3.0 * alpha
        left, right = (v - w * d / 2) / r, (v + w * d / 2) / r
        k = max(1.0, abs(left) / top, abs(right) / top)
        return [left / k, right / k]
