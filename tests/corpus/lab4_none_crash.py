"""Lab 4 — waypoint controller (uses the full pose error for every waypoint)."""
import math


def wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


def pose_errors(pose, goal):
    dx, dy = goal[0] - pose[0], goal[1] - pose[1]
    return math.hypot(dx, dy), wrap(math.atan2(dy, dx) - pose[2]), wrap(goal[2] - pose[2])


class WaypointController:
    def __init__(self, robot, waypoints):
        self.robot = robot
        self.waypoints = waypoints
        self.index = 0

    def step(self, obs):
        r, d = self.robot["wheel_radius"], self.robot["axle_length"]
        rho, alpha, eta = pose_errors(obs["pose"], self.waypoints[self.index])
        if rho < 0.01 and self.index < len(self.waypoints) - 1:
            self.index += 1
            rho, alpha, eta = pose_errors(obs["pose"], self.waypoints[self.index])
        v = min(1.0 * rho, 0.08) * math.cos(alpha)
        w = 3.0 * alpha + (1.0 * eta if rho < 0.05 else 0.0)
        return [(v - w * d / 2) / r, (v + w * d / 2) / r]
