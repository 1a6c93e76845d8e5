"""The three-command IK solver of the Sparki lab: turn to face the goal, drive, turn to its heading.

Each command is a pair of wheel speeds and a duration, computed from inverse kinematics. The
durations are whole control ticks, the speeds adjusted to match, so the plan plays back exactly
at the controller's rate.
"""

from __future__ import annotations

import math

from ..geometry import Pose, wrap_angle
from ..kinematics import inverse_kinematics
from ..robots import Robot

__all__ = ["ThreeCommandController", "three_commands"]


def three_commands(
    pose: Pose, goal: Pose, robot: Robot, speed_fraction: float = 0.5, control_dt: float = 0.05
) -> list[tuple[float, float, float]]:
    """[(φ̇_L, φ̇_R [rad/s], duration [s]) × 3]: rotate by α, drive ρ, rotate by η − α.

    ``speed_fraction`` of each limit is used (top forward speed, top yaw rate); durations are
    rounded up to whole ticks of ``control_dt`` [s].
    """
    dx, dy = goal.x - pose.x, goal.y - pose.y
    rho = math.hypot(dx, dy)
    first_turn = wrap_angle(math.atan2(dy, dx) - pose.theta) if rho > 0 else 0.0
    heading_after = pose.theta + first_turn
    last_turn = wrap_angle(goal.theta - heading_after)
    v = speed_fraction * robot.max_speed
    w = speed_fraction * robot.max_yaw_rate
    commands = []
    for distance, turn in ((0.0, first_turn), (rho, 0.0), (0.0, last_turn)):
        nominal = abs(distance) / v if distance else abs(turn) / w
        ticks = math.ceil(nominal / control_dt - 1e-9)
        if ticks == 0:
            commands.append((0.0, 0.0, 0.0))
            continue
        duration = ticks * control_dt
        left, right = inverse_kinematics(distance / duration, turn / duration, robot.wheel_radius, robot.axle_length)
        commands.append((left, right, duration))
    return commands


class ThreeCommandController:
    """Plays the three commands back, one control tick at a time; then stops."""

    def __init__(self, robot: Robot, goal: Pose, start: Pose, control_dt: float, speed_fraction: float = 0.5,
                 pause: float = 0.3):
        """``pause`` [s] at standstill after each command, so the motors' acceleration ramps of
        one command do not bleed into the next."""
        self.goal = Pose(*goal)
        self.commands = three_commands(start, self.goal, robot, speed_fraction, control_dt)
        rest = [(0.0, 0.0)] * round(pause / control_dt)
        self._schedule = [step for left, right, duration in self.commands
                          for step in [(left, right)] * round(duration / control_dt) + (rest if duration else [])]
        self._tick = 0

    @property
    def target(self) -> Pose:
        return self.goal

    @property
    def ticks(self) -> int:
        """Control ticks the whole schedule takes, pauses included."""
        return len(self._schedule)

    @property
    def done(self) -> bool:
        return self._tick >= len(self._schedule)

    def step(self, obs) -> tuple[float, float]:
        if self.done:
            return 0.0, 0.0
        command = self._schedule[self._tick]
        self._tick += 1
        return command
