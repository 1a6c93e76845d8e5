"""A planning result over its world: the path, the waypoints with the robot's footprint at each,
and the planner's verdict. The result needs only the attributes ``path`` (N×2 [m]),
``waypoints`` (tuple of Pose), ``solved``, ``planner``, ``length`` [m] and ``message``."""

from __future__ import annotations

import math
import textwrap
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .frame import COLORS, draw_plan, draw_world

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

    from ..world import World


__all__ = ["plan_figure", "save_plan_figure"]


def plan_figure(world: "World", plan_result: Any, *, width: float = 6.0, dpi: int = 100) -> "Figure":
    """The plan over the world as a ``Figure`` with an Agg canvas attached (no pyplot).

    ``width`` is the map's width [in] (less for tall worlds); the figure fits the world's aspect.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.collections import PatchCollection
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle

    ww, wh = world.size
    map_w = width if wh <= ww else width * ww / wh
    map_h = map_w * wh / ww
    left, right, top = 0.75, 0.25, 0.75  # [in]
    fig_w = map_w + left + right
    # the verdict's message under the legend, wrapped to the figure (about 0.56 em a character)
    message = str(getattr(plan_result, "message", "") or "")[:160]
    lines = textwrap.wrap(message, width=max(40, int((fig_w - left - 0.1) * 72 / (8 * 0.56)))) if message else []
    bottom = 0.95 + 0.14 * max(0, len(lines) - 1)
    fig_h = map_h + bottom + top
    fig = Figure(figsize=(fig_w, fig_h), dpi=dpi, facecolor="white")
    FigureCanvasAgg(fig)
    ax = fig.add_axes((left / fig_w, bottom / fig_h, map_w / fig_w, map_h / fig_h))
    draw_world(ax, world)
    path = getattr(plan_result, "path", None)
    path = np.asarray(path, dtype=float).reshape(-1, 2) if path is not None and len(path) else None
    waypoints = [tuple(w) for w in (getattr(plan_result, "waypoints", ()) or ())]
    wp = np.array([tuple(w)[:3] if len(w) >= 3 else (w[0], w[1], math.nan) for w in waypoints], dtype=float)
    wp = wp.reshape(-1, 3)
    radius = world.robot.radius
    if len(wp):  # the footprint at each waypoint: one collection, not a patch each (a third of the drawing)
        ax.add_collection(PatchCollection([Circle((x, y), radius) for x, y, _ in wp], facecolor=COLORS["path"],
                                          alpha=0.10, edgecolor=COLORS["path"], linewidth=0.6, zorder=1.8),
                          autolim=False)
    draw_plan(ax, path, wp)
    for axis in (ax.xaxis, ax.yaxis):  # only the ticks in view: matplotlib makes an object per tick it is given
        low, high = sorted(axis.get_view_interval())
        axis.set_ticks([t for t in axis.get_major_locator()() if low <= t <= high])
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.tick_params(labelsize=7)
    solved = bool(getattr(plan_result, "solved", False))
    planner = getattr(plan_result, "planner", "planner")
    length_text = _metres(getattr(plan_result, "length", None), "{:.3f} m", "length unknown")
    clearance = getattr(plan_result, "min_clearance", None)  # optional: beyond the footprint
    clearance_text = _metres(clearance, ", clearance {:.1f} mm beyond it", "", scale=1000.0)
    verdict = "solved" if solved else "NOT solved"
    x_text = left / fig_w
    fig.text(x_text, 1 - 0.3 / fig_h, f"{world.name} · {planner} — {verdict}", fontsize=12, fontweight="bold",
             color=COLORS["text"] if solved else COLORS["warn"], va="center")
    fig.text(x_text, 1 - 0.55 / fig_h, f"{length_text}, {len(wp)} waypoint(s), footprint radius {radius * 1000:.0f} mm{clearance_text}",
             fontsize=8.5, color=COLORS["muted"], va="center")
    if lines:
        fig.text(x_text, 0.06 / fig_h, "\n".join(lines), fontsize=8, color=COLORS["muted"], va="bottom")
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        ax.legend(handles, labels, loc="upper left", bbox_to_anchor=(0.0, -0.45 / map_h), ncol=4, fontsize=7, frameon=False)
    return fig


def _metres(value: Any, fmt: str, missing: str, scale: float = 1.0) -> str:
    try:
        v = float(value) * scale
    except (TypeError, ValueError):
        return missing
    return fmt.format(v) if math.isfinite(v) else missing


def save_plan_figure(world: "World", plan_result: Any, out_path: str | Path, *, dpi: int = 100) -> Path:
    """Write the plan figure (PNG, PDF or SVG by suffix) and return its path."""
    out_path = Path(out_path)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    fig = plan_figure(world, plan_result, dpi=dpi)
    metadata = {".pdf": {"CreationDate": None}, ".svg": {"Date": None}}.get(out_path.suffix.lower())
    fig.savefig(out_path, dpi=dpi, metadata=metadata)
    return out_path
