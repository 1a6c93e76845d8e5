"""The fixed-step simulation loop: ``reset(seed) -> Observation``, ``step(command) -> Observation``.

Physics runs at ``physics_hz``; the controller is asked for a command at ``control_hz``, and one
command spans ``physics_hz // control_hz`` physics steps. Everything is recorded into a
:class:`~sandbox.trajectory.Trajectory`. The same world, commands and seed give the same
trajectory bit for bit.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass
from typing import Sequence

from .contracts import wheel_command
from .errors import InputError
from .geometry import Pose
from .physics import PhysicsWorld
from .robots import Robot
from .trajectory import Trajectory, TrajectoryRecorder
from .world import World

__all__ = ["CommandError", "Observation", "Simulation"]


_NAN3 = (math.nan, math.nan, math.nan)


@dataclass(frozen=True, slots=True)
class Observation:
    """What the robot has at one control tick.

    t           time since reset [s]
    dt          control period [s]
    encoders    wheel encoder readings (left, right) [ticks]; resolution in the robot record
    pose        the true pose (x [m], y [m], θ [rad]), or None when the lab withholds it
    bumped      the chassis touched an obstacle or wall during the last period
    ir          IR-like proximity ranges [m] along the robot's IR bearings (max range = nothing seen)
    lidar       lidar-like ranges [m], evenly spaced counter-clockwise from straight ahead; () if off
    """

    t: float
    dt: float
    encoders: tuple[int, int]
    pose: Pose | None
    bumped: bool
    ir: tuple[float, ...]
    lidar: tuple[float, ...]

    def as_dict(self) -> dict:
        """Plain JSON-able form (what an isolated submission receives)."""
        return {
            "t": self.t,
            "dt": self.dt,
            "encoders": list(self.encoders),
            "pose": None if self.pose is None else list(self.pose),
            "bumped": self.bumped,
            "ir": list(self.ir),
            "lidar": list(self.lidar),
        }


class CommandError(InputError):
    """A wheel command that is not two finite numbers."""


class Simulation:
    """One robot in one world. Rates in Hz; encoder noise is the std of a random walk in ticks
    added per control period (0 = exact encoders)."""

    def __init__(
        self,
        world: World,
        robot: Robot | None = None,
        physics_hz: int | None = None,
        control_hz: int | None = None,
        encoder_noise: float | None = None,
        give_pose: bool = True,
        ir: bool = True,
        lidar: bool = False,
    ):
        self.world = world
        self.robot = robot or world.robot
        settings = world.settings
        self.physics_hz = physics_hz or settings.physics_hz
        self.control_hz = control_hz or settings.control_hz
        if self.physics_hz % self.control_hz:
            raise ValueError(f"control_hz ({self.control_hz}) must divide physics_hz ({self.physics_hz})")
        self.substeps = self.physics_hz // self.control_hz
        self.physics_dt = 1.0 / self.physics_hz
        self.control_dt = 1.0 / self.control_hz
        self.encoder_noise = settings.encoder_noise if encoder_noise is None else encoder_noise
        self.give_pose = give_pose
        self.ir_enabled, self.lidar_enabled = ir, lidar
        beams = self.robot.lidar_beams
        self._lidar_angles = tuple(2 * math.pi * k / beams for k in range(beams))
        self.physics: PhysicsWorld | None = None
        self.seed = 0

    # --- the loop ------------------------------------------------------------------------------

    def reset(self, seed: int = 0) -> Observation:
        """Rebuild the world at its start pose and return the first observation."""
        self.seed = int(seed)
        self._rng = random.Random(self.seed)
        self.physics = PhysicsWorld(self.world, self.robot)
        self._ticks = 0
        self._noise = [0.0, 0.0]
        self._recorder = TrajectoryRecorder(box_count=len(self.physics.boxes))
        self._pending = self._state_row(bumped=False, slip=(False, False))
        return self._observation(bumped=False)

    def step(
        self,
        command: Sequence[float],
        target: Sequence[float] | None = None,
        estimate: Sequence[float] | None = None,
        phase: str = "",
    ) -> Observation:
        """Apply wheel speeds (φ̇_L, φ̇_R) [rad/s] for one control period.

        ``target``, ``estimate`` and ``phase`` annotate the record: the pose the controller drives
        to, its own pose estimate when it issued this command, and what it was doing (a short name).
        """
        if self.physics is None:
            raise RuntimeError("call reset() before step()")
        left, right = _check_command(command)
        physics = self.physics
        saturated = physics.set_wheel_targets(left, right)
        physics.step(self.physics_dt, self.substeps)
        self._ticks += 1

        row = self._pending
        row["requested"] = (left, right)
        row["saturated"] = saturated
        row["applied"] = applied = tuple(physics.wheel_speed)
        # a motor that ends the tick short of its (saturated) target was held back by its acceleration limit
        row["accel_limited"] = tuple(abs(a - goal) > 1e-9 for a, goal in zip(applied, physics.target_speed))
        row["phase"] = phase
        row["target"] = _NAN3 if target is None else tuple(float(v) for v in target)
        row["estimate"] = _NAN3 if estimate is None else tuple(float(v) for v in estimate)
        self._push(row)

        bumped, events = physics.take_contacts()
        if events:
            self._recorder.contacts.extend(_merge_events(events))
        self._pending = self._state_row(bumped=bumped, slip=physics.wheel_slip())
        return self._observation(bumped)

    @property
    def time(self) -> float:
        """Simulated time since reset [s] (counted in ticks, so it never drifts)."""
        return self._ticks * self.control_dt

    @property
    def true_pose(self) -> Pose:
        return self.physics.pose

    def trajectory(self, meta: dict | None = None) -> Trajectory:
        """The record so far (the current state as the last row, with a zero command)."""
        recorder = self._recorder
        rows = {name: list(values) for name, values in recorder.rows.items()}
        snapshot = TrajectoryRecorder(recorder.box_count)
        snapshot.rows = rows
        snapshot.contacts = list(recorder.contacts)
        snapshot.boxes = list(recorder.boxes)
        last = dict(self._pending, requested=(0.0, 0.0), saturated=(False, False),
                    applied=tuple(self.physics.wheel_speed), target=_NAN3, estimate=_NAN3,
                    accel_limited=(False, False), phase="")
        for name, value in last.items():
            if name != "boxes":
                rows[name].append(value)
        snapshot.boxes.append(self._pending["boxes"])
        info = {
            "world": self.world.name,
            "world_source": self.world.source,
            "world_scale": self.world.scale,
            "start": list(self.world.start),
            "goal": list(self.world.goal),
            "robot": self.robot.name,
            "seed": self.seed,
            "physics_hz": self.physics_hz,
            "control_hz": self.control_hz,
            "encoder_noise": self.encoder_noise,
        }
        info.update(meta or {})
        return snapshot.build(info)

    # --- helpers -------------------------------------------------------------------------------

    def _encoders(self) -> tuple[int, int]:
        resolution = self.robot.encoder_ticks_per_rev / (2 * math.pi)
        angles = self.physics.wheel_angle
        if self.encoder_noise > 0.0:
            gauss, sigma = self._rng.gauss, self.encoder_noise
            self._noise[0] += gauss(0.0, sigma)
            self._noise[1] += gauss(0.0, sigma)
        return (round(angles[0] * resolution + self._noise[0]), round(angles[1] * resolution + self._noise[1]))

    def _state_row(self, bumped: bool, slip: tuple[bool, bool]) -> dict:
        physics = self.physics
        self._last_encoders = self._encoders()
        return {
            "t": self.time,
            "pose": tuple(physics.pose),
            "encoders": self._last_encoders,
            "slip": slip,
            "bumped": bumped,
            "boxes": physics.box_poses() if physics.boxes else [],
        }

    def _push(self, row: dict) -> None:
        rows = self._recorder.rows
        for name, value in row.items():
            if name == "boxes":
                self._recorder.boxes.append(value)
            else:
                rows[name].append(value)

    def _observation(self, bumped: bool) -> Observation:
        physics = self.physics
        robot = self.robot
        ir = physics.raycast(robot.ir.angles, robot.ir.max_range, robot.radius) if self.ir_enabled and robot.ir.angles else ()
        lidar = physics.raycast(self._lidar_angles, robot.lidar_range) if self.lidar_enabled else ()
        pose = Pose(*self._pending["pose"]) if self.give_pose else None
        return Observation(self.time, self.control_dt, self._last_encoders, pose, bumped, ir, lidar)


def _check_command(command: Sequence[float]) -> tuple[float, float]:
    return wheel_command(command, "Simulation.step got", CommandError)


def _merge_events(events: list[tuple[float, int, float]]) -> list[tuple[float, int, float]]:
    """One contact record per obstacle per control period: first time, summed impulse [N·s]."""
    merged: dict[int, list[float]] = {}
    for t, index, impulse in events:
        if index in merged:
            merged[index][1] += impulse
        else:
            merged[index] = [t, impulse]
    return [(t, index, impulse) for index, (t, impulse) in merged.items()]
