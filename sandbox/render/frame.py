"""Off-screen frames of a run: the world drawn once, then only what moves, per frame.

A :class:`FrameRenderer` draws the arena, obstacles, start, goal, planned path, waypoints and
the readout labels into a matplotlib Agg canvas once and caches the pixels. Each frame
restores that cache, draws what moves (trail tail, contacts, pushed boxes, target, pose
estimate, robot) as paths straight onto the Agg renderer, and writes the readout values from
a pre-rendered glyph atlas into the pixel buffer, so no per-frame ``Artist`` or ``Text`` is
laid out. The trail already driven is baked into the cached background in chunks of rows, so
its cost does not grow with time. Within a chunk only the boxes drawn over in the previous frame are
restored. For video, :meth:`FrameRenderer.frame_yuv420` keeps one I420 frame up to date by
converting, in one pass, only the rectangles that may have changed since the last one. For a live run
(an environment's ``render()``), :meth:`FrameRenderer.set_trajectory` shows the grown record
while keeping all of that.

Everything uses :class:`matplotlib.figure.Figure` with ``FigureCanvasAgg`` (never pyplot),
so it works headless and never touches the global backend. Output is deterministic: the
same world, trajectory and options give bit-identical frames, in any order of access.

The parts live in private modules, one job each: :mod:`._style` (palette, font, units),
:mod:`._layout` (where the arena and the panel go), :mod:`._samples` (a run at any time),
:mod:`._glyphs` (the glyph atlas), :mod:`._panel` (the readout panel), :mod:`._pens` (paths
straight onto the Agg renderer) and :mod:`._yuv` (RGBA → I420); what a run says (its plan, its
errors per row, the waypoint driven to, where contacts were) is :mod:`.analysis`. This module
holds the renderer and the drawing helpers the other renderers share, and re-exports the names above.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, Sequence

import numpy as np

from ..geometry import Pose
from ..robots import Robot
from ._glyphs import ATLAS_CHARS, GlyphAtlas
from ._layout import COLUMN_CHARS, Layout, compute_layout, figure_rect
from ._panel import ReadoutPanel, command_row, legend_entries, readout_values
from ._pens import Pen, bbox, closed, polygon_codes, segment_codes
from ._samples import RunSamples
from ._style import COLORS, DPI, MONO, MONO_ADVANCE, PT, px_to_pt, ui_scale
from ._style import rgba as _rgba
from ._yuv import convert_rects, merge_rects, rgba_to_i420
from .analysis import (_contact_points, _waypoint_progress, box_vertices, contact_points, current_waypoints,
                       error_series, reference_poses, run_plan, run_robot)

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes

    from ..trajectory import Trajectory
    from ..world import Obstacle, World

__all__ = [
    "ATLAS_CHARS", "COLORS", "COLUMN_CHARS", "DPI", "MONO", "MONO_ADVANCE", "PT", "FrameRenderer", "GlyphAtlas",
    "Layout", "RunSamples", "box_vertices", "compute_layout", "contact_points", "current_waypoints",
    "draw_plan", "draw_pose_marker", "draw_world", "error_series", "obstacle_patch", "reference_poses",
    "rgba_to_i420", "run_plan", "run_robot",
]

# --- reusable drawing on any Axes ----------------------------------------------------------------


def obstacle_patch(obstacle: "Obstacle", scale: float = 1.0, **style: Any):
    """A matplotlib patch for one obstacle at its world-file pose (metres, data coordinates)."""
    from matplotlib.patches import Circle, Polygon

    if obstacle.movable:
        face, edge = COLORS["box"], COLORS["box_edge"]
    else:
        face, edge = COLORS["obstacle"], COLORS["obstacle_edge"]
    kw = dict(facecolor=face, edgecolor=edge, linewidth=0.8 * scale, joinstyle="miter")
    kw.update(style)
    if obstacle.kind == "circle":
        return Circle(obstacle.center, obstacle.radius, **kw)
    return Polygon(np.asarray(obstacle.vertices), closed=True, **kw)


def draw_pose_marker(ax: "Axes", pose: Pose, radius: float, color: str, scale: float = 1.0,
                     label: str | None = None, dashed: bool = False, zorder: float = 3.0) -> list:
    """A footprint outline of ``radius`` [m] with a heading arrow (no arrow if θ is NaN)."""
    from matplotlib.patches import Circle, Polygon

    artists = [Circle((pose.x, pose.y), radius, fill=False, edgecolor=color, linewidth=1.4 * scale,
                      linestyle=(0, (3, 2)) if dashed else "-", zorder=zorder, label=label)]
    if math.isfinite(pose.theta):
        c, s = math.cos(pose.theta), math.sin(pose.theta)
        tip, back, half = 1.55 * radius, 0.55 * radius, 0.45 * radius
        pts = np.array([(tip, 0.0), (back, half), (back + 0.25 * radius, 0.0), (back, -half)])
        pts = pts @ np.array([[c, s], [-s, c]]) + (pose.x, pose.y)
        artists.append(Polygon(pts, closed=True, facecolor=color, edgecolor="none", zorder=zorder))
    for a in artists:
        ax.add_patch(a)
    return artists


def draw_world(ax: "Axes", world: "World", *, movable: bool = True, start_goal: bool = True,
               robot: Robot | None = None, scale: float = 1.0, margin: float = 0.02, goal: bool = True) -> list:
    """Draw the arena floor and walls, the obstacles and (optionally) start and goal on ``ax``.

    Data coordinates are metres. ``movable=False`` leaves the boxes out (a renderer draws
    them where they are now). ``scale`` multiplies line widths [pt]. Sets equal aspect and
    limits with ``margin`` [m] around the bounds. Returns the artists added.
    """
    from matplotlib.patches import Rectangle

    xmin, ymin, xmax, ymax = world.bounds
    robot = robot or world.robot
    artists: list = []
    floor = Rectangle((xmin, ymin), xmax - xmin, ymax - ymin, facecolor=COLORS["floor"],
                      edgecolor=COLORS["wall"], linewidth=2.0 * scale, zorder=0.5)
    ax.add_artist(floor)  # add_artist, not add_patch: the limits are set below, so no data-limit updates
    artists.append(floor)
    for obstacle in world.obstacles:
        if obstacle.movable and not movable:
            continue
        patch = obstacle_patch(obstacle, scale, zorder=1.0)
        ax.add_artist(patch)
        artists.append(patch)
    if start_goal:
        artists += draw_pose_marker(ax, world.start, robot.radius, COLORS["start"], scale, label="start")
        if goal:  # an open-loop drive aims at no goal
            artists += draw_pose_marker(ax, world.goal, robot.radius, COLORS["goal"], scale, label="goal")
            artists += ax.plot([world.goal.x], [world.goal.y], marker="+", color=COLORS["goal"],
                               markersize=5 * scale, markeredgewidth=1.2 * scale, zorder=3)
    ax.set_xlim(xmin - margin, xmax + margin)
    ax.set_ylim(ymin - margin, ymax + margin)
    ax.set_aspect("equal")
    return artists


def draw_plan(ax: "Axes", path: np.ndarray | None, waypoints: Sequence[Sequence[float]] = (),
              scale: float = 1.0, numbers: bool = True, marker_size: float = 6.0,
              number_size: float | None = None) -> list:
    """The planned path (N×2 [m], dashed) and the waypoints (K×3, hollow circles numbered from 1).

    ``scale`` multiplies line widths and marker sizes [pt]; ``number_size`` is the font size [pt].
    """
    artists: list = []
    if path is not None and len(path) >= 2:
        artists += ax.plot(path[:, 0], path[:, 1], color=COLORS["path"], linewidth=1.2 * scale,
                           linestyle=(0, (4, 2.5)), zorder=2, label="planned path")
    wp = np.asarray(waypoints, dtype=float).reshape(-1, 3) if len(waypoints) else np.zeros((0, 3))
    if len(wp):
        artists += ax.plot(wp[:, 0], wp[:, 1], linestyle="none", marker="o", markersize=marker_size * scale,
                           markerfacecolor=COLORS["floor"], markeredgecolor=COLORS["waypoint"],
                           markeredgewidth=1.2 * scale, zorder=2.5, label="waypoints")
        if numbers and len(wp) <= 30:
            for i, (x, y, _) in enumerate(wp):
                nx, ny = left_normal(wp[:, :2], i)
                artists.append(ax.annotate(str(i + 1), (x, y), xytext=(7 * scale * nx, 7 * scale * ny),
                                           textcoords="offset points", ha="center", va="center",
                                           fontsize=number_size or 7.0 * scale,
                                           color=COLORS["waypoint"], zorder=2.5))
    return artists


def left_normal(points: np.ndarray, i: int) -> tuple[float, float]:
    """The unit normal to the left of a polyline at its point ``i`` (up-right when it has no direction)."""
    a, b = points[max(i - 1, 0)], points[min(i + 1, len(points) - 1)]
    dx, dy = float(b[0] - a[0]), float(b[1] - a[1])
    n = math.hypot(dx, dy)
    return (-dy / n, dx / n) if n > 1e-9 else (0.7071, 0.7071)


# --- the renderer --------------------------------------------------------------------------------


class FrameRenderer:
    """Frames of one run over its world, off-screen (matplotlib Agg, no pyplot, no display).

    ``frame(i)`` with an int is row ``i`` of the trajectory; ``frame(t)`` with a float is
    simulated time ``t`` [s], the pose interpolated between rows. Both return a fresh
    (H, W, 3) uint8 array; ``frame_rgba`` returns a view of the canvas instead.

    Options: ``size`` (width, height) [px]; ``readout`` (the side or bottom panel; None = from
    480×360 up); ``trail`` (the path driven so far, slip and contacts on it); ``estimate`` (the
    controller's pose estimate as a dashed ghost); ``chunk_rows`` (rows of trail baked into the
    cached background at a time). A renderer is not thread-safe.

    :meth:`set_trajectory` swaps in another trajectory (typically the same run, grown by a few
    rows) and keeps whatever of the cached drawing still holds.
    """

    def __init__(self, world: "World", trajectory: "Trajectory", size: tuple[int, int] = (800, 600), *,
                 readout: bool | None = None, trail: bool = True, estimate: bool = True, chunk_rows: int = 20):
        samples = RunSamples(world, trajectory)
        self._size_option, self._readout_option = size, readout
        self.show_trail, self.show_estimate = trail, estimate
        self.chunk_rows = max(1, int(chunk_rows))
        self.figure = None
        self.panel: ReadoutPanel | None = None
        self._atlas: GlyphAtlas | None = None  # kept across rebuilds: it is the costly part
        self._colors = {k: _rgba(v) for k, v in COLORS.items()}
        self._build(world, trajectory, samples)

    @property
    def atlas(self) -> GlyphAtlas | None:
        """The readout's glyph atlas (None without a readout panel)."""
        return self.panel.atlas if self.panel is not None else None

    def _build(self, world: "World", trajectory: "Trajectory", samples: RunSamples) -> None:
        """Draw the static background of ``trajectory`` over ``world`` and reset every cache."""
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
        from matplotlib.transforms import Bbox

        if self.figure is not None:
            self.figure.clear()
        self.world, self.trajectory = world, trajectory
        self.samples = samples
        self.robot = run_robot(world, trajectory)
        self.layout = lay = compute_layout(world, self._size_option, self._readout_option)
        self.size = (lay.width, lay.height)
        self.ui = ui_scale(lay.width, lay.height)

        self.figure = Figure(figsize=((lay.width + 1e-3) / DPI, (lay.height + 1e-3) / DPI), dpi=DPI,
                             facecolor=COLORS["panel"] if lay.panel != "none" else COLORS["figure"])
        self.canvas = FigureCanvasAgg(self.figure)
        x0, y0, w, h = lay.world_rect
        self.figure.add_artist(figure_rect(lay.world_rect, COLORS["figure"], zorder=-1))
        self.ax = ax = self.figure.add_axes((x0 / lay.width, y0 / lay.height, w / lay.width, h / lay.height))
        ax.set_axis_off()

        px = self._px
        self.path, self.waypoints = run_plan(world, trajectory)
        draw_world(ax, world, movable=False, robot=self.robot, scale=px(1.0))
        draw_plan(ax, self.path, self.waypoints, scale=px(1.0), numbers=lay.width >= 400, number_size=px(9.5))
        ax.set_xlim(*lay.xlim)
        ax.set_ylim(*lay.ylim)
        ax.set_aspect("auto")  # the rectangle already has the arena's aspect, to the pixel

        self._reach = max(self.robot.radius, world.settings.position_tolerance)
        self.current_wp, self._wp_reached = _waypoint_progress(trajectory, self.waypoints, world.goal, self._reach)
        self.contacts = np.asarray(trajectory.contacts, dtype=float).reshape(-1, 3)
        self.contact_xy = _contact_points(world, self.contacts, samples)
        self.slip = np.asarray(trajectory.slip).reshape(-1, 2).any(axis=1)
        self._legend = self._legend_for(trajectory, self.path, self.waypoints, self.slip, self.contacts)
        self.panel = None
        if self._legend is not None:
            self.panel = ReadoutPanel(self.figure, lay, f"{world.name} · {self.robot.name}",
                                      self.robot.max_wheel_speed, self._legend, self._atlas)
            self._atlas = self.panel.atlas

        self.canvas.draw()  # the static background: world, plan, panel labels
        self._world_bbox = Bbox.from_bounds(x0, y0, w, h)
        self._world_rows_cols = (lay.height - (y0 + h), lay.height - y0, x0, x0 + w)
        self._static = self.canvas.copy_from_bbox(self._world_bbox)
        if self.panel is not None:
            self.panel.capture(np.asarray(self.canvas.buffer_rgba()))
        self._yuv: np.ndarray | None = None  # I420 of the canvas as it was at the last frame_yuv420 call
        self._stale: list[tuple[int, int, int, int]] = []  # rectangles where the canvas may differ from _yuv
        self._chunk_key: int | None = None
        self._chunk_pixels: np.ndarray | None = None  # the chunk background's world area (rows × cols × 4)
        self._drawn: list[tuple[int, int, int, int]] = []  # rectangles drawn over since the last restore
        m = ax.transData.get_affine().get_matrix()  # metres → display pixels (a pure scale and shift)
        self._affine = (float(m[0, 0]), float(m[0, 2]), float(m[1, 1]), float(m[1, 2]))
        self._make_pens()

    def _legend_for(self, trajectory: "Trajectory", path: np.ndarray | None, waypoints: np.ndarray,
                    slip: np.ndarray, contacts: np.ndarray) -> list | None:
        """The panel's legend entries (None: no panel)."""
        if self.layout.panel == "none":
            return None
        return legend_entries(
            slip=bool(slip.any()), path=path is not None, waypoints=bool(len(waypoints)),
            target=bool(np.isfinite(trajectory.target[:, :2]).any()), contacts=bool(len(contacts)),
            estimate=bool(self.show_estimate and np.isfinite(trajectory.estimate[:, :2]).any()))

    # -- construction helpers

    def _px(self, pixels: float) -> float:
        """A size given in pixels at 800×600, as points at this frame size (never below 55 %)."""
        return px_to_pt(pixels, self.ui)

    def _make_pens(self) -> None:
        renderer = self.canvas.get_renderer()
        clip = self.ax.bbox
        k = max(self.ui, 0.55)  # pixel widths scale with the frame, but not below 55 %
        self._marks: list[tuple[float, float, float, float]] = []

        def pen(**kw) -> Pen:
            for name in ("width_px",):
                if name in kw:
                    kw[name] *= k
            if "dashes_px" in kw:
                kw["dashes_px"] = [d * k for d in kw["dashes_px"]]
            return Pen(renderer, clip, marks=self._marks, **kw)

        self.pen_trail = pen(edge=COLORS["trail"], width_px=2.2)
        self.pen_slip = pen(edge=COLORS["slip"], width_px=3.4)
        self.pen_contact = pen(edge=COLORS["contact"], width_px=1.8, cap="butt")
        self.pen_box = pen(edge=COLORS["box_edge"], width_px=1.0, face=COLORS["box"])
        self.pen_current = pen(edge=COLORS["current"], width_px=2.4)
        self.pen_target = pen(edge=COLORS["target"], width_px=2.0, cap="butt")
        self.pen_ghost = pen(edge=COLORS["estimate"], width_px=1.2, dashes_px=(2.5, 2.0), cap="butt")
        self.pen_ghost_heading = pen(edge=COLORS["estimate"], width_px=1.2)
        self.pen_body = pen(edge=COLORS["robot_edge"], width_px=1.3, face=COLORS["robot"])
        self.pen_body_bumped = pen(edge=COLORS["bump"], width_px=2.6, face=COLORS["robot"])
        self.pen_wheel = pen(face=COLORS["wheel"])
        self.pen_heading = pen(edge=COLORS["robot_edge"], width_px=0.6, face=COLORS["heading"])
        self.marker_px = 7.0 * k / 2  # half size of contact crosses [px]
        self.ring_px = 6.5 * k  # radius of the current-waypoint ring [px]
        self.plus_px = 5.5 * k
        from matplotlib.path import Path

        unit = Path.unit_circle()
        self._circle_vertices, self._circle_codes = unit.vertices.copy(), unit.codes.copy()
        # Robot-frame geometry [m]: wheels at ±d/2, a heading wedge to the front edge.
        rb = self.robot
        r = max(rb.radius, 6.0 / self.layout.scale)  # at least 6 px, so a thumbnail still shows the front
        self.draw_radius = r
        wl = 2 * rb.wheel_radius * r / rb.radius
        ww = max(rb.wheel_width, 2.0 / self.layout.scale)
        half_axle = min(rb.axle_length / 2 * r / rb.radius, r - ww / 2)
        self._wheel_local = [
            np.array([(-wl / 2, s * half_axle - ww / 2), (wl / 2, s * half_axle - ww / 2),
                      (wl / 2, s * half_axle + ww / 2), (-wl / 2, s * half_axle + ww / 2)])
            for s in (1.0, -1.0)  # left, right
        ]
        # a notched arrowhead at the front edge: it reads the same way at any heading (a plain
        # triangle is near-equilateral at this size and can read backwards); the centre stays the body's
        self._heading_local = np.array([(0.95 * r, 0.0), (0.12 * r, 0.55 * r), (0.38 * r, 0.0), (0.12 * r, -0.55 * r)])
        self._poly4 = polygon_codes(4)
        # both wheels as one path (one draw): each closed rectangle repeats its first corner
        self._wheels_local = np.vstack([closed(w) for w in self._wheel_local])
        self._wheels_codes = np.concatenate([self._poly4, self._poly4])
        self._arrow = polygon_codes(len(self._heading_local))

    # -- public

    def set_trajectory(self, trajectory: "Trajectory", world: "World | None" = None) -> None:
        """Show ``trajectory`` (over ``world``; default: the current world) from now on.

        Made for a live run that grows, such as an environment's episode: call it with each new
        record and then :meth:`frame` (e.g. ``frame(-1)``, the latest row). The glyph atlas is
        always kept. The static background (arena, plan, panel labels and legend) is kept unless
        what it shows changed: another world object (a new episode's start and goal), robot or
        plan, or a legend entry that appears (the first contact, wheel slip, controller target
        or pose estimate); then it is drawn again. The trail already baked into the cached
        background is kept as long as the rows it was drawn from are unchanged. Only the rows
        that differ from the previous trajectory are processed again, so a call costs little
        more than comparing the two records.

        The frames are exactly those of ``FrameRenderer(world, trajectory, ...)`` with this
        renderer's size and options.
        """
        world = self.world if world is None else world
        samples = RunSamples(world, trajectory)
        path, waypoints = run_plan(world, trajectory)
        contacts = np.asarray(trajectory.contacts, dtype=float).reshape(-1, 3)
        slip = np.asarray(trajectory.slip).reshape(-1, 2).any(axis=1)
        if (self._static is None or world is not self.world or run_robot(world, trajectory) != self.robot
                or not _same_array(path, self.path) or not _same_array(waypoints, self.waypoints)
                or self._legend_for(trajectory, path, waypoints, slip, contacts) != self._legend):
            self._build(world, trajectory, samples)
            return

        old, old_samples = self.trajectory, self.samples
        n = min(len(old), len(trajectory))
        # rows 0..kept-1 drew the same trail, slip and pushed boxes; rows 0..kept_wp-1 also the same targets
        kept = min(_leading_equal(old_samples.t, samples.t, n), _leading_equal(old_samples.pose, samples.pose, n),
                   _leading_equal(self.slip, slip, n))
        if old_samples.has_boxes != samples.has_boxes:
            kept = 0
        elif samples.has_boxes:
            kept = min(kept, _leading_equal(old_samples.boxes, samples.boxes, n))
        kept_wp = min(kept, _leading_equal(np.asarray(old.target, dtype=float), np.asarray(trajectory.target, dtype=float), n))

        # the waypoint being driven to, from the first row that changed on
        reached = int(self._wp_reached[kept_wp - 1]) if kept_wp else 0
        wp, wp_reached = _waypoint_progress(trajectory, waypoints, world.goal, self._reach, kept_wp, reached)
        self.current_wp = np.concatenate([self.current_wp[:kept_wp], wp])
        self._wp_reached = np.concatenate([self._wp_reached[:kept_wp], wp_reached])

        # contacts: where an old one was is kept while the poses around its time are unchanged
        old_contacts = self.contacts
        appended = len(contacts) >= len(old_contacts) and np.array_equal(contacts[:len(old_contacts)], old_contacts)
        xy = np.empty((len(contacts), 2))
        known = np.zeros(len(contacts), dtype=bool)
        if appended and kept:
            m = len(old_contacts)
            known[:m] = old_contacts[:, 0] < samples.t[kept - 1]
            xy[:m][known[:m]] = self.contact_xy[known[:m]]
        xy[~known] = _contact_points(world, contacts[~known], samples)

        # the cached chunk background holds the trail through its first row and the contacts until then
        if self._chunk_key is not None and self.show_trail:
            start = self._chunk_key * self.chunk_rows
            if start > 0 and not (start < kept and appended
                                  and (contacts[len(old_contacts):, 0] > samples.t[start]).all()):
                self._chunk_key = self._chunk_pixels = None  # drawn again, whole, by the next frame

        self.trajectory, self.samples = trajectory, samples
        self.contacts, self.contact_xy, self.slip = contacts, xy, slip

    def project(self, xy: Sequence[float] | np.ndarray) -> np.ndarray:
        """World points [m] (N×2, or one point) → pixel (column, row) in a frame, origin top-left."""
        pts = np.atleast_2d(np.asarray(xy, dtype=float))
        sx, tx, sy, ty = self._affine
        out = np.column_stack([pts[:, 0] * sx + tx, self.layout.height - (pts[:, 1] * sy + ty)])
        return out[0] if np.ndim(xy) == 1 else out

    def frame(self, at: int | float) -> np.ndarray:
        """The frame at row ``at`` (int) or simulated time ``at`` [s] (float): (H, W, 3) uint8."""
        rgba = self.frame_rgba(at)
        out = np.empty(rgba.shape[:2] + (3,), dtype=np.uint8)
        flat_in, flat_out = rgba.reshape(-1), out.reshape(-1)
        for c in range(3):  # channel by channel: 4× faster than one strided [..., :3] copy
            flat_out[c::3] = flat_in[c::4]
        return out

    def frame_rgba(self, at: int | float) -> np.ndarray:
        """Like :meth:`frame` but (H, W, 4) RGBA: a read-only view of the canvas, valid until the next call."""
        buf = self._render(*self._time_row(at))
        view = buf.view()
        view.flags.writeable = False
        return view

    def _time_row(self, at: int | float) -> tuple[float, int]:
        if isinstance(at, (int, np.integer)) and not isinstance(at, bool):
            n = len(self.samples.t)
            if not -n <= int(at) < n:
                raise IndexError(f"row {int(at)} out of range for a trajectory of {n} rows")
            row = int(at) % n
            time = float(self.samples.t[row])
        else:
            time = float(at)
            if not math.isfinite(time):
                raise ValueError(f"expected a finite time [s], got {time}")
            row = self.samples.row_at(time)
        return time, row

    def frame_yuv420(self, at: int | float) -> np.ndarray:
        """The frame as planar I420 (BT.709, limited range): Y (H×W) then U and V (H/2×W/2) in one
        flat uint8 array, a view valid until the next call. Only what changed since the cached
        background is converted from RGB, so this is cheaper than converting the whole frame."""
        width, height = self.size
        if width % 2 or height % 2:
            raise ValueError(f"expected an even width and height for 4:2:0 chroma, got {width}×{height}")
        time, row = self._time_row(at)
        out = self._render(time, row, want_yuv=True).view()
        out.flags.writeable = False
        return out

    def _rect(self, box: tuple[float, float, float, float]) -> tuple[int, int, int, int]:
        """A box (x0, x1, y0, y1) [display px] → array rows and columns (r0, r1, c0, c1), in the world area."""
        x0, x1, y0, y1 = box
        r0, r1, c0, c1 = self._world_rows_cols
        h = self.size[1]
        return (max(r0, int(math.floor(h - y1))), min(r1, int(math.ceil(h - y0))),
                max(c0, int(math.floor(x0))), min(c1, int(math.ceil(x1))))

    def close(self) -> None:
        """Drop the figure and the cached backgrounds."""
        self.figure.clear()
        self._static = self._chunk_pixels = None

    # -- per frame

    def _to_px(self, pts: np.ndarray) -> np.ndarray:
        sx, tx, sy, ty = self._affine
        out = np.empty(pts.shape[:-1] + (2,))
        out[..., 0] = pts[..., 0] * sx + tx
        out[..., 1] = pts[..., 1] * sy + ty
        return out

    def _circle(self, pen: Pen, center_px: np.ndarray, radius_px: float) -> None:
        pen.draw(self._circle_vertices * radius_px + center_px, self._circle_codes)

    def _crosses(self, pen: Pen, centers_px: np.ndarray, half: float, diagonal: bool) -> None:
        if not len(centers_px):
            return
        d = np.array([[-half, -half], [half, half], [-half, half], [half, -half]]) if diagonal else \
            np.array([[-half, 0.0], [half, 0.0], [0.0, -half], [0.0, half]])
        verts = (centers_px[:, None, :] + d[None]).reshape(-1, 2)
        pen.draw(verts, segment_codes(2 * len(centers_px)))

    def _restore(self, row: int) -> int:
        """Restore the world area with the trail and contacts up to the chunk's first row baked
        in (drawn once per chunk); returns that row. Sets ``_chunk_dirty``: the boxes [display px]
        that changed from the previous chunk's background ([] none, None all)."""
        c = row // self.chunk_rows
        start = c * self.chunk_rows
        if self._chunk_key != c:
            prev = self._chunk_key
            self.canvas.restore_region(self._static)
            if self.show_trail and start > 0:
                self._draw_trail(0, start, None)
                done = self.contacts[:, 0] <= self.samples.t[start]
                if done.any():
                    # one cross per pixel is enough, however many physics steps touched
                    pix = self._to_px(self.contact_xy[done])
                    _, first = np.unique(np.round(pix), axis=0, return_index=True)
                    self._crosses(self.pen_contact, pix[np.sort(first)], self.marker_px, True)
            r0, r1, c0, c1 = self._world_rows_cols
            self._chunk_pixels = np.asarray(self.canvas.buffer_rgba())[r0:r1, c0:c1].copy()
            self._chunk_key = c
            self._chunk_dirty = None
            if prev is not None and c > prev:
                # what the trail and the contacts added since the previous chunk's start row
                self._chunk_dirty = []
                a = prev * self.chunk_rows
                if self.show_trail and start > 0:
                    pad = max(self.pen_trail.pad, self.pen_slip.pad)
                    self._chunk_dirty.append(bbox(self._to_px(self.samples.pose[a:start + 1, :2]), pad))
                    t_a = self.samples.t[a] if a > 0 else -math.inf
                    new = (self.contacts[:, 0] > t_a) & (self.contacts[:, 0] <= self.samples.t[start])
                    if new.any():
                        self._chunk_dirty.append(bbox(self._to_px(self.contact_xy[new]),
                                                       self.marker_px + self.pen_contact.pad))
        else:  # the same background: put back only what the last frame drew over
            buf, (r0, _, c0, _) = np.asarray(self.canvas.buffer_rgba()), self._world_rows_cols
            for a0, a1, b0, b1 in self._drawn:
                buf[a0:a1, b0:b1] = self._chunk_pixels[a0 - r0:a1 - r0, b0 - c0:b1 - c0]
            self._chunk_dirty = []
        self._marks.clear()
        return start

    def _draw_trail(self, first: int, last: int, head: np.ndarray | None) -> None:
        """Trail through rows first..last (inclusive), then the interpolated ``head`` pose if given."""
        from matplotlib.path import Path

        pts = self.samples.pose[first:last + 1, :2]
        if head is not None:
            pts = np.vstack([pts, head[None, :2]])
        if len(pts) < 2:
            return
        px = self._to_px(pts)
        self.pen_trail.draw(px)
        slip = self.slip[first:last + 1]
        if slip.any():
            # a slipping row k colours the segment from point k to point k+1
            seg = np.zeros(len(pts), bool)
            seg[:len(slip)] |= slip
            seg[1:len(slip) + 1] |= slip[:len(pts) - 1]
            codes = np.full(len(pts), Path.LINETO, dtype=np.uint8)
            starts = seg & ~np.concatenate([[False], seg[:-1]])
            codes[starts] = Path.MOVETO
            keep = seg & ~(starts & ~np.concatenate([seg[1:], [False]]))  # drop lone points
            if keep.sum() >= 2:
                self.pen_slip.draw(px[keep], codes[keep])

    def _render(self, time: float, row: int, want_yuv: bool = False) -> np.ndarray:
        s = self.samples
        start = self._restore(row)
        buf = np.asarray(self.canvas.buffer_rgba())
        # what may differ from the last frame: the last frame's drawing, put back by _restore, and
        # what the chunk background added; then this frame's drawing and panel
        changed = list(self._drawn)
        if self._chunk_dirty is None:
            changed.append(self._world_rows_cols)
        else:
            changed += [self._rect(box) for box in self._chunk_dirty]
        pose = s.pose_at(time)
        if self.show_trail:
            self._draw_trail(start, row, pose if time > s.t[row] else None)
            if len(self.contacts):
                t0 = s.t[start] if start > 0 else -math.inf
                new = (self.contacts[:, 0] > t0) & (self.contacts[:, 0] <= time)
                if new.any():
                    self._crosses(self.pen_contact, self._to_px(self.contact_xy[new]), self.marker_px, True)
        if s.box_sizes:
            for size, bpose in zip(s.box_sizes, s.boxes_at(time)):
                self.pen_box.draw(closed(self._to_px(box_vertices(size, bpose))), self._poly4)
        k = len(self.waypoints)
        wp = int(self.current_wp[row])
        if k and wp < k:
            self._circle(self.pen_current, self._to_px(self.waypoints[wp, :2]), self.ring_px)
        target = self.trajectory.target[row]
        if np.isfinite(target[:2]).all():
            self._crosses(self.pen_target, self._to_px(target[None, :2]), self.plus_px, False)
        r_px = self.draw_radius * self._affine[0]
        if self.show_estimate:
            est = s.estimate_at(time)
            if np.isfinite(est[:2]).all():
                c_px = self._to_px(est[:2])
                self._circle(self.pen_ghost, c_px, r_px)
                if math.isfinite(est[2]):
                    tip = c_px + r_px * np.array([math.cos(est[2]), math.sin(est[2])])
                    self.pen_ghost_heading.draw(np.vstack([c_px, tip]))
        bumped = bool(self.trajectory.bumped[row])
        self._circle(self.pen_body_bumped if bumped else self.pen_body, self._to_px(pose[:2]), r_px)
        c, sn = math.cos(pose[2]), math.sin(pose[2])
        rot = np.array([[c, sn], [-sn, c]])
        self.pen_wheel.draw(self._to_px(self._wheels_local @ rot + pose[:2]), self._wheels_codes)
        self.pen_heading.draw(closed(self._to_px(self._heading_local @ rot + pose[:2])), self._arrow)
        self._drawn = [self._rect(box) for box in self._marks]
        changed += self._drawn
        if self.panel is not None:
            changed += self._readout(buf, time, row, pose)
        if self._yuv is not None:
            self._stale += changed
            if len(self._stale) > 64:  # frames drawn without I420 pile up: convert everything once
                self._stale = [(0, self.size[1], 0, self.size[0])]
        if not want_yuv:
            return buf
        if self._yuv is None:
            self._yuv = np.empty(self.size[0] * self.size[1] * 3 // 2, dtype=np.uint8)
            self._stale = [(0, self.size[1], 0, self.size[0])]
        convert_rects(buf, self._yuv, merge_rects(self._stale))
        self._stale = []
        return self._yuv

    def _readout(self, buf: np.ndarray, time: float, row: int, pose: np.ndarray) -> list[tuple[int, int, int, int]]:
        """Write the changing readout values (glyph atlas) and the wheel bars into ``buf``;
        returns the rectangles written."""
        panel = self.panel
        assert panel is not None
        tr = self.trajectory
        values = readout_values(tr, row, time, pose, self.world.goal, self.waypoints, int(self.current_wp[row]),
                                self.samples.end, self.world.settings.position_tolerance)
        written = panel.write(buf, values)  # the panel is not restored between frames
        c = command_row(tr, row)
        return written + panel.draw_bars(buf, tr.requested[c], tr.applied[row], tr.saturated[c],
                                         self.robot.max_wheel_speed, self._colors)


def _leading_equal(a: np.ndarray, b: np.ndarray, n: int) -> int:
    """How many of the first ``n`` rows of ``a`` and ``b`` are equal (NaN equals NaN)."""
    a, b = np.asarray(a)[:n], np.asarray(b)[:n]
    if a.shape != b.shape:
        return 0
    same = a == b
    if a.dtype.kind == "f":
        same |= np.isnan(a) & np.isnan(b)
    differ = np.flatnonzero(~same.reshape(len(same), -1).all(axis=1))
    return int(differ[0]) if len(differ) else len(same)


def _same_array(a: np.ndarray | None, b: np.ndarray | None) -> bool:
    if a is None or b is None:
        return a is b
    return a.shape == b.shape and bool(np.array_equal(a, b, equal_nan=True))
