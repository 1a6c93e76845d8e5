"""Lab 4: follow the planner's waypoints, then park on the goal pose with my lab 3 controller."""
import math

PASS_AT = 0.02  # m: a pass-through waypoint counts as reached this close


def wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


class WaypointController:
    def __init__(self, robot, waypoints):
        self.r = robot["wheel_radius"]
        self.d = robot["axle_length"]
        self.top = robot["max_wheel_speed"]
        self.v_top = 0.7 * self.r * self.top
        self.waypoints = waypoints
        self.ticks_per_rev = robot["encoder_ticks_per_rev"]
        self.current = 0
        self.parked = False
        self.pose = None
        self.last_ticks = None

    def where(self, obs):
        """The true pose when given, otherwise dead reckoning from the encoders."""
        if obs["pose"] is not None:
            self.pose = list(obs["pose"])
        else:
            step_l, step_r = (2 * math.pi * self.r * (now - before) / self.ticks_per_rev
                              for now, before in zip(obs["encoders"], self.last_ticks))
            x, y, th = self.pose
            ds, dth = (step_l + step_r) / 2, (step_r - step_l) / self.d
            self.pose = [x + ds * math.cos(th + dth / 2), y + ds * math.sin(th + dth / 2), wrap(th + dth)]
        self.last_ticks = list(obs["encoders"])
        return self.pose

    def wheels(self, v, w):
        left = (v - w * self.d / 2) / self.r
        right = (v + w * self.d / 2) / self.r
        k = max(1.0, abs(left) / self.top, abs(right) / self.top)
        return [left / k, right / k]

    def errors(self, pose, target):
        dx, dy = target[0] - pose[0], target[1] - pose[1]
        eta = 0.0 if target[2] is None else wrap(target[2] - pose[2])
        return math.hypot(dx, dy), wrap(math.atan2(dy, dx) - pose[2]), eta

    def park(self, pose, goal):
        rho, alpha, eta = self.errors(pose, goal)
        if rho < 0.004:
            self.parked = True
        elif rho > 0.008:
            self.parked = False
        if self.parked:
            if abs(eta) < 0.02:
                return [0.0, 0.0]
            return self.wheels(0.0, math.copysign(max(3.0 * abs(eta), 0.3), eta))
        if abs(alpha) > 0.6:
            return self.wheels(0.0, 3.0 * alpha)
        k = rho / 0.1 if rho < 0.1 and abs(alpha) < 0.3 else 1.0
        v = max(min(1.5 * rho, self.v_top), 0.08 * self.v_top) * math.cos(alpha)
        return self.wheels(v, 3.0 * alpha * k + 3.0 * eta * (1 - k))

    def step(self, obs):
        pose = self.where(obs)
        last = len(self.waypoints) - 1
        index = self.current
        if index < last and self.errors(pose, self.waypoints[index])[0] < PASS_AT:
            index = index + 1  # on to the next waypoint
        target = self.waypoints[self.current]
        if self.current == last:
            return self.park(pose, target)
        rho, alpha, _ = self.errors(pose, target)
        if abs(alpha) > 0.5:
            return self.wheels(0.0, 3.0 * alpha)
        return self.wheels(0.5 * self.v_top * math.cos(alpha), 3.0 * alpha)
