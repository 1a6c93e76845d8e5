"""Dead reckoning: the robot's own pose estimate from its wheel encoders."""

from __future__ import annotations

from ..geometry import Pose
from ..kinematics import odometry_from_ticks
from ..robots import Robot

__all__ = ["Odometry"]


class Odometry:
    """Integrates encoder increments [ticks] into a pose estimate, starting from a known pose."""

    def __init__(self, robot: Robot, start: Pose, encoders: tuple[int, int] = (0, 0)):
        self.robot = robot
        self.pose = Pose(*start)
        self._last = tuple(encoders)

    def update(self, encoders: tuple[int, int]) -> Pose:
        """Advance the estimate by the increments since the last reading; returns the new pose."""
        dl, dr = encoders[0] - self._last[0], encoders[1] - self._last[1]
        self._last = (encoders[0], encoders[1])
        if dl or dr:
            r = self.robot
            self.pose = odometry_from_ticks(self.pose, dl, dr, r.encoder_ticks_per_rev, r.wheel_radius, r.axle_length)
        return self.pose
