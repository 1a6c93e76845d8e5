"""Lab 3 feedback controller. Minimum speed so it never stalls just short of the goal."""
import math

P1, P2, P3 = 1.5, 3.0, 3.0
V_MIN = 0.01  # m/s


def wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


def pose_errors(pose, goal):
    dx, dy = goal[0] - pose[0], goal[1] - pose[1]
    rho = math.sqrt(dx ** 2 + dy ** 2)
    return rho, wrap(math.atan2(dy, dx) - pose[2]), wrap(goal[2] - pose[2])


class Controller:
    def __init__(self, robot, goal):
        self.robot = robot
        self.goal = goal
        self.arrived = False

    def step(self, obs):
        r, d = self.robot["wheel_radius"], self.robot["axle_length"]
        top = self.robot["max_wheel_speed"]
        rho, alpha, eta = pose_errors(obs["pose"], self.goal)
        if rho < 0.004:
            self.arrived = True
        elif rho > 0.008:
            self.arrived = False
        if self.arrived and abs(eta) < 0.02:
            x_dot, theta_dot = 0.0, 0.0  # there: stop
        elif self.arrived:
            x_dot, theta_dot = 0.0, math.copysign(max(abs(P3 * eta), 0.3), eta)
        elif abs(alpha) > 0.6:
            x_dot, theta_dot = 0.0, P2 * alpha
        else:
            x_dot = min(P1 * rho, 0.08) * math.cos(alpha)
            k = rho / 0.1 if rho < 0.1 and abs(alpha) < 0.3 else 1.0
            theta_dot = P2 * alpha * k + P3 * eta * (1 - k)
        if x_dot < V_MIN:
            x_dot = V_MIN  # never crawl to a halt
        left = (x_dot - theta_dot * d / 2) / r
        right = (x_dot + theta_dot * d / 2) / r
        scale = max(1.0, abs(left) / top, abs(right) / top)
        return [left / scale, right / scale]
