"""Lab 2, a whole file: the whole axle in IK, η the wrong way round, and the last turn by η alone."""
import math


def wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


def inverse_kinematics(x_dot, theta_dot, r, d):
    return (x_dot - theta_dot * d) / r, (x_dot + theta_dot * d) / r


def pose_errors(pose, goal):
    x, y, th = pose
    gx, gy, gth = goal
    rho = math.hypot(gx - x, gy - y)
    alpha = wrap(math.atan2(gy - y, gx - x) - th)
    eta = wrap(th - gth)
    return rho, alpha, eta


def three_commands(pose, goal, robot):
    r, d, top = robot["wheel_radius"], robot["axle_length"], robot["max_wheel_speed"]
    x, y, th = pose
    gx, gy, gth = goal
    rho = math.hypot(gx - x, gy - y)
    alpha = wrap(math.atan2(gy - y, gx - x) - th)
    last = wrap(gth - th)  # the heading still to turn
    w = 0.4 * 2 * r * top / d
    v = 0.4 * r * top
    half = d / 2
    cmds = []
    for turn in (alpha,):
        t = abs(turn) / w
        s = w if turn >= 0 else -w
        cmds.append([-s * half / r, s * half / r, t])
    cmds.append([v / r, v / r, rho / v])
    t = abs(last) / w
    s = w if last >= 0 else -w
    cmds.append([-s * half / r, s * half / r, t])
    return cmds
