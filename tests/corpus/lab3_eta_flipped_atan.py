"""Lab 3 — go to a pose. (η written the wrong way round, atan instead of atan2.)"""
import math

P1, P2, P3 = 1.0, 2.5, 2.0


def wrap(a):
    while a > math.pi:
        a -= 2 * math.pi
    while a <= -math.pi:
        a += 2 * math.pi
    return a


def pose_errors(pose, goal):
    x, y, th = pose
    gx, gy, gth = goal
    rho = math.sqrt((gx - x) ** 2 + (gy - y) ** 2)
    alpha = wrap(math.atan((gy - y) / (gx - x)) - th)
    eta = wrap(th - gth)
    return rho, alpha, eta


def inverse_kinematics(x_dot, theta_dot, r, d):
    return (x_dot - theta_dot * d / 2) / r, (x_dot + theta_dot * d / 2) / r


class Controller:
    def __init__(self, robot, goal):
        self.r = robot["wheel_radius"]
        self.d = robot["axle_length"]
        self.lim = robot["max_wheel_speed"]
        self.goal = goal

    def step(self, obs):
        rho, alpha, eta = pose_errors(obs["pose"], self.goal)
        if rho < 0.005:
            xd, td = 0.0, P3 * eta
        elif abs(alpha) > 0.7:
            xd, td = 0.0, P2 * alpha
        else:
            xd = min(P1 * rho, 0.08) * math.cos(alpha)
            w = min(1.0, rho / 0.1)
            td = P2 * alpha * w + P3 * eta * (1 - w)
        if rho < 0.005 and abs(eta) < 0.02:
            return [0.0, 0.0]
        l, r = inverse_kinematics(xd, td, self.r, self.d)
        big = max(abs(l), abs(r))
        if big > self.lim:
            l, r = l * self.lim / big, r * self.lim / big
        return [l, r]
