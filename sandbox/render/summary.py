"""The run summary figure: the trajectory over the world and, beside it, the errors ρ, α, η and
the wheel speeds against their limits over time — the picture that shows why a run failed.

Contacts are shaded red, saturation orange, waypoint switches are dotted lines, and dots every
few seconds on the map match the time axes. Drawn with ``Figure`` + ``FigureCanvasAgg``.
"""

from __future__ import annotations

import io
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..world import WorldError, load_world
from .analysis import box_vertices, current_waypoints, error_series, reference_poses, run_plan, run_robot
from .frame import COLORS, draw_plan, draw_pose_marker, draw_world, left_normal

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from ..trajectory import Trajectory
    from ..world import World


__all__ = ["save_summary_figure", "summary_figure", "summary_png_bytes", "world_for"]


def world_for(trajectory: "Trajectory") -> "World | None":
    """The world of a run, from ``meta['world_source']`` (a path) or ``meta['world']`` (a name)."""
    meta = trajectory.meta or {}
    for key in ("world_source", "world"):
        value = meta.get(key)
        if isinstance(value, str) and value:
            try:
                return load_world(value).as_run(meta)
            except (WorldError, OSError, KeyError, ValueError):
                continue
    return None


def _spans(t: np.ndarray, mask: np.ndarray) -> list[tuple[float, float]]:
    """Time intervals [s] where ``mask`` holds (row k covers [t_k, t_{k+1}))."""
    if not mask.any():
        return []
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    t_end = np.append(t[1:], t[-1] + (t[-1] - t[-2] if len(t) > 1 else 0.05))
    return [(float(t[a]), float(t_end[b - 1])) for a, b in zip(starts, ends)]


def _shade(ax: "Axes", spans: list[tuple[float, float]], color: str, alpha: float) -> None:
    for a, b in spans:
        ax.axvspan(a, b, color=color, alpha=alpha, linewidth=0, zorder=0)


def _map(ax: "Axes", world: "World | None", trajectory: "Trajectory") -> None:
    """The trajectory over the world: plan, trail (slip highlighted), contacts, estimate, end pose."""
    pose = trajectory.pose
    if world is not None:
        robot = run_robot(world, trajectory)
        movable = [o for o in world.obstacles if o.movable]
        boxes = np.asarray(trajectory.boxes, dtype=float)
        pushed = bool(movable) and boxes.shape == (len(trajectory), len(movable), 3)
        draw_world(ax, world, robot=robot, movable=not pushed, goal=_aims(trajectory))
        if pushed:
            _boxes(ax, movable, boxes)
        path, waypoints = run_plan(world, trajectory)
        draw_plan(ax, path, waypoints)
        radius = robot.radius
    else:
        radius = 0.035
        ax.set_aspect("equal")
        ax.margins(0.08)
    est = trajectory.estimate
    if np.isfinite(est[:, :2]).any():
        ax.plot(est[:, 0], est[:, 1], color=COLORS["estimate"], linewidth=1.0, linestyle=(0, (2, 2)),
                label="pose estimate", zorder=3)
    ax.plot(pose[:, 0], pose[:, 1], color=COLORS["trail"], linewidth=1.8, label="driven", zorder=4,
            solid_capstyle="round")
    slip = trajectory.slip.any(axis=1)
    if slip.any():
        sx = np.where(slip, pose[:, 0], np.nan)
        sy = np.where(slip, pose[:, 1], np.nan)
        ax.plot(sx, sy, color=COLORS["slip"], linewidth=3.0, label="wheel slip", zorder=4.5)
    bumped = trajectory.bumped.astype(bool)
    if bumped.any():
        bumped = _sparse_rows(pose, bumped, radius)  # a push touches every tick: a mark per footprint radius
        ax.plot(pose[bumped, 0], pose[bumped, 1], linestyle="none", marker="x", color=COLORS["contact"],
                markersize=5, markeredgewidth=1.4, label="contact", zorder=5)
    t = trajectory.t
    if len(t) > 1 and trajectory.duration > 0:
        step = _nice_step(trajectory.duration / 8)
        marks = np.arange(math.ceil(t[0] / step) * step, t[-1] + 1e-9, step)
        idx = np.clip(np.searchsorted(t, marks), 0, len(t) - 1)
        ax.plot(pose[idx, 0], pose[idx, 1], linestyle="none", marker="o", markersize=3.2,
                color=COLORS["text"], zorder=5.5)
        spacing = 0.04 * float(np.hypot(*np.ptp(pose[:, :2], axis=0))) if len(pose) > 1 else 0.0
        last = None
        for m, i in zip(marks, idx):
            here = pose[i, :2]
            if last is not None and np.hypot(*(here - last)) < spacing:
                continue  # labels would overlap where the robot was slow
            last = here
            lx, ly = left_normal(pose[:, :2], int(i))  # to the right of the way driven: waypoint numbers sit left
            ax.annotate(f"{m:g} s", (pose[i, 0], pose[i, 1]), xytext=(-9 * lx, -9 * ly), textcoords="offset points",
                        ha="center", va="center", fontsize=6.5, color=COLORS["text"], zorder=6)
    end = trajectory.final_pose
    draw_pose_marker(ax, end, radius, COLORS["robot"], label="end", zorder=6)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.tick_params(labelsize=7)
    handles, labels = ax.get_legend_handles_labels()
    keep = {"boxes (start dashed, end filled)", "driven", "wheel slip", "contact", "pose estimate", "planned path", "waypoints", "start", "goal", "end"}
    pairs = [(_ring(h) if label in ("start", "goal", "end") else h, label) for h, label in zip(handles, labels) if label in keep]
    if pairs:
        ax.get_figure().legend(*zip(*pairs), loc="lower left", bbox_to_anchor=(0.05, 0.0), ncol=5, fontsize=7,
                               frameon=False)


def _sparse_rows(pose: np.ndarray, rows: np.ndarray, spacing: float) -> np.ndarray:
    """The rows of ``rows`` (a mask) at least ``spacing`` [m] apart along the way driven."""
    keep = np.zeros_like(rows)
    last = None
    for k in np.flatnonzero(rows):
        if last is None or math.hypot(*(pose[k, :2] - pose[last, :2])) >= spacing:
            keep[k] = True
            last = k
    return keep


def _ring(patch):
    """A legend handle that looks like the ring it names (a patch's own handle is a square)."""
    from matplotlib.lines import Line2D

    return Line2D([], [], linestyle="none", marker="o", markersize=8, markerfacecolor="none",
                  markeredgecolor=patch.get_edgecolor(), markeredgewidth=1.4)


def _aims(trajectory: "Trajectory") -> bool:
    """Whether the run drove to a target at all (an open-loop drive does not)."""
    return bool(np.isfinite(np.asarray(trajectory.target, dtype=float)[:, :2]).any())


def _boxes(ax: "Axes", movable: list, boxes: np.ndarray) -> None:
    """Pushed boxes: where they started (dashed outline), their centres' paths, where they ended."""
    from matplotlib.patches import Polygon

    for i, o in enumerate(movable):
        start = box_vertices(o.size, (o.center[0], o.center[1], o.angle))
        ax.add_patch(Polygon(start, closed=True, fill=False, edgecolor=COLORS["box_edge"], linewidth=0.8,
                             linestyle=(0, (2, 2)), zorder=1.0))
        ax.plot(boxes[:, i, 0], boxes[:, i, 1], color=COLORS["box_edge"], linewidth=0.8, linestyle=":", zorder=1.1)
        ax.add_patch(Polygon(box_vertices(o.size, boxes[-1, i]), closed=True, facecolor=COLORS["box"],
                             edgecolor=COLORS["box_edge"], linewidth=0.8, zorder=1.2,
                             label="boxes (start dashed, end filled)" if i == 0 else None))


def _nice_step(x: float) -> float:
    """1, 2 or 5 × a power of ten, at least ``x``."""
    if x <= 0:
        return 1.0
    p = 10 ** math.floor(math.log10(x))
    return next(m * p for m in (1, 2, 5, 10) if m * p >= x)


def summary_figure(world: "World | None", trajectory: "Trajectory", *, figsize: tuple[float, float] = (12.0, 6.6),
                   dpi: int = 100) -> "Figure":
    """The run summary as a matplotlib ``Figure`` with an Agg canvas attached (no pyplot)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, dpi=dpi, facecolor="white")
    FigureCanvasAgg(fig)
    # the right margin holds the time plots' legends, so that none sits on the data
    grid = fig.add_gridspec(4, 2, width_ratios=(1.0, 1.15), left=0.06, right=0.865, top=0.90, bottom=0.13,
                            wspace=0.18, hspace=0.16)
    ax_map = fig.add_subplot(grid[:, 0])
    axes = [fig.add_subplot(grid[i, 1]) for i in range(4)]
    for ax in axes[1:]:
        ax.sharex(axes[0])
    _map(ax_map, world, trajectory)

    tr = trajectory
    t = tr.t
    robot = run_robot(world, tr) if world is not None else None
    aims = _aims(tr)
    tolerance = world.settings.position_tolerance if world is not None else 0.0
    if world is not None and aims:
        errors = error_series(world, tr)
        errors[errors[:, 0] <= tolerance, 1] = np.nan  # α means nothing once the position is reached
        to_target = np.isfinite(tr.target[:, :2]).all(axis=1)
        ref_note = "to the target" if to_target.all() else (
            "to the target\n(the goal where none)" if to_target.any() else "to the goal")
        ref = reference_poses(world, tr)
        errors[~np.isfinite(ref[:, 2]), 2] = np.nan
        goal_rho = np.hypot(tr.pose[:, 0] - world.goal.x, tr.pose[:, 1] - world.goal.y)
    else:
        errors = np.full((len(tr), 3), np.nan)
        ref_note, goal_rho = "(world unknown)", None
    bumped = _spans(t, tr.bumped.astype(bool))
    saturated = _spans(t, tr.saturated.any(axis=1))
    switches: list[float] = []
    if world is not None:
        _, waypoints = run_plan(world, tr)
        if len(waypoints):
            current = current_waypoints(tr, waypoints, world.goal, max(robot.radius, world.settings.position_tolerance))
            switches = [float(t[k]) for k in np.flatnonzero(np.diff(current)) + 1]

    if aims:
        _error_panels(axes[:3], world, t, errors, ref_note, goal_rho)
    else:
        _open_loop_panels(axes[:3], tr)
    ax = axes[3]
    limit = robot.max_wheel_speed if robot is not None else None
    for i, (side, color) in enumerate((("L", "#1f6fb4"), ("R", "#e8590c"))):
        ax.step(t, tr.requested[:, i], where="post", color=color, linewidth=0.9, linestyle=(0, (3, 1.5)),
                label=f"{side} requested")
        ax.step(t, tr.applied[:, i], where="post", color=color, linewidth=1.4, label=f"{side} applied")
    if limit is not None:
        for sign in (1, -1):
            ax.axhline(sign * limit, color=COLORS["warn"], linewidth=0.9, linestyle="--",
                       label="limit ±%.2f rad/s" % limit if sign > 0 else None)
        finite = np.abs(tr.requested[np.isfinite(tr.requested)])
        top = max(limit * 1.15, float(np.percentile(finite, 99)) * 1.05 if finite.size else 0.0)
        ax.set_ylim(-min(top, limit * 3), min(top, limit * 3))
    ax.set_ylabel("wheels [rad/s]")
    ax.set_xlabel("simulated time t [s]")
    from matplotlib.patches import Patch

    for ax in axes:
        _shade(ax, saturated, COLORS["slip"], 0.16)
        _shade(ax, bumped, COLORS["bump"], 0.22)
        for s in switches:
            ax.axvline(s, color=COLORS["muted"], linewidth=0.7, linestyle=":")
        ax.grid(True, color=COLORS["grid"], linewidth=0.6)
        ax.tick_params(labelsize=7)
        ax.yaxis.label.set_size(8)
        handles = ax.get_legend_handles_labels()[0]
        if ax is axes[-1]:
            handles += [Patch(color=COLORS["slip"], alpha=0.3, label="saturated"),
                        Patch(color=COLORS["bump"], alpha=0.35, label="contact")]
        ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0,
                  fontsize=6.5, frameon=False, handlelength=1.8)
        if ax is not axes[-1]:
            ax.tick_params(labelbottom=False)
    if len(t) > 1:
        axes[0].set_xlim(t[0], t[-1])

    outcome = (tr.meta or {}).get("outcome") or ("open loop (no goal)" if not aims else "no outcome recorded")
    name = world.name if world is not None else (tr.meta or {}).get("world", "unknown world")
    robot_name = robot.name if robot is not None else (tr.meta or {}).get("robot", "")
    fig.suptitle(f"{name} · {robot_name} — {outcome}", x=0.06, y=0.975, ha="left", fontsize=12, fontweight="bold")
    final = errors[-1] if len(errors) else (math.nan,) * 3

    def num(v: float, fmt: str) -> str:
        return format(v, fmt) if math.isfinite(v) else "—"

    stats = (f"{tr.duration:.2f} s, {tr.path_length:.2f} m driven, {tr.collision_count} contact episode(s), "
             f"saturated {tr.saturation_time():.2f} s; ")
    if aims:
        stats += (f"final ρ = {num(final[0], '.3f')} m, "
                  + (f"α = {num(final[1], '+.2f')} rad, " if math.isfinite(final[1]) else "")  # α: not at the goal
                  + f"η = {num(final[2], '+.2f')} rad")
    else:
        stats += f"final pose {tr.final_pose}"
        drift = _drift(tr)
        if np.isfinite(drift).any():
            stats += f", odometry drift {drift[-1] * 1000:.1f} mm at the end"
    fig.text(0.06, 0.935, stats, ha="left", fontsize=8.5, color=COLORS["muted"])
    return fig


def _drift(tr: "Trajectory") -> np.ndarray:
    """Distance [m] from the controller's pose estimate to the true pose, per row (NaN without one)."""
    est = np.asarray(tr.estimate, dtype=float)
    return np.hypot(est[:, 0] - tr.pose[:, 0], est[:, 1] - tr.pose[:, 1])


def _open_loop_panels(axes: list, tr: "Trajectory") -> None:
    """A run that aims at nothing: the odometry drift (or the distance driven), heading and speeds."""
    t = tr.t
    drift = _drift(tr)
    ax = axes[0]
    if np.isfinite(drift).any():
        ax.plot(t, drift * 1000, color=COLORS["estimate"], linewidth=1.4, label="estimate to true pose")
        ax.set_ylabel("odometry drift [mm]")
    else:
        steps = np.hypot(*np.diff(tr.pose[:, :2], axis=0).T)
        ax.plot(t, np.concatenate([[0.0], np.cumsum(steps)]), color=COLORS["trail"], linewidth=1.4, label="driven")
        ax.set_ylabel("distance [m]")
    ax.set_ylim(bottom=0)
    ax = axes[1]
    ax.plot(t, tr.pose[:, 2], color=COLORS["path"], linewidth=1.3, label="θ true")
    est = np.asarray(tr.estimate, dtype=float)[:, 2]
    if np.isfinite(est).any():
        ax.plot(t, est, color=COLORS["estimate"], linewidth=1.0, linestyle=(0, (2, 2)), label="θ estimate")
    ax.set_ylim(-math.pi * 1.08, math.pi * 1.08)
    ax.set_yticks([-math.pi, -math.pi / 2, 0, math.pi / 2, math.pi], ["−π", "−π/2", "0", "π/2", "π"])
    ax.set_ylabel("heading θ [rad]")
    ax = axes[2]
    if len(t) > 1:
        dt = np.diff(t)
        v = np.hypot(*np.diff(tr.pose[:, :2], axis=0).T) / dt
        w = np.diff(np.unwrap(tr.pose[:, 2])) / dt
        ax.step(t[:-1], v, where="post", color=COLORS["trail"], linewidth=1.3, label="speed [m/s]")
        ax.step(t[:-1], w, where="post", color=COLORS["goal"], linewidth=1.0, label="turn rate [rad/s]")
    ax.set_ylabel("v, ω")


def _error_panels(axes: list, world: "World", t: np.ndarray, errors: np.ndarray, ref_note: str,
                  goal_rho: np.ndarray | None) -> None:
    """ρ, α and η over time (α left out within the position tolerance)."""
    ax = axes[0]
    ax.plot(t, errors[:, 0], color=COLORS["trail"], linewidth=1.4, label="ρ " + ref_note)
    if goal_rho is not None and np.nanmax(np.abs(goal_rho - errors[:, 0]), initial=0.0) > 1e-6:
        ax.plot(t, goal_rho, color=COLORS["muted"], linewidth=1.0, linestyle=(0, (3, 2)), label="ρ to the goal")
    if world is not None:
        ax.axhline(world.settings.position_tolerance, color=COLORS["ok"], linewidth=0.8, linestyle=":",
                   label=f"tolerance {world.settings.position_tolerance * 1000:g} mm")
    ax.set_ylabel("ρ [m]")
    ax.set_ylim(bottom=0)
    for ax, col, name in ((axes[1], 1, "α"), (axes[2], 2, "η")):
        ax.plot(t, errors[:, col], color=COLORS["path"] if col == 1 else COLORS["goal"], linewidth=1.3,
                label="α\n(none where ρ ≤\ntolerance)" if col == 1 else name)
        ax.set_ylim(-math.pi * 1.08, math.pi * 1.08)
        ax.set_yticks([-math.pi, -math.pi / 2, 0, math.pi / 2, math.pi], ["−π", "−π/2", "0", "π/2", "π"])
        ax.set_ylabel(f"{name} [rad]")
        if col == 2 and world is not None:
            tol = world.settings.heading_tolerance
            ax.axhspan(-tol, tol, color=COLORS["ok"], alpha=0.15, linewidth=0)
        if not np.isfinite(errors[:, col]).any():
            ax.text(0.5, 0.5, "no heading to compare with (the target has none)" if col == 2 else "no data",
                    transform=ax.transAxes, ha="center", va="center", fontsize=8, color=COLORS["muted"])


def _metadata(suffix: str) -> dict[str, Any] | None:
    """No creation dates, so that saving the same run twice gives the same bytes."""
    return {".pdf": {"CreationDate": None}, ".svg": {"Date": None}}.get(suffix.lower())


def save_summary_figure(world: "World | None", trajectory: "Trajectory", out_path: str | Path, *,
                        dpi: int = 100) -> Path:
    """Write the run summary figure (PNG, PDF or SVG by suffix); ``world=None`` loads it from the metadata."""
    out_path = Path(out_path)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    fig = summary_figure(world if world is not None else world_for(trajectory), trajectory, dpi=dpi)
    fig.savefig(out_path, dpi=dpi, metadata=_metadata(out_path.suffix))
    return out_path


def summary_png_bytes(trajectory: "Trajectory", world: "World | None" = None, *, dpi: int = 72) -> bytes:
    """The summary figure as PNG bytes (Jupyter's ``Trajectory._repr_png_``)."""
    fig = summary_figure(world if world is not None else world_for(trajectory), trajectory, dpi=dpi)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()
