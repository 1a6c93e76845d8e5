"""Off-screen rendering with matplotlib's Agg canvas: frames, videos, run summaries, plan figures.

Importing this package is cheap: matplotlib is only imported when one of these is first used.

    from sandbox.render import FrameRenderer, render_video, save_summary_figure
    render_video(world, run, "renders/cluttered.mp4", fps=30, speedup=2.0)
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "FrameRenderer": "frame",
    "draw_world": "frame",
    "draw_plan": "frame",
    "COLORS": "frame",
    "render_video": "video",
    "save_frames_png": "video",
    "iter_frames": "video",
    "frame_times": "video",
    "frame_count": "video",
    "render_html5_video": "video",
    "Html5Video": "video",
    "save_summary_figure": "summary",
    "summary_figure": "summary",
    "summary_png_bytes": "summary",
    "save_plan_figure": "plan",
    "plan_figure": "plan",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'sandbox.render' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
