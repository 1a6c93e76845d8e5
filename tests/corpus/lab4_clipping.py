"""Lab 4. Waypoints with the notes' law; wheel speeds kept in range."""
import math


def wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


class WaypointController:
    def __init__(self, robot, waypoints):
        self.robot = robot
        self.points = waypoints
        self.n = 0
        self.pose = None
        self.last = None

    def odometry(self, obs):
        rb = self.robot
        if obs["pose"] is not None:
            self.pose = list(obs["pose"])
        else:
            a = 2 * math.pi * (obs["encoders"][0] - self.last[0]) / rb["encoder_ticks_per_rev"]
            b = 2 * math.pi * (obs["encoders"][1] - self.last[1]) / rb["encoder_ticks_per_rev"]
            dist = rb["wheel_radius"] * (a + b) / 2
            dth = rb["wheel_radius"] * (b - a) / rb["axle_length"]
            self.pose = [self.pose[0] + dist * math.cos(self.pose[2] + dth / 2),
                         self.pose[1] + dist * math.sin(self.pose[2] + dth / 2), wrap(self.pose[2] + dth)]
        self.last = list(obs["encoders"])
        return self.pose

    def step(self, obs):
        x, y, th = self.odometry(obs)
        r, d, m = self.robot["wheel_radius"], self.robot["axle_length"], self.robot["max_wheel_speed"]
        if self.n < len(self.points) - 1 and math.hypot(self.points[self.n][0] - x, self.points[self.n][1] - y) < 0.03:
            self.n += 1
        gx, gy, gth = self.points[self.n]
        final = self.n == len(self.points) - 1
        rho = math.hypot(gx - x, gy - y)
        alpha = wrap(math.atan2(gy - y, gx - x) - th)
        eta = wrap(gth - th) if final else 0.0
        if final and rho < 0.004:
            if abs(eta) < 0.02:
                return [0.0, 0.0]
            v, w = 0.0, math.copysign(max(0.3, 3 * abs(eta)), eta)
        else:
            v = 2.0 * rho * math.cos(alpha) if final else 0.3 * math.cos(alpha)
            w = 4.0 * alpha
        pl, pr = (v - w * d / 2) / r, (v + w * d / 2) / r
        return [max(-m, min(m, pl)), max(-m, min(m, pr))]
