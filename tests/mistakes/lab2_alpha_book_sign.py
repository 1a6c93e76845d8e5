"""Lab 2 with the book's bearing, α = θ_r − atan2(y_r − y_g, x_r − x_g) (z axis into the table)."""
import math


def wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


def inverse_kinematics(x_dot, theta_dot, r, d):
    return (x_dot - theta_dot * d / 2) / r, (x_dot + theta_dot * d / 2) / r


def pose_errors(pose, goal):
    (x, y, theta), (xg, yg, thg) = pose, goal
    rho = math.hypot(xg - x, yg - y)
    alpha = wrap(theta - math.atan2(y - yg, x - xg))  # the book's convention
    return rho, alpha, wrap(thg - theta)


def three_commands(pose, goal, robot):
    rho, alpha, eta = pose_errors(pose, goal)
    r, d, limit = robot["wheel_radius"], robot["axle_length"], robot["max_wheel_speed"]
    w, v = 0.5 * 2 * r * limit / d, 0.5 * r * limit
    t1, t2, last = abs(alpha) / w, rho / v, wrap(eta - alpha)
    t3 = abs(last) / w
    return [[*inverse_kinematics(0, alpha / t1 if t1 else 0, r, d), t1],
            [*inverse_kinematics(v, 0, r, d), t2],
            [*inverse_kinematics(0, last / t3 if t3 else 0, r, d), t3]]
