"""Lab 2 whose inverse kinematics returns the wheels the wrong way round; pose_errors is right and
three_commands builds on both faithfully."""
import math


def wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


def inverse_kinematics(x_dot, theta_dot, r, d):
    left, right = (x_dot - theta_dot * d / 2) / r, (x_dot + theta_dot * d / 2) / r
    return right, left  # swapped


def pose_errors(pose, goal):
    (x, y, theta), (xg, yg, thg) = pose, goal
    return math.hypot(xg - x, yg - y), wrap(math.atan2(yg - y, xg - x) - theta), wrap(thg - theta)


def three_commands(pose, goal, robot):
    rho, alpha, eta = pose_errors(pose, goal)
    r, d, limit = robot["wheel_radius"], robot["axle_length"], robot["max_wheel_speed"]
    w, v = 0.4 * 2 * r * limit / d, 0.4 * r * limit
    last = wrap(eta - alpha)
    out = []
    for x_dot, turn, time in ((0.0, alpha, abs(alpha) / w), (v, 0.0, rho / v), (0.0, last, abs(last) / w)):
        rate = turn / time if time else 0.0
        out.append([*inverse_kinematics(x_dot, rate, r, d), time])
    return out
