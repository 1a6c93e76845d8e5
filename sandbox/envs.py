"""Gymnasium environments over the sandbox physics: ``sandbox/GoToPose-v0`` and ``sandbox/ObstacleCourse-v0``.

``import sandbox.envs`` registers both ids (:func:`register_envs`); ``gymnasium.make`` can also
import the module itself: ``gymnasium.make("sandbox.envs:sandbox/GoToPose-v0")``. This is the
only module of the package that imports Gymnasium.

Both environments drive one differential-drive robot in the same pymunk physics, the same
:class:`~sandbox.sim.Simulation` loop and the same worlds as the rest of the sandbox: one
``step`` is one control period (1/``control_hz`` of the world, 0.05 s by default). The physics
is deterministic, so ``reset(seed=s)`` followed by the same actions gives the same observations,
bit for bit.

    >>> import gymnasium as gym, sandbox.envs
    >>> env = gym.make("sandbox/GoToPose-v0")
    >>> obs, info = env.reset(seed=1)
    >>> sorted(obs)
    ['goal', 'goal_error', 'pose', 'ranges', 'wheel_speeds']
"""

from __future__ import annotations

import heapq
import math
from dataclasses import replace
from pathlib import Path
from typing import Any, Sequence

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from . import contracts
from .controllers.odometry import Odometry
from .errors import InputError
from .geometry import Pose, wrap_angle
from .kinematics import pose_errors
from .robots import get_robot
from .runner import goal_reached
from .sim import Simulation
from .trajectory import Trajectory
from .world import WORLDS_DIR, World, load_world

__all__ = ["ENV_IDS", "DistanceField", "GoToPoseEnv", "ObstacleCourseEnv", "register_envs", "render_frame"]

#: The registered ids and their entry points.
ENV_IDS: dict[str, str] = {
    "sandbox/GoToPose-v0": "sandbox.envs:GoToPoseEnv",
    "sandbox/ObstacleCourse-v0": "sandbox.envs:ObstacleCourseEnv",
}

_PI = np.float32(math.pi)


def register_envs() -> None:
    """Register the sandbox environments with Gymnasium (done on ``import sandbox.envs``; idempotent).

    No ``max_episode_steps`` is registered: each environment truncates itself when the simulated
    time reaches its world's ``time_limit``, whatever world it is given.
    """
    for env_id, entry_point in ENV_IDS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=entry_point)


# --- geodesic distance ----------------------------------------------------------------------------


class DistanceField:
    """Length [m] of the shortest obstacle-free route from any point to a goal.

    The arena is cut into square-ish cells (about 20 000, at least 5 mm); a cell is passable when
    its centre is at least ``radius`` − half a cell from every static obstacle and wall (movable
    boxes are ignored); an 8-connected Dijkstra from the goal gives each cell its route length.
    A point's value is the least of (cell value + straight distance to that cell's centre) over
    the 4×4 nearest cells, and the straight distance within three cells of the goal, so it is
    never below the straight-line distance and equals it near the goal. Where no passable cell is
    near (or the goal is cut off), the straight-line distance is returned.
    """

    def __init__(self, world: World, goal: Sequence[float], radius: float, cells: int = 20_000):
        xmin, ymin, xmax, ymax = world.bounds
        w, h = world.size
        cell = max(0.005, math.sqrt(w * h / cells))
        nx, ny = max(2, math.ceil(w / cell)), max(2, math.ceil(h / cell))
        self.hx, self.hy = w / nx, h / ny
        self.origin = (xmin, ymin)
        self.shape = (ny, nx)
        self.goal = (float(goal[0]), float(goal[1]))
        self.near = 3.0 * max(self.hx, self.hy)
        xs = xmin + (np.arange(nx) + 0.5) * self.hx
        ys = ymin + (np.arange(ny) + 0.5) * self.hy
        self.xs, self.ys = xs.tolist(), ys.tolist()
        gx, gy = np.meshgrid(xs, ys)
        centres = np.column_stack([gx.ravel(), gy.ravel()])
        clear = world.clearance(centres, include_movable=False)
        passable = (clear >= radius - 0.5 * max(self.hx, self.hy)).tolist()
        dist = [math.inf] * (nx * ny)
        d_goal = np.hypot(centres[:, 0] - self.goal[0], centres[:, 1] - self.goal[1])
        heap = [(float(d_goal[i]), int(i)) for i in np.flatnonzero(d_goal <= self.near) if passable[i]]
        for d, i in heap:
            dist[i] = d
        heapq.heapify(heap)
        diag = math.hypot(self.hx, self.hy)
        steps = [(-1, -1, diag), (-1, 0, self.hy), (-1, 1, diag), (0, -1, self.hx),
                 (0, 1, self.hx), (1, -1, diag), (1, 0, self.hy), (1, 1, diag)]
        pop, push = heapq.heappop, heapq.heappush
        while heap:
            d, i = pop(heap)
            if d > dist[i]:
                continue
            r, c = divmod(i, nx)
            for dr, dc, cost in steps:
                rr, cc = r + dr, c + dc
                if 0 <= rr < ny and 0 <= cc < nx:
                    j = rr * nx + cc
                    nd = d + cost
                    if passable[j] and nd < dist[j]:
                        dist[j] = nd
                        push(heap, (nd, j))
        self.dist = dist

    def __call__(self, x: float, y: float) -> float:
        """Route length [m] from (x, y) to the goal."""
        gx, gy = self.goal
        rho = math.hypot(x - gx, y - gy)
        ny, nx = self.shape
        c0 = math.floor((x - self.origin[0]) / self.hx - 0.5)
        r0 = math.floor((y - self.origin[1]) / self.hy - 0.5)
        best = rho if rho <= self.near else math.inf
        dist, xs, ys = self.dist, self.xs, self.ys
        for r in range(max(0, r0 - 1), min(ny, r0 + 3)):
            for c in range(max(0, c0 - 1), min(nx, c0 + 3)):
                d = dist[r * nx + c]
                if d < best:
                    best = min(best, d + math.hypot(x - xs[c], y - ys[r]))
        return best if math.isfinite(best) else rho


# --- rendering --------------------------------------------------------------------------------------


def _frame_renderer_class():
    """The project's off-screen renderer class, or None while it is not available."""
    try:
        from .render import FrameRenderer  # type: ignore[attr-defined]
    except ImportError:
        try:
            from .render.frame import FrameRenderer  # type: ignore[attr-defined]
        except ImportError:
            return None
    return FrameRenderer


def render_frame(world: World, trajectory: Trajectory, size: tuple[int, int] = (480, 360)) -> np.ndarray:
    """The last row of ``trajectory`` drawn over ``world``: an (H, W, 3) uint8 image.

    Uses a new :class:`sandbox.render.FrameRenderer` per call (the environments' ``render()``
    keeps one instead); while that is not importable, a plain raster of the arena, the
    obstacles, the goal and the robot.
    """
    renderer_class = _frame_renderer_class()
    if renderer_class is None:
        return _plain_frame(world, trajectory, size)
    renderer = renderer_class(world, trajectory, size=tuple(size))
    try:
        return np.ascontiguousarray(renderer.frame(len(trajectory) - 1), dtype=np.uint8)
    finally:
        close = getattr(renderer, "close", None)
        if close is not None:
            close()


def _plain_frame(world: World, trajectory: Trajectory, size: tuple[int, int]) -> np.ndarray:
    """A dependency-free raster: floor, obstacles (dark), goal (magenta), robot (orange)."""
    width, height = int(size[0]), int(size[1])
    xmin, ymin, xmax, ymax = world.bounds
    scale = min(width / (xmax - xmin), height / (ymax - ymin))
    cx, cy = (xmin + xmax) / 2, (ymin + ymax) / 2
    px = (np.arange(width) + 0.5 - width / 2) / scale + cx
    py = (height / 2 - np.arange(height) - 0.5) / scale + cy
    gx, gy = np.meshgrid(px, py)
    points = np.column_stack([gx.ravel(), gy.ravel()])
    image = np.full((height * width, 3), 255, dtype=np.uint8)
    inside = (points[:, 0] >= xmin) & (points[:, 0] <= xmax) & (points[:, 1] >= ymin) & (points[:, 1] <= ymax)
    image[inside] = (251, 250, 246)
    image[inside & (world.clearance(points, include_movable=True) < 0)] = (95, 107, 117)
    radius = world.robot.radius
    goal = world.goal
    x, y, theta = (float(v) for v in trajectory.pose[-1])
    near_goal = np.hypot(points[:, 0] - goal.x, points[:, 1] - goal.y) <= 0.4 * radius
    image[near_goal] = (194, 24, 91)
    body = np.hypot(points[:, 0] - x, points[:, 1] - y) <= radius
    image[body] = (232, 89, 12)
    ahead = (points[:, 0] - x) * math.cos(theta) + (points[:, 1] - y) * math.sin(theta)
    side = -(points[:, 0] - x) * math.sin(theta) + (points[:, 1] - y) * math.cos(theta)
    image[body & (ahead > 0.2 * radius) & (np.abs(side) < max(0.12 * radius, 1.0 / scale))] = (255, 255, 255)
    return image.reshape(height, width, 3)


# --- the environments -----------------------------------------------------------------------------


class EnvError(InputError):
    """An environment option or action that cannot be used (a ValueError, as Gymnasium expects)."""


def _as_world(world: str | Path | World) -> World:
    """A World, a built-in world's name, a world file, or a ROS map YAML (a path or a name in worlds/)."""
    if isinstance(world, World):
        return world
    from .rosmap import is_ros_map, load_ros_map

    path = Path(world)
    if is_ros_map(path):
        return load_ros_map(path)
    if not path.suffix and not (WORLDS_DIR / f"{world}.toml").exists() and (WORLDS_DIR / f"{world}.yaml").exists():
        return load_ros_map(WORLDS_DIR / f"{world}.yaml")
    return load_world(world)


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
        xmin, ymin, xmax, ymax = self.world.bounds
        if not (xmin <= pose.x <= xmax and ymin <= pose.y <= ymax):
            raise EnvError(f"{label}: expected a position inside the bounds {list(self.world.bounds)}, got ({pose.x:g}, {pose.y:g})")
        clearance = float(self.world.clearance([(pose.x, pose.y)])[0])
        if clearance < self.robot.radius:
            raise EnvError(f"{label}: expected the robot's footprint (radius {self.robot.radius:g} m) clear of "
                             f"obstacles, at ({pose.x:g}, {pose.y:g}) the clearance is {clearance:.3f} m")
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
            renderer_class = _frame_renderer_class()
            if renderer_class is None:
                return _plain_frame(self._episode_world, trajectory, self.render_size)
            self._renderer = renderer_class(self._episode_world, trajectory, size=self.render_size)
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


class GoToPoseEnv(_SandboxEnv):
    """
    ## Description

    Drive a differential-drive robot (an e-puck by default) from a random start pose to a random
    goal pose — position *and* heading — in an open arena, the go-to-pose problem of the
    kinematics lecture, in the sandbox's pymunk physics: the wheels are friction-limited, the
    motors have a speed and an acceleration limit, and the walls are solid. One step is one
    control period of the world (0.05 s at the default 20 Hz; the physics runs 10 substeps).

    ## Action Space

    A `Box(-φ̇_max, φ̇_max, (2,), float32)`: the wheel speeds (φ̇_L, φ̇_R) [rad/s] the motors are
    driven to, within the robot's limit φ̇_max (6.28 rad/s for the e-puck). Values outside the box
    are clipped; the motors reach a new speed within their acceleration limit.

    ## Observation Space

    A `Dict` of float32 `Box`es:

    | Key            | Shape | Observation                                                     | Min                | Max                |
    |----------------|-------|-----------------------------------------------------------------|--------------------|--------------------|
    | `pose`         | (3,)  | x [m], y [m], θ [rad] of the robot (true, or odometry estimate) | xmin, ymin, −π     | xmax, ymax, π      |
    | `goal`         | (3,)  | x [m], y [m], θ [rad] of the goal                               | xmin, ymin, −π     | xmax, ymax, π      |
    | `goal_error`   | (3,)  | ρ [m], α [rad], η [rad] from `pose` to `goal` (the lecture's)   | 0, −π, −π          | arena diagonal, π, π |
    | `wheel_speeds` | (2,)  | the motors' wheel speeds (φ̇_L, φ̇_R) [rad/s] now                 | −φ̇_max             | φ̇_max              |
    | `ranges`       | (n,)  | range readings [m] of the IR ring (n = 8 on the e-puck)         | 0                  | sensor range       |

    ρ is the distance to the goal, α the bearing of the goal from the robot's heading, η the
    heading error (both wrapped to (−π, π]). With `observe="odometry"` the `pose` is the robot's
    dead-reckoning estimate from its (optionally noisy) wheel encoders, clipped to the arena, and
    `goal_error` is measured from it. `ranges` is absent for a robot without IR sensors (the
    TurtleBot3) or with `ranges="none"`; `ranges="lidar"` gives the lidar ring instead. For a
    flat vector, wrap the environment in `gymnasium.wrappers.FlattenObservation`.

    ## Rewards

    A potential-based progress term plus penalties and a bonus. With the *cost to go*

        c = ρ / (v_max·Δt) + |η| / (ω_max·Δt)

    (the control steps still needed at top speed v_max = r·φ̇_max and top spin rate
    ω_max = 2r·φ̇_max/d, measured on the true pose), each step gives

        reward = (c_before − c_after) − 0.01 − 1·[bumped] + 10·[success]

    so driving straight at the goal at top speed earns about +1 per step, a step into an
    obstacle or wall costs 1, and arriving earns 10. The constants are the arguments
    `step_penalty`, `collision_penalty` and `success_reward`; `distance="geodesic"` measures ρ
    along the shortest obstacle-free route instead (see :class:`DistanceField`).

    ## Starting State

    The start and goal poses are drawn uniformly from the env's `np_random`: positions anywhere
    in the arena at least the robot radius + `clearance` (5 cm) from every wall and obstacle and
    at least `min_goal_distance` (0.3 m) apart, headings uniform in [−π, π). The robot is at rest.
    `reset(options={"start": (x, y, θ), "goal": (x, y, θ)})` fixes either (metres, radians; an
    (x, y) pair gets a random heading).

    ## Episode End

    1. Termination: the true pose is within `position_tolerance` of the goal position and
       `heading_tolerance` of its heading (the world's: 1 cm and 0.05 rad by default).
    2. Termination: the robot bumped into an obstacle or wall, only with `terminate_on_collision=True`.
    3. Truncation: the simulated time reaches the world's `time_limit` (60 s = 1200 steps on
       "empty"); `env.unwrapped.max_episode_steps` holds the count.

    `info` holds `t` [s], `true_pose`, `distance` [m] (the ρ of the reward), `rho`, `eta`,
    `bumped` and `is_success`.

    ## Arguments

    ```python
    >>> import gymnasium as gym, sandbox.envs
    >>> env = gym.make("sandbox/GoToPose-v0", world="empty", robot="e-puck", render_mode="rgb_array")
    >>> obs, info = env.reset(seed=42, options={"goal": (1.0, 1.0, 0.0)})
    >>> obs["goal"]
    array([1., 1., 0.], dtype=float32)
    >>> env.unwrapped.max_episode_steps
    1200

    ```

    | Parameter                | Type           | Default       | Description                                                       |
    |--------------------------|----------------|---------------|-------------------------------------------------------------------|
    | `world`                  | str or World   | `"empty"`     | a built-in world's name, a world file, a ROS map YAML, or a `World` |
    | `robot`                  | str or None    | the world's   | a robot preset; the world is fitted to a larger robot             |
    | `observe`                | str            | `"pose"`      | `"pose"` (true pose) or `"odometry"` (encoder dead reckoning)     |
    | `ranges`                 | str            | `"ir"`        | `"ir"`, `"lidar"` or `"none"`                                     |
    | `distance`               | str            | `"euclidean"` | ρ of the reward: `"euclidean"` or `"geodesic"`                    |
    | `min_goal_distance`      | float          | `0.3`         | [m] between the random start and goal                             |
    | `clearance`              | float          | `0.05`        | [m] beyond the robot radius around random poses                   |
    | `position_tolerance`     | float or None  | the world's   | [m] success distance                                              |
    | `heading_tolerance`      | float or None  | the world's   | [rad] success heading error                                       |
    | `encoder_noise`          | float or None  | the world's   | std of the encoder random walk [ticks per step]                   |
    | `step_penalty`           | float          | `0.01`        | subtracted every step                                             |
    | `collision_penalty`      | float          | `1.0`         | subtracted for a step with a bump                                 |
    | `success_reward`         | float          | `10.0`        | added on arrival                                                  |
    | `terminate_on_collision` | bool           | `False`       | end the episode at the first bump                                 |
    | `render_mode`            | str or None    | `None`        | `"rgb_array"`: `render()` returns an (H, W, 3) uint8 frame        |
    | `render_size`            | (int, int)     | `(480, 360)`  | frame width and height [px]                                       |

    ## Version History

    * v0: Initial version.
    """

    def __init__(
        self,
        world: str | Path | World = "empty",
        robot: str | None = None,
        render_mode: str | None = None,
        *,
        min_goal_distance: float = 0.3,
        clearance: float = 0.05,
        **kwargs: Any,
    ):
        super().__init__(world, robot=robot, render_mode=render_mode, **kwargs)
        self.min_goal_distance = float(min_goal_distance)
        self.clearance = float(clearance)

    def _random_pose(self, keep: float, away_from: Pose | None) -> Pose:
        xmin, ymin, xmax, ymax = self.world.bounds
        rng = self.np_random
        for _ in range(1000):
            x = float(rng.uniform(xmin + keep, xmax - keep)) if xmax - xmin > 2 * keep else (xmin + xmax) / 2
            y = float(rng.uniform(ymin + keep, ymax - keep)) if ymax - ymin > 2 * keep else (ymin + ymax) / 2
            theta = float(rng.uniform(-math.pi, math.pi))
            if float(self.world.clearance([(x, y)])[0]) < keep:
                continue
            if away_from is not None and math.hypot(x - away_from.x, y - away_from.y) < self.min_goal_distance:
                continue
            return Pose(x, y, theta)
        raise RuntimeError(f"could not place a random pose in '{self.world.name}' with {keep:g} m clearance "
                           f"(and {self.min_goal_distance:g} m between start and goal); lower clearance or min_goal_distance")

    def _initial_poses(self, options: dict) -> tuple[Pose, Pose]:
        keep = self.robot.radius + self.clearance
        start = options.get("start") or self._random_pose(keep, options.get("goal"))
        goal = options.get("goal") or self._random_pose(keep, start)
        return start, goal


class ObstacleCourseEnv(_SandboxEnv):
    """
    ## Description

    Drive a differential-drive robot through one of the sandbox's built-in obstacle courses
    (`"cluttered"`, `"corridor"`, `"doorway"`, `"maze"`, `"parking"`, `"push"`, `"slalom"`, …, any
    world file, or a ROS map such as `"rosmap_demo"`) from the course's start to its goal pose,
    seeing the obstacles through a lidar ring, in the sandbox's pymunk physics. Walls and obstacles are solid; the boxes of
    `"push"` can be pushed. One step is one control period (0.05 s at 20 Hz).

    ## Action Space

    A `Box(-φ̇_max, φ̇_max, (2,), float32)`: the wheel speeds (φ̇_L, φ̇_R) [rad/s] the motors are
    driven to (φ̇_max = 6.28 rad/s for the e-puck); values outside are clipped.

    ## Observation Space

    A `Dict` of float32 `Box`es:

    | Key            | Shape | Observation                                                      | Min            | Max                  |
    |----------------|-------|------------------------------------------------------------------|----------------|----------------------|
    | `pose`         | (3,)  | x [m], y [m], θ [rad] of the robot (true, or odometry estimate)  | xmin, ymin, −π | xmax, ymax, π        |
    | `goal`         | (3,)  | x [m], y [m], θ [rad] of the course's goal                       | xmin, ymin, −π | xmax, ymax, π        |
    | `goal_error`   | (3,)  | ρ [m], α [rad], η [rad] from `pose` to `goal` (straight line)    | 0, −π, −π      | arena diagonal, π, π |
    | `wheel_speeds` | (2,)  | the motors' wheel speeds (φ̇_L, φ̇_R) [rad/s] now                  | −φ̇_max         | φ̇_max                |
    | `ranges`       | (n,)  | lidar ranges [m], n beams evenly spaced counter-clockwise from straight ahead (36 on the e-puck) | 0 | lidar range (2 m) |

    `observe="odometry"` and `ranges="ir"`/`"none"` work as in `GoToPoseEnv`.

    ## Rewards

    As in `GoToPoseEnv`, with ρ measured along the shortest obstacle-free route to the goal
    (`distance="geodesic"`, the default here, so that progress around a wall counts as progress):

        reward = (c_before − c_after) − 0.01 − 1·[bumped] + 10·[success],
        c = route / (v_max·Δt) + |η| / (ω_max·Δt)

    ## Starting State

    The course's start pose, displaced uniformly by up to `start_noise[0]` (2 cm) in x and y and
    `start_noise[1]` (0.1 rad) in heading, drawn from the env's `np_random` (a displacement that
    would touch an obstacle is drawn again). `reset(options={"start": ..., "goal": ...})`
    overrides either pose (metres, radians).

    ## Episode End

    1. Termination: the true pose is within the course's position and heading tolerances of the goal.
    2. Termination: a bump, only with `terminate_on_collision=True`.
    3. Truncation: the simulated time reaches the course's `time_limit` (120 s = 2400 steps on
       "cluttered"); `env.unwrapped.max_episode_steps` holds the count.

    `info` as in `GoToPoseEnv`.

    ## Arguments

    ```python
    >>> import gymnasium as gym, sandbox.envs
    >>> env = gym.make("sandbox/ObstacleCourse-v0", course="maze", render_mode="rgb_array")
    >>> env.observation_space["ranges"].shape
    (36,)

    ```

    | Parameter     | Type            | Default         | Description                                              |
    |---------------|-----------------|-----------------|----------------------------------------------------------|
    | `course`      | str or World    | `"cluttered"`   | a built-in world's name, a world file, a ROS map YAML (`"rosmap_demo"`), or a `World` |
    | `start_noise` | (float, float)  | `(0.02, 0.1)`   | [m], [rad] random displacement of the start              |
    | `ranges`      | str             | `"lidar"`       | `"lidar"`, `"ir"` or `"none"`                            |
    | `distance`    | str             | `"geodesic"`    | ρ of the reward: `"geodesic"` or `"euclidean"`           |

    and `robot`, `observe`, `position_tolerance`, `heading_tolerance`, `encoder_noise`,
    `step_penalty`, `collision_penalty`, `success_reward`, `terminate_on_collision`,
    `render_mode`, `render_size` as in `GoToPoseEnv`.

    ## Version History

    * v0: Initial version.
    """

    _default_ranges = "lidar"
    _default_distance = "geodesic"

    def __init__(
        self,
        course: str | Path | World = "cluttered",
        robot: str | None = None,
        render_mode: str | None = None,
        *,
        start_noise: tuple[float, float] = (0.02, 0.1),
        **kwargs: Any,
    ):
        super().__init__(course, robot=robot, render_mode=render_mode, **kwargs)
        self.start_noise = (float(start_noise[0]), float(start_noise[1]))

    def _initial_poses(self, options: dict) -> tuple[Pose, Pose]:
        goal = options.get("goal") or self.world.goal
        if "start" in options:
            return options["start"], goal
        base = self.world.start
        dxy, dtheta = self.start_noise
        rng = self.np_random
        if dxy <= 0 and dtheta <= 0:
            return base, goal
        xmin, ymin, xmax, ymax = self.world.bounds
        for _ in range(100):
            x = base.x + float(rng.uniform(-dxy, dxy))
            y = base.y + float(rng.uniform(-dxy, dxy))
            theta = wrap_angle(base.theta + float(rng.uniform(-dtheta, dtheta)))
            if xmin <= x <= xmax and ymin <= y <= ymax and float(self.world.clearance([(x, y)])[0]) >= self.robot.radius:
                return Pose(x, y, theta), goal
        return base, goal


register_envs()
