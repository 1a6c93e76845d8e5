"""Lab 4 — waypoint follower. Next waypoint once we are near the current one."""
import math

NEAR = 0.15  # m: close enough to a waypoint to aim at the next


def wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


class WaypointController:
    def __init__(self, robot, waypoints):
        self.r, self.d, self.top = robot["wheel_radius"], robot["axle_length"], robot["max_wheel_speed"]
        self.wps = waypoints
        self.k = 0
        self.pose = None
        self.ticks = None
        self.tpr = robot["encoder_ticks_per_rev"]

    def where(self, obs):
        if obs["pose"] is not None:
            self.pose = list(obs["pose"])
        else:
            sl = 2 * math.pi * self.r * (obs["encoders"][0] - self.ticks[0]) / self.tpr
            sr = 2 * math.pi * self.r * (obs["encoders"][1] - self.ticks[1]) / self.tpr
            x, y, th = self.pose
            th2 = th + (sr - sl) / self.d
            self.pose = [x + (sl + sr) / 2 * math.cos(th), y + (sl + sr) / 2 * math.sin(th), wrap(th2)]
        self.ticks = list(obs["encoders"])
        return self.pose

    def step(self, obs):
        x, y, th = self.where(obs)
        last = len(self.wps) - 1
        while self.k < last and math.hypot(self.wps[self.k][0] - x, self.wps[self.k][1] - y) < NEAR:
            self.k += 1
        gx, gy, gth = self.wps[self.k]
        rho = math.hypot(gx - x, gy - y)
        alpha = wrap(math.atan2(gy - y, gx - x) - th)
        if self.k == last and rho < 0.004:
            eta = wrap(gth - th)
            if abs(eta) < 0.02:
                return [0.0, 0.0]
            v, w = 0.0, math.copysign(max(0.3, 3.0 * abs(eta)), eta)
        elif abs(alpha) > 0.6:
            v, w = 0.0, 3.0 * alpha
        elif self.k == last:
            v, w = max(0.01, min(1.5 * rho, 0.1)) * math.cos(alpha), 3.0 * alpha
        else:
            v, w = 0.1 * math.cos(alpha), 3.0 * alpha
        left, right = (v - w * self.d / 2) / self.r, (v + w * self.d / 2) / self.r
        s = max(1.0, abs(left) / self.top, abs(right) / self.top)
        return [left / s, right / s]
