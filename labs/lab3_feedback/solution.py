"""Lab 3 reference solution: a feedback controller that drives the robot to a goal pose.

Plain Python (the grader runs it on its own, without the sandbox package). Conventions: x right,
y up, z out of the table, θ counter-clockwise from +x; metres, seconds, radians.

The law of the notes, ẋ = p1·ρ and θ̇ = p2·α + p3·η, then inverse kinematics, with the three
problems handled:

1. wheel speeds saturate over a low Δt → scale *both* wheels by one factor when one would
   exceed the limit, so their ratio (the curvature of the turn) is kept;
2. ẋ_R ≫ θ̇ makes the angle get ignored → cap ẋ, multiply it by cos α, and turn on the spot
   first when |α| is large;
3. α and η both influence θ̇ → weight α far from the goal and η close to it, and finish with a
   turn on the spot to the goal heading.
"""

import math

# gains and thresholds (speeds are fractions of the robot's own limits, distances in metres)
P1 = 1.5  # forward gain [1/s]: ẋ = p1·ρ
P2 = 3.0  # bearing gain [1/s]
P3 = 3.0  # heading gain [1/s]
MAX_FORWARD_FRACTION = 0.8  # cap on ẋ, a fraction of the top speed (problem 2)
MIN_FORWARD_FRACTION = 0.08  # floor on ẋ while driving, so the approach does not crawl
TURN_THRESHOLD = 0.6  # [rad] |α| above this: turn on the spot first (problem 2)
HEADING_BLEND_DISTANCE = 0.08  # [m] within this, η takes over from α (problem 3)
ARRIVE_DISTANCE = 0.004  # [m] position counted as reached: stop driving, align
LEAVE_DISTANCE = 0.008  # [m] hysteresis: drive again only beyond this
ARRIVE_HEADING = 0.02  # [rad] heading counted as reached: stop
MIN_TURN_RATE_FRACTION = 0.05  # floor on |θ̇| in turns, a fraction of the top yaw rate


def wrap(angle):
    """An angle in radians wrapped into (−π, π]."""
    wrapped = math.fmod(angle + math.pi, 2.0 * math.pi)
    if wrapped <= 0.0:
        wrapped += 2.0 * math.pi
    return wrapped - math.pi


def inverse_kinematics(x_dot, theta_dot, r, d):
    """(ẋ_R [m/s], θ̇ [rad/s]) → wheel speeds (φ̇_L, φ̇_R) [rad/s]."""
    half_turn = theta_dot * d / 2.0
    return (x_dot - half_turn) / r, (x_dot + half_turn) / r


def pose_errors(pose, goal):
    """(ρ [m], α [rad], η [rad]); angles wrapped into (−π, π]."""
    x, y, theta = pose
    x_g, y_g, theta_g = goal
    dx, dy = x_g - x, y_g - y
    rho = math.hypot(dx, dy)
    alpha = wrap(math.atan2(dy, dx) - theta) if rho > 0.0 else 0.0
    eta = wrap(theta_g - theta)
    return rho, alpha, eta


def scale_to_limit(left, right, limit):
    """Problem 1: if a wheel would exceed ``limit``, scale both by the same factor."""
    largest = max(abs(left), abs(right))
    if largest <= limit:
        return left, right
    factor = limit / largest
    # min/max only catch rounding: limit/largest·largest can come out one ulp above the limit
    return max(-limit, min(limit, left * factor)), max(-limit, min(limit, right * factor))


def _with_floor(rate, floor, sign_of):
    """|rate| raised to at least ``floor``, with the sign of ``sign_of``."""
    return math.copysign(max(abs(rate), floor), sign_of)


class Controller:
    """Drives to ``goal`` = [x, y, θ]; ``step(obs)`` returns [φ̇_L, φ̇_R] each control tick."""

    def __init__(self, robot, goal):
        self.r = robot["wheel_radius"]
        self.d = robot["axle_length"]
        self.limit = robot["max_wheel_speed"]
        self.v_max = self.r * self.limit  # top forward speed [m/s]
        self.w_max = 2.0 * self.r * self.limit / self.d  # top turn rate on the spot [rad/s]
        self.goal = list(goal)
        self.aligning = False  # the position is reached; only the heading is left
        self.phase = "start"

    def decide(self, pose):
        """(φ̇_L, φ̇_R, phase) for one pose: a pure function of the pose and the hysteresis flag."""
        rho, alpha, eta = pose_errors(pose, self.goal)
        w_min = MIN_TURN_RATE_FRACTION * self.w_max
        close = rho < (LEAVE_DISTANCE if self.aligning else ARRIVE_DISTANCE)
        if close:
            if abs(eta) < ARRIVE_HEADING:
                return 0.0, 0.0, "done"
            x_dot, theta_dot, phase = 0.0, _with_floor(P3 * eta, w_min, eta), "align"
        elif abs(alpha) > TURN_THRESHOLD:
            x_dot, theta_dot, phase = 0.0, _with_floor(P2 * alpha, w_min, alpha), "turn"
        else:
            x_dot = min(P1 * rho, MAX_FORWARD_FRACTION * self.v_max)
            x_dot = max(x_dot, MIN_FORWARD_FRACTION * self.v_max)
            x_dot *= math.cos(alpha)
            # α's weight falls as the goal nears, but comes back when the bearing error grows
            # again: steering on η alone with the wheels still rolling makes the robot circle.
            weight = min(1.0, max(rho / HEADING_BLEND_DISTANCE, 2.0 * abs(alpha) / TURN_THRESHOLD))
            theta_dot = P2 * alpha * weight + P3 * eta * (1.0 - weight)
            phase = "drive"
        left, right = inverse_kinematics(x_dot, theta_dot, self.r, self.d)
        left, right = scale_to_limit(left, right, self.limit)
        return left, right, phase

    def step(self, obs):
        left, right, self.phase = self.decide(obs["pose"])
        self.aligning = self.phase in ("align", "done")
        return [left, right]
