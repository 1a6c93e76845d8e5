"""sandbox: a 2D physics teaching sandbox for differential-drive mobile robots.

The pieces, in the order data flows through them: ``world`` (world files → World),
``physics``/``sim`` (the pymunk world and its fixed-step loop → Trajectory), ``controllers``
(pure controllers: observation in, wheel speeds out), ``planning`` (OMPL), ``render``
(off-screen matplotlib) and ``grading`` (isolated, deterministic auto-grading).
"""

__version__ = "0.1.0"

from .geometry import Pose, wrap_angle
from .robots import PRESETS, Robot, get_robot
from .world import World, WorldError, load_world

__all__ = ["Pose", "PRESETS", "Robot", "World", "WorldError", "get_robot", "load_world", "wrap_angle"]
