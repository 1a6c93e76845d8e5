"""Lab 3: careful and slow. Turn to the goal, drive, then turn to the goal heading."""
import math

CRUISE = 0.35  # fraction of the top speed


def wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


def pose_errors(pose, goal):
    dx, dy = goal[0] - pose[0], goal[1] - pose[1]
    return math.hypot(dx, dy), wrap(math.atan2(dy, dx) - pose[2]), wrap(goal[2] - pose[2])


def inverse_kinematics(x_dot, theta_dot, r, d):
    return (x_dot - theta_dot * d / 2) / r, (x_dot + theta_dot * d / 2) / r


class Controller:
    def __init__(self, robot, goal):
        self.r, self.d, self.top = robot["wheel_radius"], robot["axle_length"], robot["max_wheel_speed"]
        self.goal = goal
        self.parked = False

    def step(self, obs):
        rho, alpha, eta = pose_errors(obs["pose"], self.goal)
        v_top = CRUISE * self.r * self.top
        w_top = CRUISE * 2 * self.r * self.top / self.d
        if rho < 0.003:
            self.parked = True
        elif rho > 0.007:
            self.parked = False
        if self.parked:
            if abs(eta) < 0.015:
                return [0.0, 0.0]
            v, w = 0.0, math.copysign(max(0.1 * w_top, min(w_top, 1.0 * abs(eta))), eta)
        elif abs(alpha) > 0.3:
            v, w = 0.0, math.copysign(max(0.1 * w_top, min(w_top, 1.0 * abs(alpha))), alpha)
        else:
            v = max(0.15 * v_top, min(v_top, 0.6 * rho)) * math.cos(alpha)
            w = 2.0 * alpha
        left, right = inverse_kinematics(v, w, self.r, self.d)
        k = max(1.0, abs(left) / self.top, abs(right) / self.top)
        return [left / k, right / k]
