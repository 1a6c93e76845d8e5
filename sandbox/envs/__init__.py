"""Gymnasium environments over the sandbox physics: ``sandbox/GoToPose-v0`` and ``sandbox/ObstacleCourse-v0``.

``import sandbox.envs`` registers both ids (:func:`register_envs`); ``gymnasium.make`` can also
import the package itself: ``gymnasium.make("sandbox.envs:sandbox/GoToPose-v0")``. This is the
only part of the sandbox that imports Gymnasium: :mod:`.base` (what both share), :mod:`.go_to_pose`,
:mod:`.obstacle_course` and :mod:`.distance` (the geodesic reward).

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

import gymnasium as gym

from .base import EnvError, render_frame
from .distance import DistanceField
from .go_to_pose import GoToPoseEnv
from .obstacle_course import ObstacleCourseEnv

__all__ = ["ENV_IDS", "DistanceField", "EnvError", "GoToPoseEnv", "ObstacleCourseEnv", "register_envs", "render_frame"]

#: The registered ids and their entry points.
ENV_IDS: dict[str, str] = {
    "sandbox/GoToPose-v0": "sandbox.envs:GoToPoseEnv",
    "sandbox/ObstacleCourse-v0": "sandbox.envs:ObstacleCourseEnv",
}


def register_envs() -> None:
    """Register the sandbox environments with Gymnasium (done on ``import sandbox.envs``; idempotent).

    No ``max_episode_steps`` is registered: each environment truncates itself when the simulated
    time reaches its world's ``time_limit``, whatever world it is given.
    """
    for env_id, entry_point in ENV_IDS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=entry_point)


register_envs()
