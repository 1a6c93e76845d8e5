"""Lab 2 with a correct inverse_kinematics; pose_errors and three_commands return NaN and infinity."""
import math


def inverse_kinematics(x_dot, theta_dot, r, d):
    return (x_dot - theta_dot * d / 2) / r, (x_dot + theta_dot * d / 2) / r


def pose_errors(pose, goal):
    return math.nan, math.nan, math.nan


def three_commands(pose, goal, robot):
    return [[math.inf, math.inf, 1.0], [0.0, 0.0, math.nan], [1.0, 1.0, math.inf]]
