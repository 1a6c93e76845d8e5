"""What both environments share: spaces, stepping, reward, termination, rendering; their option checks."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .. import contracts
from ..controllers.odometry import Odometry
from ..errors import InputError
from ..geometry import Pose, wrap_angle
from ..kinematics import pose_errors
from ..robots import get_robot
from ..runner import goal_reached
from ..sim import Simulation
from ..trajectory import Trajectory
from ..world import World, load_world
from .distance import DistanceField

__all__ = ["EnvError", "render_frame"]

_PI = np.float32(math.pi)


def render_frame(world: World, trajectory: Trajectory, size: tuple[int, int] = (480, 360)) -> np.ndarray:
    """The last row of ``trajectory`` drawn over ``world``: an (H, W, 3) uint8 image.

    Uses a new :class:`sandbox.render.FrameRenderer` per call (the environments' ``render()``
    keeps one instead).
    """
    from ..render.frame import FrameRenderer  # matplotlib: imported when a frame is first drawn

    renderer = FrameRenderer(world, trajectory, size=tuple(size))
    try:
        return np.ascontiguousarray(renderer.frame(len(trajectory) - 1), dtype=np.uint8)
    finally:
        renderer.close()




class EnvError(InputError):
    """An environment option or action that cannot be used (a ValueError, as Gymnasium expects)."""


def _as_world(world: str | Path | World) -> World:
    """A World, a built-in world's name, a world file, or a ROS map YAML (a path or a name in worlds/)."""
    return world if isinstance(world, World) else load_world(world)


def _as_pose(value: Any, label: str, rng: np.random.Generator | None = None) -> Pose:
    """(x, y, θ) or (x, y) [m, rad] → Pose (a missing heading is drawn from ``rng``)."""
    xy = contracts.finite_numbers(value, 2) if rng is not None else None
    if xy is not None:
        value = (*xy, float(rng.uniform(-math.pi, math.pi)))
    x, y, theta = contracts.pose(value, f"{label}: got", EnvError)
    return Pose(x, y, wrap_angle(theta))


class _SandboxEnv(gym.Env):
    """What both environments share: spaces, stepping, reward, termination, rendering."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 20}

    _default_ranges = "ir"
    _default_distance = "euclidean"

    def __init__(
        self,
        world: str | Path | World,
        robot: str | None = None,
        render_mode: str | None = None,
        observe: str = "pose",
        ranges: str | None = None,
        distance: str | None = None,
        position_tolerance: float | None = None,
        heading_tolerance: float | None = None,
        encoder_noise: float | None = None,
        step_penalty: float = 0.01,
        collision_penalty: float = 1.0,
        success_reward: float = 10.0,
        terminate_on_collision: bool = False,
        render_size: tuple[int, int] = (480, 360),
    ):
        base = _as_world(world)
        if robot is not None and get_robot(robot).name != base.robot_name:
            base = base.fitted_to(robot)
        self.world: World = base
        self.robot = base.robot
        ranges = self._default_ranges if ranges is None else ranges
        distance = self._default_distance if distance is None else distance
        if observe not in ("pose", "odometry"):
            raise EnvError(f"observe: expected 'pose' or 'odometry', got {observe!r}")
        if ranges not in ("ir", "lidar", "none"):
            raise EnvError(f"ranges: expected 'ir', 'lidar' or 'none', got {ranges!r}")
        if distance not in ("euclidean", "geodesic"):
            raise EnvError(f"distance: expected 'euclidean' or 'geodesic', got {distance!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise EnvError(f"render_mode: expected None or one of {self.metadata['render_modes']}, got {render_mode!r}")
        self.render_mode = render_mode
        self.observe, self.ranges, self.distance = observe, ranges, distance
        settings = base.settings
        self.position_tolerance = settings.position_tolerance if position_tolerance is None else float(position_tolerance)
        self.heading_tolerance = settings.heading_tolerance if heading_tolerance is None else float(heading_tolerance)
        self.encoder_noise = encoder_noise
        self.step_penalty, self.collision_penalty = float(step_penalty), float(collision_penalty)
        self.success_reward = float(success_reward)
        self.terminate_on_collision = bool(terminate_on_collision)
        self.render_size = (int(render_size[0]), int(render_size[1]))
        self.control_hz = settings.control_hz
        self.dt = 1.0 / settings.control_hz
        self.max_episode_steps = max(1, round(settings.time_limit * settings.control_hz))
        self.metadata = {**type(self).metadata, "render_fps": settings.control_hz}

        robot_ = self.robot
        if ranges == "ir":
            self._range_count, self._range_max = len(robot_.ir.angles), robot_.ir.max_range
        elif ranges == "lidar":
            self._range_count, self._range_max = robot_.lidar_beams, robot_.lidar_range
        else:
            self._range_count, self._range_max = 0, 0.0
        xmin, ymin, xmax, ymax = base.bounds
        self._diagonal = math.hypot(xmax - xmin, ymax - ymin)
        limit = robot_.max_wheel_speed
        pose_box = spaces.Box(np.array([xmin, ymin, -math.pi], dtype=np.float32),
                              np.array([xmax, ymax, math.pi], dtype=np.float32), dtype=np.float32)
        observation = {
            "pose": pose_box,
            "goal": spaces.Box(pose_box.low.copy(), pose_box.high.copy(), dtype=np.float32),
            "goal_error": spaces.Box(np.array([0.0, -math.pi, -math.pi], dtype=np.float32),
                                     np.array([self._diagonal, math.pi, math.pi], dtype=np.float32), dtype=np.float32),
            "wheel_speeds": spaces.Box(-limit, limit, shape=(2,), dtype=np.float32),
        }
        if self._range_count:
            observation["ranges"] = spaces.Box(0.0, self._range_max, shape=(self._range_count,), dtype=np.float32)
        self.observation_space = spaces.Dict(observation)
        self.action_space = spaces.Box(-limit, limit, shape=(2,), dtype=np.float32)

        self._sim: Simulation | None = None
        self._episode_world: World | None = None
        self._odometry: Odometry | None = None
        self._field: DistanceField | None = None
        self._field_key: tuple | None = None
        self._renderer = None  # the FrameRenderer of render(), made on its first call

    # --- what the subclasses choose ------------------------------------------------------------

    def _initial_poses(self, options: dict) -> tuple[Pose, Pose]:  # pragma: no cover - abstract
        raise NotImplementedError

    def _check_pose(self, pose: Pose, label: str) -> Pose:
        problem = self.world.placement_problem(pose, self.robot.radius)
        if problem:
            raise EnvError(f"{label}: {problem}")
        return pose

    def _option_poses(self, options: dict | None) -> dict:
        options = dict(options or {})
        unknown = set(options) - {"start", "goal"}
        if unknown:
            raise EnvError(f"options: unknown key(s) {sorted(unknown)}; expected 'start' and/or 'goal'")
        out = {}
        for key in ("start", "goal"):
            if options.get(key) is not None:
                out[key] = self._check_pose(_as_pose(options[key], f"options['{key}']", self.np_random), f"options['{key}']")
        return out

    # --- Gymnasium API ---------------------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        start, goal = self._initial_poses(self._option_poses(options))
        world = replace(self.world, start=start, goal=goal)
        self._episode_world = world
        self._sim = Simulation(world, robot=self.robot, encoder_noise=self.encoder_noise,
                               ir=self.ranges == "ir", lidar=self.ranges == "lidar")
        obs = self._sim.reset(int(self.np_random.integers(0, 2**31 - 1)))
        self._odometry = Odometry(self.robot, start, obs.encoders) if self.observe == "odometry" else None
        if self.distance == "geodesic":
            key = (goal.x, goal.y)
            if self._field_key != key:
                self._field = DistanceField(self.world, goal, self.robot.radius)
                self._field_key = key
        self._steps = 0
        self._cost = self._cost_to_go(self._sim.true_pose)
        return self._observation(obs), self._info(obs, bumped=False, success=False)

    def step(self, action):
        if self._sim is None:
            raise RuntimeError("call reset() before step()")
        limit = self.robot.max_wheel_speed
        left, right = (min(max(v, -limit), limit) for v in contracts.wheel_command(action, "step: the action", EnvError))
        goal = self._episode_world.goal
        estimate = self._odometry.pose if self._odometry is not None else None
        obs = self._sim.step((left, right), target=goal, estimate=estimate)
        self._steps += 1
        if self._odometry is not None:
            self._odometry.update(obs.encoders)

        pose = self._sim.true_pose
        success = goal_reached(pose, goal, self.position_tolerance, self.heading_tolerance)
        cost = self._cost_to_go(pose)
        reward = (self._cost - cost) - self.step_penalty
        self._cost = cost
        if obs.bumped:
            reward -= self.collision_penalty
        if success:
            reward += self.success_reward
        terminated = bool(success or (obs.bumped and self.terminate_on_collision))
        truncated = bool(not terminated and self._steps >= self.max_episode_steps)
        return self._observation(obs), float(reward), terminated, truncated, self._info(obs, obs.bumped, success)

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' to the constructor")
            return None
        if self._sim is None:
            raise RuntimeError("call reset() before render()")
        meta = {"robot": self.robot.name, "goal": list(self._episode_world.goal), "env": type(self).__name__}
        trajectory = self._sim.trajectory(meta)
        if self._renderer is None:
            from ..render.frame import FrameRenderer  # matplotlib: imported when a frame is first drawn

            self._renderer = FrameRenderer(self._episode_world, trajectory, size=self.render_size)
        else:  # the same renderer all along: its glyph atlas, background and trail so far are kept
            self._renderer.set_trajectory(trajectory, world=self._episode_world)
        return np.ascontiguousarray(self._renderer.frame(len(trajectory) - 1), dtype=np.uint8)

    def close(self):
        self._sim = None
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # --- helpers -----------------------------------------------------------------------------

    @property
    def simulation(self) -> Simulation | None:
        """The running :class:`Simulation` (``trajectory()`` gives the episode's record)."""
        return self._sim

    @property
    def episode_world(self) -> World | None:
        """The world of the current episode: the environment's world with this episode's start and goal."""
        return self._episode_world

    @property
    def renderer(self):
        """The :class:`sandbox.render.FrameRenderer` that ``render()`` draws with, one for the
        environment's life (None before the first ``render()`` and after ``close()``)."""
        return self._renderer

    def _route_length(self, pose: Pose) -> float:
        if self._field is not None and self.distance == "geodesic":
            return self._field(pose.x, pose.y)
        goal = self._episode_world.goal
        return math.hypot(goal.x - pose.x, goal.y - pose.y)

    def _cost_to_go(self, pose: Pose) -> float:
        """Control steps still needed at top speed: route / (v_max·Δt) + |η| / (ω_max·Δt)."""
        robot = self.robot
        _, _, eta = pose_errors(pose, self._episode_world.goal)
        return (self._route_length(pose) / (robot.max_speed * self.dt)
                + abs(eta) / (robot.max_yaw_rate * self.dt))

    def _observation(self, obs) -> dict[str, np.ndarray]:
        xmin, ymin, xmax, ymax = self.world.bounds
        pose = self._odometry.pose if self._odometry is not None else obs.pose
        x = min(max(float(pose.x), xmin), xmax)
        y = min(max(float(pose.y), ymin), ymax)
        seen = Pose(x, y, wrap_angle(float(pose.theta)))
        goal = self._episode_world.goal
        rho, alpha, eta = pose_errors(seen, goal)
        limit = self.robot.max_wheel_speed
        wheels = np.clip(np.asarray(self._sim.physics.wheel_speed, dtype=np.float64), -limit, limit)
        out = {
            "pose": np.array(seen, dtype=np.float32),
            "goal": np.array(goal, dtype=np.float32),
            "goal_error": np.array([min(rho, self._diagonal), alpha, eta], dtype=np.float32),
            "wheel_speeds": wheels.astype(np.float32),
        }
        if self._range_count:
            readings = obs.ir if self.ranges == "ir" else obs.lidar
            out["ranges"] = np.clip(np.asarray(readings, dtype=np.float64), 0.0, self._range_max).astype(np.float32)
        for key in ("pose", "goal", "goal_error"):
            np.clip(out[key], self.observation_space[key].low, self.observation_space[key].high, out=out[key])
        return out

    def _info(self, obs, bumped: bool, success: bool) -> dict[str, Any]:
        pose = self._sim.true_pose
        goal = self._episode_world.goal
        rho, _, eta = pose_errors(pose, goal)
        return {
            "t": float(obs.t),
            "true_pose": np.array([pose.x, pose.y, wrap_angle(pose.theta)], dtype=np.float64),
            "distance": float(self._route_length(pose)),
            "rho": float(rho),
            "eta": float(eta),
            "bumped": bool(bumped),
            "is_success": bool(success),
        }
