"""A state machine that drives the feedback controller through a series of waypoints.

States: ``driving`` (towards waypoint i), ``arrived`` (the last waypoint reached in position and
heading), ``stuck`` (no progress towards the current waypoint for ``stuck_time``: neither
closer to it nor turned further towards it, see :meth:`WaypointFollower._remaining`). The goal
criterion per waypoint: intermediate waypoints are passed in position only (within
``pass_distance``, or once the robot crosses the line through the waypoint square to its
segment); the last is reached in position and heading, by the go-to-pose law.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..geometry import Pose, angle_between
from ..robots import Robot
from .feedback import FeedbackGains, FeedbackStep, feedback_step, scale_to_limit

__all__ = ["WaypointFollower", "WaypointSettings"]


@dataclass(frozen=True)
class WaypointSettings:
    pass_distance: float = 0.01  # [m] a gentle intermediate waypoint counts as passed within this
    slow_down_distance: float = 0.06  # [m] approach sharp corners slowly from this distance
    sharp_turn: float = 0.35  # [rad] a change of direction above this is a sharp corner
    stuck_time: float = 6.0  # [s] without `stuck_progress` less left to do → stuck
    stuck_progress: float = 0.01  # [m] of distance, or of turning at the robot's turn rate


class WaypointFollower:
    """``step(observation) -> (φ̇_L, φ̇_R)`` through ``waypoints``; the last one is the goal pose."""

    def __init__(self, robot: Robot, waypoints, start: Pose, gains: FeedbackGains = FeedbackGains(),
                 settings: WaypointSettings = WaypointSettings(), odometry=None):
        if not waypoints:
            raise ValueError("a waypoint follower needs at least one waypoint")
        self.robot, self.gains, self.settings = robot, gains, settings
        self.waypoints = [Pose(*w) for w in waypoints]
        self.odometry = odometry
        self.index = 0
        self.state = "driving"
        self.previous = Pose(*start)  # where the current leg began
        self.aligning = False
        self.last: FeedbackStep | None = None
        self._best = math.inf
        self._best_time = 0.0

    @property
    def target(self) -> Pose:
        return self.waypoints[self.index]

    @property
    def estimate(self) -> Pose | None:
        return self.odometry.pose if self.odometry is not None else None

    @property
    def done(self) -> bool:
        return self.state in ("arrived", "stuck")

    @property
    def phase(self) -> str:
        """The state and the last decision's phase, e.g. "driving 2/5: turn", "arrived", "stuck"."""
        if self.state != "driving":
            return self.state
        what = f": {self.last.phase}" if self.last is not None else ""
        return f"driving {self.index + 1}/{len(self.waypoints)}{what}"

    def _passed(self, pose: Pose) -> bool:
        """Within the pass distance, or beyond the line through the waypoint across its leg."""
        target, previous = self.target, self.previous
        # a sharp corner is passed only close to its vertex, so the robot does not cut it
        near = self.gains.arrive_distance if self._corner_is_sharp() else self.settings.pass_distance
        if math.hypot(target.x - pose.x, target.y - pose.y) < near:
            return True
        lx, ly = target.x - previous.x, target.y - previous.y
        return lx * (pose.x - target.x) + ly * (pose.y - target.y) > 0.0

    def _corner_is_sharp(self) -> bool:
        if self.index + 1 >= len(self.waypoints):
            return True
        a, b, c = self.previous, self.target, self.waypoints[self.index + 1]
        h1 = math.atan2(b.y - a.y, b.x - a.x)
        h2 = math.atan2(c.y - b.y, c.x - b.x)
        return angle_between(h2, h1) > self.settings.sharp_turn

    def _remaining(self, pose: Pose, target: Pose, final: bool, distance: float) -> float:
        """What is left to do on this leg [m]: the distance, plus the turning still needed counted
        at the robot's own turn rate (a radian weighs what the robot drives while turning it,
        v_max / ω_max), so a slow robot turning on the spot is making progress, not stuck.

        Far from the waypoint the turning is the bearing error α plus, for the goal, the turn
        from the arrival direction to the goal heading; close to the goal it is the heading
        error η. By the triangle inequality the close measure is never larger, so entering the
        goal's neighbourhood never makes the progress look worse.
        """
        has_heading = final and not math.isnan(target.theta)
        if has_heading and distance < 2 * self.gains.leave_distance:
            turn = angle_between(target.theta, pose.theta)
        else:
            bearing = math.atan2(target.y - pose.y, target.x - pose.x)
            turn = angle_between(bearing, pose.theta)
            if has_heading:
                turn += angle_between(target.theta, bearing)
        return distance + turn * self.robot.max_speed / self.robot.max_yaw_rate

    def step(self, obs) -> tuple[float, float]:
        pose = self.odometry.update(obs.encoders) if self.odometry is not None else obs.pose
        if self.done:
            return 0.0, 0.0
        last_index = len(self.waypoints) - 1
        while self.index < last_index and self._passed(pose):
            self.previous = self.target
            self.index += 1
            self._best = math.inf
        final = self.index == last_index
        target = self.target
        distance = math.hypot(target.x - pose.x, target.y - pose.y)
        progress = self._remaining(pose, target, final, distance)
        if progress < self._best - self.settings.stuck_progress:
            self._best, self._best_time = progress, obs.t
        elif obs.t - self._best_time > self.settings.stuck_time:
            self.state = "stuck"
            return 0.0, 0.0
        # A pass-through waypoint before a sharp corner is approached like a goal (slowing down),
        # so the robot turns near the planned vertex instead of cutting the corner.
        slow = final or (distance < self.settings.slow_down_distance and self._corner_is_sharp())
        decision = feedback_step(pose, target if final else Pose(target.x, target.y, math.nan),
                                 self.robot, self.gains, self.aligning, scale_to_limit, final=slow)
        if not final and decision.phase == "done":
            # close enough to a pass-through point: count it as passed on the next tick
            decision = feedback_step(pose, target, self.robot, self.gains, False, scale_to_limit, final=False)
        self.aligning = final and decision.phase in ("align", "done")
        if final and decision.phase == "done":
            self.state = "arrived"
        self.last = decision
        return decision.left, decision.right
