"""Lab 5 that drives at the goal and gives up at the first obstacle it sees, without going round it."""
import math


class Controller:
    def __init__(self, robot, goal):
        self.robot, self.goal = robot, goal
        self.gave_up = False

    def step(self, obs):
        r, d, top = self.robot["wheel_radius"], self.robot["axle_length"], self.robot["max_wheel_speed"]
        x, y, theta = obs["pose"]
        near = [v for v in obs["ir"] if v < 0.5 * self.robot["ir_range"]] if obs["ir"] else \
            [v for v in obs["lidar"] if v < 2.5 * self.robot["radius"]]
        if self.gave_up or near or obs["bumped"]:
            self.gave_up = True
            return [0.0, 0.0]
        alpha = math.atan2(self.goal[1] - y, self.goal[0] - x) - theta
        alpha = math.atan2(math.sin(alpha), math.cos(alpha))
        x_dot, theta_dot = 0.3 * r * top * max(0.0, math.cos(alpha)), 2.0 * alpha
        left, right = (x_dot - theta_dot * d / 2) / r, (x_dot + theta_dot * d / 2) / r
        scale = max(1.0, abs(left) / top, abs(right) / top)
        return [left / scale, right / scale]
