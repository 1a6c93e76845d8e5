"""Lab 2 reference solution: inverse kinematics, the error terms ρ, α, η, three commands.

Plain Python (the grader runs it on its own, without the sandbox package). Conventions: x right,
y up, z out of the table, θ counter-clockwise from +x; metres, seconds, radians.
"""

import math

SPEED_FRACTION = 0.5  # use half of each wheel's top speed: the motors keep up, the errors stay small


def wrap(angle):
    """An angle in radians wrapped into (−π, π]."""
    wrapped = math.fmod(angle + math.pi, 2.0 * math.pi)
    if wrapped <= 0.0:
        wrapped += 2.0 * math.pi
    return wrapped - math.pi


def inverse_kinematics(x_dot, theta_dot, r, d):
    """Forward speed ẋ_R [m/s] and yaw rate θ̇ [rad/s] → wheel speeds (φ̇_L, φ̇_R) [rad/s].

    Turning at θ̇ moves each wheel by θ̇·d/2 relative to the centre: the left one back, the
    right one forward (θ̇ > 0 is counter-clockwise, with z out of the table).
    """
    half_turn = theta_dot * d / 2.0
    return (x_dot - half_turn) / r, (x_dot + half_turn) / r


def pose_errors(pose, goal):
    """(ρ [m], α [rad], η [rad]) from the robot's pose to the goal pose; angles in (−π, π].

    α is the bearing of the goal seen from the robot, measured from its heading: positive means
    the goal is to the left. atan2 keeps the quadrant that a plain atan of dy/dx loses.
    """
    x, y, theta = pose
    x_g, y_g, theta_g = goal
    dx, dy = x_g - x, y_g - y
    rho = math.hypot(dx, dy)
    alpha = wrap(math.atan2(dy, dx) - theta) if rho > 0.0 else 0.0
    eta = wrap(theta_g - theta)
    return rho, alpha, eta


def _command(distance, turn, robot):
    """One [φ̇_L, φ̇_R, duration] that drives ``distance`` [m] while turning by ``turn`` [rad].

    The motors need time to change speed (max_wheel_accel). Each command starts and ends at
    rest; if the wheels run at ω for T ≥ ω/a seconds, the distance lost while speeding up is
    won back while slowing down, so choosing ω ≤ √(a·Φ) for a wheel travel Φ keeps it exact.
    """
    r, d = robot["wheel_radius"], robot["axle_length"]
    per_second_l, per_second_r = inverse_kinematics(distance, turn, r, d)  # wheel travel [rad]
    travel = max(abs(per_second_l), abs(per_second_r))
    if travel == 0.0:
        return [0.0, 0.0, 0.0]
    speed = min(SPEED_FRACTION * robot["max_wheel_speed"], math.sqrt(robot["max_wheel_accel"] * travel))
    duration = travel / speed
    return [per_second_l / duration, per_second_r / duration, duration]


def three_commands(pose, goal, robot):
    """Turn to face the goal, drive straight to it, turn to its heading: three
    [φ̇_L, φ̇_R, duration] commands (rad/s, rad/s, s)."""
    rho, alpha, eta = pose_errors(pose, goal)
    return [
        _command(0.0, alpha, robot),
        _command(rho, 0.0, robot),
        _command(0.0, wrap(eta - alpha), robot),
    ]
