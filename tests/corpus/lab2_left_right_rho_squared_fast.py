"""Lab 2: the wheels swapped in IK, ρ without the square root, and commands at twice the wheel limit."""
import math


def inverse_kinematics(x_dot, theta_dot, r, d):
    phi_r = (x_dot - theta_dot * d / 2) / r
    phi_l = (x_dot + theta_dot * d / 2) / r
    return phi_l, phi_r


def pose_errors(pose, goal):
    dx, dy = goal[0] - pose[0], goal[1] - pose[1]
    rho = dx * dx + dy * dy
    alpha = math.atan2(math.sin(math.atan2(dy, dx) - pose[2]), math.cos(math.atan2(dy, dx) - pose[2]))
    eta = math.atan2(math.sin(goal[2] - pose[2]), math.cos(goal[2] - pose[2]))
    return rho, alpha, eta


def three_commands(pose, goal, robot):
    r, d, top = robot["wheel_radius"], robot["axle_length"], robot["max_wheel_speed"]
    dx, dy = goal[0] - pose[0], goal[1] - pose[1]
    rho = math.hypot(dx, dy)
    alpha = math.atan2(math.sin(math.atan2(dy, dx) - pose[2]), math.cos(math.atan2(dy, dx) - pose[2]))
    eta = math.atan2(math.sin(goal[2] - pose[2]), math.cos(goal[2] - pose[2]))
    last = math.atan2(math.sin(eta - alpha), math.cos(eta - alpha))
    fast = 2.0 * top  # quick!
    w = fast * 2 * r / d
    v = fast * r
    out = []
    for turn in (alpha, None, last):
        if turn is None:
            out.append([fast, fast, rho / v])
        else:
            k = 1 if turn >= 0 else -1
            out.append([-k * fast, k * fast, abs(turn) / w])
    return out
