"""sandbox: a 2D physics teaching sandbox for differential-drive mobile robots.

The pieces, in the order data flows through them: ``world`` (world files → World),
``physics``/``sim`` (the pymunk world and its fixed-step loop → Trajectory), ``controllers``
(pure controllers: observation in, wheel speeds out), ``planning`` (OMPL), ``render``
(off-screen matplotlib), ``labs`` (the course's labs) and ``grading`` (isolated, deterministic
auto-grading).

The names below are the public API; each is imported when first used (PEP 562), so
``import sandbox`` (and ``sandbox --help``) loads neither numpy nor pymunk::

    from sandbox import load_world, Simulation, run_controller, plan, render_video
    world = load_world("maze")
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"

# name → the module that defines it (a module's own name: the module itself)
_EXPORTS = {
    "InputError": "errors",
    "Pose": "geometry", "wrap_angle": "geometry",
    "PRESETS": "robots", "Robot": "robots", "get_robot": "robots",
    "World": "world", "WorldError": "world", "load_world": "world", "list_worlds": "world",
    "load_ros_map": "rosmap",
    "Observation": "sim", "Simulation": "sim",
    "RunMeta": "trajectory", "Trajectory": "trajectory",
    "RunResult": "runner", "run_controller": "runner",
    "PlanningError": "planning", "plan": "planning",
    "plan_and_follow": "pipeline",
    "LabError": "labs", "check_lab": "labs", "load_lab": "labs", "run_lab": "labs",
    "render_video": "render", "save_summary_figure": "render",
    "labs": "labs", "render": "render", "grading": "grading", "controllers": "controllers",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'sandbox' has no attribute {name!r}")
    imported = importlib.import_module(f".{module}", __name__)
    value = imported if name == module else getattr(imported, name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
