"""Lab 2 with a correct inverse_kinematics whose pose_errors never returns (an endless loop)."""
import math


def inverse_kinematics(x_dot, theta_dot, r, d):
    return (x_dot - theta_dot * d / 2) / r, (x_dot + theta_dot * d / 2) / r


def pose_errors(pose, goal):
    rho = math.hypot(goal[0] - pose[0], goal[1] - pose[1])
    while rho >= 0:
        rho += 1.0
    return rho, 0.0, 0.0


def three_commands(pose, goal, robot):
    rho, alpha, eta = pose_errors(pose, goal)
    return [[0.0, 0.0, 1.0]] * 3
