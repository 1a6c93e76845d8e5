"""Lab 4 state machine: pass each waypoint, then park at the goal pose."""
import math

CRUISE = 0.7  # of the top speed
PASS = 0.01  # m


def wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


class WaypointController:
    def __init__(self, robot, waypoints):
        self.r, self.d, self.top = robot["wheel_radius"], robot["axle_length"], robot["max_wheel_speed"]
        self.tpr = robot["encoder_ticks_per_rev"]
        self.wps = [list(w) for w in waypoints]
        self.i = 0
        self.pose = None
        self.enc = None
        self.parked = False

    def locate(self, obs):
        if obs["pose"] is not None:
            self.pose = list(obs["pose"])
        else:
            dl = 2 * math.pi * self.r * (obs["encoders"][0] - self.enc[0]) / self.tpr
            dr = 2 * math.pi * self.r * (obs["encoders"][1] - self.enc[1]) / self.tpr
            x, y, th = self.pose
            turn = (dr - dl) / self.d
            mid = th + turn / 2
            self.pose = [x + (dl + dr) / 2 * math.cos(mid), y + (dl + dr) / 2 * math.sin(mid), wrap(th + turn)]
        self.enc = list(obs["encoders"])
        return self.pose

    def step(self, obs):
        x, y, th = self.locate(obs)
        last = len(self.wps) - 1
        while self.i < last and math.hypot(self.wps[self.i][0] - x, self.wps[self.i][1] - y) < PASS:
            self.i += 1
        gx, gy, gth = self.wps[self.i]
        rho = math.hypot(gx - x, gy - y)
        alpha = wrap(math.atan2(gy - y, gx - x) - th)
        v_top = CRUISE * self.r * self.top
        w_top = CRUISE * 2 * self.r * self.top / self.d
        if self.i == last:
            if rho < 0.003:
                self.parked = True
            elif rho > 0.007:
                self.parked = False
        if self.parked:
            eta = wrap(th - gth)
            if abs(eta) < 0.015:
                return [0.0, 0.0]
            v, w = 0.0, math.copysign(max(0.1 * w_top, min(w_top, abs(eta))), eta)
        elif abs(alpha) > 0.3:
            v, w = 0.0, math.copysign(max(0.1 * w_top, min(w_top, abs(alpha))), alpha)
        else:
            v = max(0.15 * v_top, min(v_top, 0.6 * rho)) * math.cos(alpha) if self.i == last else v_top
            w = 2.0 * alpha
        left, right = (v - w * self.d / 2) / self.r, (v + w * self.d / 2) / self.r
        k = max(1.0, abs(left) / self.top, abs(right) / self.top)
        return [left / k, right / k]
