"""``sandbox/GoToPose-v0``: drive to a goal pose in an open arena."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from ..geometry import Pose
from ..world import World
from .base import _SandboxEnv

__all__ = ["GoToPoseEnv"]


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
