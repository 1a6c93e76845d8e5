"""``sandbox/ObstacleCourse-v0``: reach the goal of an obstacle course."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..geometry import Pose, wrap_angle
from ..world import World
from .base import _SandboxEnv

__all__ = ["ObstacleCourseEnv"]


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
