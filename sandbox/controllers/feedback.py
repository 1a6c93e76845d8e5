"""The go-to-pose feedback controller of the lecture: ẋ = p1·ρ, θ̇ = p2·α + p3·η, then IK.

The three problems the notes name, and where each is solved:

1. Wheel speeds saturate over a low Δt → :func:`scale_to_limit` scales *both* wheels by one
   factor, keeping their ratio and so the curvature of the turn (clipping each wheel on its own,
   :func:`clip_each`, changes the turn — the test suite shows a controller drive off with it).
2. ẋ_R ≫ θ̇ makes the angle get ignored → forward speed is capped at a fraction of the top speed
   and multiplied by cos α; above ``turn_threshold`` the robot turns on the spot first.
3. α and η both influence θ̇ → α is weighted far from the goal and η near it
   (``heading_blend_distance``), and the final alignment is a turn on the spot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..geometry import Pose
from ..kinematics import inverse_kinematics, pose_errors
from ..robots import Robot

__all__ = ["FeedbackGains", "FeedbackStep", "GoToPose", "clip_each", "feedback_step", "scale_to_limit"]


@dataclass(frozen=True)
class FeedbackGains:
    """Gains and thresholds; the defaults work for every robot preset (speeds are fractions of
    each robot's own limits, distances are in metres)."""

    p1: float = 1.5  # forward gain [1/s]: ẋ = p1·ρ
    p2: float = 3.0  # bearing gain [1/s]
    p3: float = 3.0  # heading gain [1/s]
    max_forward_fraction: float = 0.8  # cap on ẋ as a fraction of the top speed (problem 2)
    min_forward_fraction: float = 0.08  # floor on ẋ while still driving, so the approach ends
    turn_threshold: float = 0.6  # [rad] |α| above this: turn on the spot first (problem 2)
    heading_blend_distance: float = 0.08  # [m] within this, η takes over from α (problem 3)
    arrive_distance: float = 0.004  # [m] position counted as reached: stop driving, align
    leave_distance: float = 0.008  # [m] hysteresis: drive again only beyond this
    arrive_heading: float = 0.02  # [rad] heading counted as reached: stop
    min_turn_rate_fraction: float = 0.05  # floor on |θ̇| in turns, a fraction of the top yaw rate


def scale_to_limit(left: float, right: float, limit: float) -> tuple[float, float]:
    """Problem 1: if a wheel would exceed ``limit`` [rad/s], scale both by the same factor.

    >>> scale_to_limit(10.0, 5.0, 5.0)
    (5.0, 2.5)
    """
    largest = max(abs(left), abs(right))
    if largest <= limit:
        return left, right
    factor = limit / largest
    # min() guards against the last rounding step taking a wheel a hair past the limit
    return (math.copysign(min(abs(left * factor), limit), left),
            math.copysign(min(abs(right * factor), limit), right))


def clip_each(left: float, right: float, limit: float) -> tuple[float, float]:
    """The naive alternative the notes warn about: clip each wheel on its own (changes the turn)."""
    return max(-limit, min(limit, left)), max(-limit, min(limit, right))


@dataclass(frozen=True)
class FeedbackStep:
    """One decision of the controller, for the record and the step-through view."""

    left: float  # [rad/s]
    right: float  # [rad/s]
    rho: float  # [m]
    alpha: float  # [rad]
    eta: float  # [rad]
    x_dot: float  # [m/s] before scaling
    theta_dot: float  # [rad/s] before scaling
    phase: str  # "turn", "drive", "align" or "done"


def feedback_step(
    pose: Pose,
    goal: Pose,
    robot: Robot,
    gains: FeedbackGains = FeedbackGains(),
    aligning: bool = False,
    saturation=scale_to_limit,
    final: bool = True,
) -> FeedbackStep:
    """The wheel speeds that drive ``pose`` towards ``goal``: a pure function.

    ``aligning`` is the hysteresis state (position already reached). With ``final=False`` the
    goal is a pass-through point: no slowing down near it and no heading term.
    """
    rho, alpha, eta = pose_errors(pose, goal)
    final_heading = final and not math.isnan(goal.theta)
    if math.isnan(eta):
        eta = 0.0  # a pass-through point has no heading
    v_max = robot.max_speed
    w_min = gains.min_turn_rate_fraction * robot.max_yaw_rate

    close = rho < (gains.leave_distance if aligning else gains.arrive_distance)
    if final and close:
        if not final_heading or abs(eta) < gains.arrive_heading:
            return FeedbackStep(0.0, 0.0, rho, alpha, eta, 0.0, 0.0, "done")
        theta_dot = gains.p3 * eta
        theta_dot = math.copysign(max(abs(theta_dot), w_min), eta)
        phase, x_dot = "align", 0.0
    elif abs(alpha) > gains.turn_threshold:
        theta_dot = gains.p2 * alpha
        theta_dot = math.copysign(max(abs(theta_dot), w_min), alpha)
        phase, x_dot = "turn", 0.0
    else:
        if final:
            x_dot = min(gains.p1 * rho, gains.max_forward_fraction * v_max)
            x_dot = max(x_dot, gains.min_forward_fraction * v_max)
        else:
            x_dot = gains.max_forward_fraction * v_max
        x_dot *= math.cos(alpha)
        # α's weight falls as the goal nears, but comes back when the bearing error grows again:
        # steering on η alone with the wheels still rolling makes the robot circle the goal.
        weight = min(1.0, max(rho / gains.heading_blend_distance, 2.0 * abs(alpha) / gains.turn_threshold)) if final_heading else 1.0
        theta_dot = gains.p2 * alpha * weight + gains.p3 * eta * (1.0 - weight)
        phase = "drive"
    left, right = inverse_kinematics(x_dot, theta_dot, robot.wheel_radius, robot.axle_length)
    left, right = saturation(left, right, robot.max_wheel_speed)
    return FeedbackStep(left, right, rho, alpha, eta, x_dot, theta_dot, phase)


class GoToPose:
    """The feedback controller as an object: ``step(observation) -> (φ̇_L, φ̇_R)``.

    Uses the observation's true pose, or — with ``odometry`` — its own encoder-based estimate.
    """

    def __init__(self, robot: Robot, goal: Pose, gains: FeedbackGains = FeedbackGains(),
                 odometry=None, saturation=scale_to_limit):
        self.robot, self.goal, self.gains = robot, Pose(*goal), gains
        self.odometry = odometry
        self.saturation = saturation
        self.aligning = False
        self.last: FeedbackStep | None = None

    @property
    def target(self) -> Pose:
        return self.goal

    @property
    def estimate(self) -> Pose | None:
        return self.odometry.pose if self.odometry is not None else None

    @property
    def done(self) -> bool:
        return self.last is not None and self.last.phase == "done"

    @property
    def phase(self) -> str:
        """The last decision's phase: "turn", "drive", "align" or "done" ("" before the first)."""
        return self.last.phase if self.last is not None else ""

    def pose_from(self, obs) -> Pose:
        if self.odometry is not None:
            return self.odometry.update(obs.encoders)
        return obs.pose

    def step(self, obs) -> tuple[float, float]:
        pose = self.pose_from(obs)
        decision = feedback_step(pose, self.goal, self.robot, self.gains, self.aligning, self.saturation)
        self.aligning = decision.phase in ("align", "done")
        self.last = decision
        return decision.left, decision.right
