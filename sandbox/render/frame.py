"""Off-screen frames of a run: the world drawn once, then only what moves, per frame.

A :class:`FrameRenderer` draws the arena, obstacles, start, goal, planned path, waypoints and
the readout labels into a matplotlib Agg canvas once and caches the pixels. Each frame
restores that cache, draws what moves (trail tail, contacts, pushed boxes, target, pose
estimate, robot) as paths straight onto the Agg renderer, and writes the readout values from
a pre-rendered glyph atlas into the pixel buffer, so no per-frame ``Artist`` or ``Text`` is
laid out. The trail already driven is baked into the cached background in chunks of rows, so
its cost does not grow with time. For video, :meth:`FrameRenderer.frame_yuv420` converts only
the regions that changed to I420, against a cached I420 copy of the background.

Everything uses :class:`matplotlib.figure.Figure` with ``FigureCanvasAgg`` (never pyplot),
so it works headless and never touches the global backend. Output is deterministic: the
same world, trajectory and options give bit-identical frames, in any order of access.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Sequence

import numpy as np

from ..geometry import Pose
from ..kinematics import pose_errors
from ..robots import Robot, get_robot

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes

    from ..trajectory import Trajectory
    from ..world import Obstacle, World

DPI = 100
PT = 72.0 / DPI  # points per pixel at DPI
MONO = "DejaVu Sans Mono"  # ships with matplotlib; advance 1233/2048 em
MONO_ADVANCE = 1233 / 2048

# Colours chosen to stay apart for common colour-vision deficiencies and to survive
# yuv420p chroma subsampling and GIF palettes.
COLORS: dict[str, str] = {
    "figure": "#ffffff",
    "panel": "#f3f4f6",
    "floor": "#fbfaf6",
    "grid": "#ebe9e2",
    "wall": "#2b2f33",
    "obstacle": "#5f6b75",
    "obstacle_edge": "#3a424a",
    "box": "#d9a441",
    "box_edge": "#7d5a12",
    "start": "#2a9d5c",
    "goal": "#c2185b",
    "path": "#7b61ff",
    "waypoint": "#7b61ff",
    "current": "#00a6a6",
    "target": "#00a6a6",
    "trail": "#1f6fb4",
    "slip": "#ff9e1b",
    "robot": "#e8590c",
    "robot_edge": "#1d1d1d",
    "wheel": "#1d1d1d",
    "heading": "#ffffff",
    "bump": "#d00000",
    "contact": "#d00000",
    "estimate": "#555555",
    "text": "#1d1d1d",
    "muted": "#6b7280",
    "warn": "#c62828",
    "ok": "#2a9d5c",
    "track": "#dcdfe4",
    "bar": "#1f6fb4",
}


def _rgba(color: str) -> np.ndarray:
    from matplotlib.colors import to_rgba

    return np.round(np.array(to_rgba(color)) * 255).astype(np.uint8)


# --- reusable drawing on any Axes ----------------------------------------------------------------


def box_vertices(size: Sequence[float], pose: Sequence[float]) -> np.ndarray:
    """The four counter-clockwise corners [m] (4×2) of a box of ``size`` [m] at ``pose`` (x, y, θ)."""
    hw, hh = size[0] / 2.0, size[1] / 2.0
    c, s = math.cos(pose[2]), math.sin(pose[2])
    local = np.array([(-hw, -hh), (hw, -hh), (hw, hh), (-hw, hh)])
    return local @ np.array([[c, s], [-s, c]]) + np.array(pose[:2])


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
               robot: Robot | None = None, scale: float = 1.0, margin: float = 0.02) -> list:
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
    ax.add_patch(floor)
    artists.append(floor)
    for obstacle in world.obstacles:
        if obstacle.movable and not movable:
            continue
        patch = obstacle_patch(obstacle, scale, zorder=1.0)
        ax.add_patch(patch)
        artists.append(patch)
    if start_goal:
        artists += draw_pose_marker(ax, world.start, robot.radius, COLORS["start"], scale, label="start")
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
                artists.append(ax.annotate(str(i + 1), (x, y), xytext=(4 * scale, 4 * scale),
                                           textcoords="offset points",
                                           fontsize=number_size or 7.0 * scale,
                                           color=COLORS["waypoint"], zorder=2.5))
    return artists


# --- what a trajectory says at a given time ------------------------------------------------------


def run_robot(world: "World", trajectory: "Trajectory") -> Robot:
    """The robot of a run: ``meta['robot']`` if it names a preset, else the world's."""
    name = trajectory.meta.get("robot") if trajectory.meta else None
    if isinstance(name, str):
        try:
            return get_robot(name)
        except KeyError:
            pass
    return world.robot


def run_plan(world: "World", trajectory: "Trajectory") -> tuple[np.ndarray | None, np.ndarray]:
    """(planned path N×2 or None, waypoints K×3) from the metadata, else the world's waypoints."""
    meta = trajectory.meta or {}
    path = meta.get("plan_path")
    path_arr = np.asarray(path, dtype=float).reshape(-1, 2) if path is not None and len(path) else None
    wps = meta.get("waypoints")
    if wps is not None and len(wps):
        wp = np.array([list(w) + [math.nan] * (3 - len(w)) for w in wps], dtype=float).reshape(-1, 3)
    elif world.waypoints:
        wp = np.array([tuple(w) for w in world.waypoints], dtype=float)
    else:
        wp = np.zeros((0, 3))
    return path_arr, wp


def reference_poses(world: "World", trajectory: "Trajectory") -> np.ndarray:
    """Per row, the pose the errors are measured to: the controller's target if known, else the goal."""
    ref = np.array(trajectory.target, dtype=float, copy=True).reshape(-1, 3)
    unknown = ~np.isfinite(ref[:, :2]).all(axis=1)
    ref[unknown] = tuple(world.goal)
    return ref


def error_series(world: "World", trajectory: "Trajectory") -> np.ndarray:
    """ρ [m], α [rad], η [rad] per row (N×3), measured to :func:`reference_poses`."""
    ref = reference_poses(world, trajectory)
    out = np.empty((len(trajectory), 3))
    for k, (p, g) in enumerate(zip(trajectory.pose, ref)):
        out[k] = pose_errors(Pose(*p), Pose(*g))
    return out


def current_waypoints(trajectory: "Trajectory", waypoints: np.ndarray, goal: Pose, reach: float) -> np.ndarray:
    """Per row, the index of the waypoint being driven to (len(waypoints) = the goal).

    A finite ``target`` that lies on a waypoint (within 1 mm) names it; otherwise the first
    waypoint, in order, that the robot has not yet come within ``reach`` [m] of.
    """
    n, k = len(trajectory), len(waypoints)
    out = np.full(n, k, dtype=int)
    j = 0
    xy = waypoints[:, :2] if k else np.zeros((0, 2))
    for row in range(n):
        px, py = trajectory.pose[row, 0], trajectory.pose[row, 1]
        while j < k and math.hypot(xy[j, 0] - px, xy[j, 1] - py) < reach:
            j += 1
        target = trajectory.target[row]
        if k and np.isfinite(target[:2]).all():
            d = np.hypot(xy[:, 0] - target[0], xy[:, 1] - target[1])
            best = int(np.argmin(d))
            if d[best] < 1e-3:
                out[row] = best
                continue
            if math.hypot(target[0] - goal.x, target[1] - goal.y) < 1e-3:
                out[row] = k
                continue
        out[row] = j
    return out


def _nearest_on_polygon(vertices: np.ndarray, p: np.ndarray) -> np.ndarray:
    best, best_d = vertices[0], math.inf
    for a, b in zip(vertices, np.roll(vertices, -1, axis=0)):
        ab = b - a
        t = float(np.clip(np.dot(p - a, ab) / max(float(ab @ ab), 1e-18), 0.0, 1.0))
        q = a + t * ab
        d = float(np.hypot(*(p - q)))
        if d < best_d:
            best, best_d = q, d
    return best


def contact_points(world: "World", trajectory: "Trajectory", samples: "RunSamples") -> np.ndarray:
    """Where each contact happened (M×2 [m]): the point of the obstacle (or arena wall)
    nearest the robot at the contact time; the robot centre if the obstacle is unknown."""
    contacts = np.asarray(trajectory.contacts, dtype=float).reshape(-1, 3)
    out = np.empty((len(contacts), 2))
    movable = [i for i, o in enumerate(world.obstacles) if o.movable]
    xmin, ymin, xmax, ymax = world.bounds
    for m, (t, index, _) in enumerate(contacts):
        x, y, _ = samples.pose_at(t)
        p = np.array([x, y])
        i = int(index)
        q = p
        if i < 0:
            cands = [(x - xmin, (xmin, y)), (xmax - x, (xmax, y)), (y - ymin, (x, ymin)), (ymax - y, (x, ymax))]
            q = np.array(min(cands)[1])
        elif i < len(world.obstacles):
            o = world.obstacles[i]
            if o.kind == "circle":
                v = p - np.asarray(o.center)
                n = float(np.hypot(*v))
                q = np.asarray(o.center) + (v / n * o.radius if n > 0 else 0.0)
            elif o.movable and samples.has_boxes:
                box = samples.boxes_at(t)[movable.index(i)]
                q = _nearest_on_polygon(box_vertices(o.size, box), p)
            else:
                q = _nearest_on_polygon(np.asarray(o.vertices), p)
        out[m] = q
    return out


class RunSamples:
    """A trajectory sampled at any time: poses interpolated between rows, commands held.

    Row k's command applies during [t_k, t_{k+1}); before t_0 the first row holds, after the
    last row the last one does.
    """

    def __init__(self, world: "World", trajectory: "Trajectory"):
        if len(trajectory) == 0:
            raise ValueError("cannot render an empty trajectory (no rows)")
        self.t = np.asarray(trajectory.t, dtype=float)
        self.pose = np.asarray(trajectory.pose, dtype=float)
        self.estimate = np.asarray(trajectory.estimate, dtype=float).reshape(-1, 3)
        n_movable = sum(o.movable for o in world.obstacles)
        boxes = np.asarray(trajectory.boxes, dtype=float)
        self.has_boxes = n_movable > 0 and boxes.shape == (len(self.t), n_movable, 3)
        self.boxes = boxes if self.has_boxes else None
        self.box_sizes = [o.size for o in world.obstacles if o.movable]
        self.initial_boxes = np.array([(o.center[0], o.center[1], o.angle) for o in world.obstacles if o.movable],
                                      dtype=float).reshape(-1, 3)

    @property
    def start(self) -> float:
        return float(self.t[0])

    @property
    def end(self) -> float:
        return float(self.t[-1])

    def row_at(self, time: float) -> int:
        """The row whose command is in force at ``time`` [s]."""
        k = int(np.searchsorted(self.t, time, side="right")) - 1
        return min(max(k, 0), len(self.t) - 1)

    def _lerp(self, values: np.ndarray, time: float) -> np.ndarray:
        k = self.row_at(time)
        if k + 1 >= len(self.t) or time <= self.t[k]:
            return values[k].copy()
        f = (time - self.t[k]) / (self.t[k + 1] - self.t[k])
        a, b = values[k], values[k + 1]
        out = a + f * (b - a)
        turn = np.mod(b[..., 2] - a[..., 2] + math.pi, 2 * math.pi) - math.pi  # shortest way round
        out[..., 2] = a[..., 2] + f * turn
        return out

    def pose_at(self, time: float) -> np.ndarray:
        """(x [m], y [m], θ [rad]) at ``time`` [s], interpolated along the shortest turn."""
        return self._lerp(self.pose, time)

    def estimate_at(self, time: float) -> np.ndarray:
        return self._lerp(self.estimate, time)

    def boxes_at(self, time: float) -> np.ndarray:
        """B×3 box poses at ``time`` [s] (their world-file poses if the run did not record boxes)."""
        if self.boxes is None:
            return self.initial_boxes
        return self._lerp(self.boxes, time)


# --- the glyph atlas -----------------------------------------------------------------------------

ATLAS_CHARS = "".join(chr(c) for c in range(32, 127)) + "ραηθω→—°·±≤×●"


class GlyphAtlas:
    """Monospace glyphs pre-rendered once per colour on an opaque background, pasted as tiles.

    Writing a string is one fancy-index and one reshape: about 20 µs, against 1–2 ms for a
    matplotlib ``Text`` per frame.
    """

    def __init__(self, cell: tuple[int, int], font_px: float, baseline: int, colors: Sequence[str],
                 background: str, weight: str = "normal"):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        self.cell_w, self.cell_h = cell
        self.index = {c: i for i, c in enumerate(ATLAS_CHARS)}
        n = len(ATLAS_CHARS)
        w, h = n * self.cell_w, self.cell_h
        tiles = []
        for color in colors:
            fig = Figure(figsize=((w + 1e-3) / DPI, (h + 1e-3) / DPI), dpi=DPI, facecolor=background)
            canvas = FigureCanvasAgg(fig)
            for i, ch in enumerate(ATLAS_CHARS):
                fig.text(i * self.cell_w, baseline, ch, transform=None, fontfamily=MONO, fontsize=font_px * PT,
                         color=color, ha="left", va="baseline", fontweight=weight)
            canvas.draw()
            img = np.asarray(canvas.buffer_rgba())[:h, :w].copy()
            tiles.append(img.reshape(h, n, self.cell_w, 4).transpose(1, 0, 2, 3).copy())
        self.tiles = np.stack(tiles)  # colours × chars × h × w × 4
        self.colors = {c: i for i, c in enumerate(colors)}

    def put(self, buf: np.ndarray, row: int, col: int, text: str, color: str) -> None:
        """Paste ``text`` into ``buf`` (H×W×4) with its top-left cell at pixel (row, col)."""
        if not text:
            return
        idx = [self.index.get(c, self.index["?"]) for c in text]
        tiles = self.tiles[self.colors[color], idx]  # n × h × w × 4
        n = len(idx)
        block = tiles.transpose(1, 0, 2, 3).reshape(self.cell_h, n * self.cell_w, 4)
        h = min(self.cell_h, buf.shape[0] - row)
        w = min(block.shape[1], buf.shape[1] - col)
        if h > 0 and w > 0:
            buf[row:row + h, col:col + w] = block[:h, :w]


# --- layout --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Layout:
    """Pixel geometry of a frame (display pixels, origin bottom-left, as matplotlib's)."""

    width: int
    height: int
    world_rect: tuple[int, int, int, int]  # x0, y0, w, h
    panel: str  # "side", "bottom" or "none"
    panel_rect: tuple[int, int, int, int]
    scale: float  # px per metre
    xlim: tuple[float, float]
    ylim: tuple[float, float]
    cell: tuple[int, int]  # glyph cell w, h [px]
    font_px: float
    columns: int  # readout columns of the panel
    column_chars: int


COLUMN_CHARS = 23


def compute_layout(world: "World", size: tuple[int, int], readout: bool | None) -> Layout:
    """Fit the arena and (if wanted) a readout panel, at the side or below, whichever leaves the
    arena larger. ``readout=None`` shows it from 480×360 up."""
    width, height = int(size[0]), int(size[1])
    if width < 16 or height < 16:
        raise ValueError(f"expected a frame size of at least 16×16 pixels, got {width}×{height}")
    ui = min(width / 800.0, height / 600.0)
    if readout is None:
        readout = width >= 480 and height >= 360
    adv = max(5, int(round(8 * ui)))
    font_px = adv / MONO_ADVANCE
    cell = (adv, int(round(font_px * 1.42)))
    pad = max(4, int(round(8 * ui)))
    col_w = COLUMN_CHARS * adv + 2 * pad
    ww, wh = world.size
    margin = max(3, int(round(6 * ui)))

    def fit(area_w: int, area_h: int) -> float:
        return min((area_w - 2 * margin) / ww, (area_h - 2 * margin) / wh)

    options = [("none", fit(width, height), (0, 0, 0, 0), 1)]
    if readout:
        options = []
        if width - col_w >= 64:
            options.append(("side", fit(width - col_w, height), (width - col_w, 0, col_w, height), 1))
        ncols = max(1, min(3, width // col_w))
        panel_h = 10 * cell[1] + 2 * pad  # the longest column: the legend, up to ten entries
        if height - panel_h >= 64:
            options.append(("bottom", fit(width, height - panel_h), (0, 0, width, panel_h), ncols))
        if not options:
            options = [("none", fit(width, height), (0, 0, 0, 0), 1)]
    panel, scale, panel_rect, columns = max(options, key=lambda o: o[1])
    if panel == "side":
        area = (0, 0, width - panel_rect[2], height)
    elif panel == "bottom":
        area = (0, panel_rect[3], width, height - panel_rect[3])
    else:
        area = (0, 0, width, height)
    xmin, ymin, xmax, ymax = world.bounds
    cx, cy = (xmin + xmax) / 2, (ymin + ymax) / 2
    half_w, half_h = area[2] / scale / 2, area[3] / scale / 2
    return Layout(width, height, area, panel, panel_rect, scale, (cx - half_w, cx + half_w),
                  (cy - half_h, cy + half_h), cell, font_px, columns, COLUMN_CHARS)


# --- drawing straight onto the Agg renderer ------------------------------------------------------
#
# ``Artist.draw`` costs 50–200 µs of Python per artist and frame; the Agg ``draw_path`` under it
# 20–30 µs. Moving things are therefore drawn as paths in pixel coordinates with a few
# pre-configured graphics contexts ("pens"), under the same clip rectangle as the axes.


class _Pen:
    """One stroke/fill style: an Agg graphics context plus a face colour (None = no fill)."""

    def __init__(self, renderer: Any, clip: Any, *, edge: str | None = None, width_px: float = 0.0,
                 face: str | None = None, dashes_px: Sequence[float] | None = None, cap: str = "round",
                 marks: list | None = None):
        from matplotlib.colors import to_rgba
        from matplotlib.transforms import IdentityTransform

        gc = renderer.new_gc()
        gc.set_antialiased(True)
        gc.set_snap(False)  # no snapping: moving shapes must not jump by a pixel
        gc.set_clip_rectangle(clip)
        gc.set_linewidth(width_px * PT if edge is not None else 0.0)
        gc.set_foreground(to_rgba(edge) if edge is not None else (0.0, 0.0, 0.0, 0.0), isRGBA=True)
        gc.set_capstyle(cap)
        gc.set_joinstyle("round")
        if dashes_px:
            gc.set_dashes(0, [d * PT for d in dashes_px])
        self.gc, self.renderer = gc, renderer
        self.face = to_rgba(face) if face is not None else None
        self.identity = IdentityTransform()
        self.pad = (width_px / 2 if edge is not None else 0.0) + 2.0  # stroke half-width + antialiasing [px]
        self.marks = marks  # bounding boxes (x0, x1, y0, y1) [display px] of everything drawn

    def draw(self, vertices: np.ndarray, codes: np.ndarray | None = None) -> None:
        from matplotlib.path import Path

        path = Path(vertices, codes)
        path.should_simplify = False  # a longer trail must not re-simplify (re-raster) its older part
        self.renderer.draw_path(self.gc, path, self.identity, self.face)
        if self.marks is not None and len(vertices):
            lo, hi = np.nanmin(vertices, axis=0), np.nanmax(vertices, axis=0)
            self.marks.append((lo[0] - self.pad, hi[0] + self.pad, lo[1] - self.pad, hi[1] + self.pad))


def _polygon_codes(n: int) -> np.ndarray:
    from matplotlib.path import Path

    return np.array([Path.MOVETO] + [Path.LINETO] * (n - 1) + [Path.CLOSEPOLY], dtype=np.uint8)


def _segment_codes(pairs: int) -> np.ndarray:
    from matplotlib.path import Path

    return np.tile(np.array([Path.MOVETO, Path.LINETO], dtype=np.uint8), pairs)


def _closed(vertices: np.ndarray) -> np.ndarray:
    return np.vstack([vertices, vertices[:1]])


def _bbox(pts_px: np.ndarray, pad: float) -> tuple[float, float, float, float]:
    lo, hi = np.nanmin(pts_px, axis=0), np.nanmax(pts_px, axis=0)
    return lo[0] - pad, hi[0] + pad, lo[1] - pad, hi[1] + pad


def _merge(rects: list[tuple[int, int, int, int]]) -> list[tuple[int, int, int, int]]:
    """Merge overlapping (r0, r1, c0, c1) rectangles (fewer, larger conversions)."""
    rects = [r for r in rects if r[1] > r[0] and r[3] > r[2]]
    merged = True
    while merged and len(rects) > 1:
        merged = False
        for i in range(len(rects)):
            for j in range(i + 1, len(rects)):
                a, b = rects[i], rects[j]
                if a[0] <= b[1] and b[0] <= a[1] and a[2] <= b[3] and b[2] <= a[3]:
                    rects[i] = (min(a[0], b[0]), max(a[1], b[1]), min(a[2], b[2]), max(a[3], b[3]))
                    del rects[j]
                    merged = True
                    break
            if merged:
                break
    return rects


# BT.709, limited ("TV") range, in 14-bit fixed point: what H.264 players assume for HD video.
_S = 14
_KR, _KB = 0.2126, 0.0722
_KG = 1.0 - _KR - _KB
_CY = [round(k * 219 / 255 * (1 << _S)) for k in (_KR, _KG, _KB)]
_CU = [round(k * 224 / 255 * (1 << _S)) for k in (-_KR / (2 * (1 - _KB)), -_KG / (2 * (1 - _KB)), 0.5)]
_CV = [round(k * 224 / 255 * (1 << _S)) for k in (0.5, -_KG / (2 * (1 - _KR)), -_KB / (2 * (1 - _KR)))]


def rgba_to_i420(rgba: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """RGBA (H×W×4 uint8, H and W even) → Y (H×W), U and V (H/2×W/2): BT.709 limited range,
    chroma the mean of each 2×2 block. Alpha is ignored."""
    r = rgba[..., 0].astype(np.int32)
    g = rgba[..., 1].astype(np.int32)
    b = rgba[..., 2].astype(np.int32)
    y = (_CY[0] * r + _CY[1] * g + _CY[2] * b + ((16 << _S) + (1 << (_S - 1)))) >> _S
    rs = r[0::2, 0::2] + r[1::2, 0::2] + r[0::2, 1::2] + r[1::2, 1::2]
    gs = g[0::2, 0::2] + g[1::2, 0::2] + g[0::2, 1::2] + g[1::2, 1::2]
    bs = b[0::2, 0::2] + b[1::2, 0::2] + b[0::2, 1::2] + b[1::2, 1::2]
    offset = (128 << (_S + 2)) + (1 << (_S + 1))
    u = (_CU[0] * rs + _CU[1] * gs + _CU[2] * bs + offset) >> (_S + 2)
    v = (_CV[0] * rs + _CV[1] * gs + _CV[2] * bs + offset) >> (_S + 2)
    return y.astype(np.uint8), u.astype(np.uint8), v.astype(np.uint8)


# --- the renderer --------------------------------------------------------------------------------


@dataclass
class _Field:
    key: str
    row: int  # top pixel row in the array (origin top-left)
    col: int  # left pixel column
    chars: int


@dataclass
class _Bar:
    key: str  # "L" or "R"
    row0: int  # fill rows row0:row1, columns col0:col1 (array coordinates)
    row1: int
    col0: int
    col1: int
    saved: np.ndarray | None = None  # the static pixels under the bar and its tick


class FrameRenderer:
    """Frames of one run over its world, off-screen (matplotlib Agg, no pyplot, no display).

    ``frame(i)`` with an int is row ``i`` of the trajectory; ``frame(t)`` with a float is
    simulated time ``t`` [s], the pose interpolated between rows. Both return a fresh
    (H, W, 3) uint8 array; ``frame_rgba`` returns a view of the canvas instead.

    Options: ``size`` (width, height) [px]; ``readout`` (the side or bottom panel; None = from
    480×360 up); ``trail`` (the path driven so far, slip and contacts on it); ``estimate`` (the
    controller's pose estimate as a dashed ghost); ``chunk_rows`` (rows of trail baked into the
    cached background at a time). A renderer is not thread-safe.
    """

    def __init__(self, world: "World", trajectory: "Trajectory", size: tuple[int, int] = (800, 600), *,
                 readout: bool | None = None, trail: bool = True, estimate: bool = True, chunk_rows: int = 20):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
        from matplotlib.transforms import Bbox

        self.world, self.trajectory = world, trajectory
        self.samples = RunSamples(world, trajectory)
        self.robot = run_robot(world, trajectory)
        self.layout = lay = compute_layout(world, size, readout)
        self.size = (lay.width, lay.height)
        self.show_trail, self.show_estimate = trail, estimate
        self.chunk_rows = max(1, int(chunk_rows))
        self.ui = min(lay.width / 800.0, lay.height / 600.0)

        self.figure = Figure(figsize=((lay.width + 1e-3) / DPI, (lay.height + 1e-3) / DPI), dpi=DPI,
                             facecolor=COLORS["panel"] if lay.panel != "none" else COLORS["figure"])
        self.canvas = FigureCanvasAgg(self.figure)
        x0, y0, w, h = lay.world_rect
        self.figure.add_artist(self._figure_rect(lay.world_rect, COLORS["figure"], zorder=-1))
        self.ax = ax = self.figure.add_axes((x0 / lay.width, y0 / lay.height, w / lay.width, h / lay.height))
        ax.set_axis_off()

        px = self._px
        self.path, self.waypoints = run_plan(world, trajectory)
        draw_world(ax, world, movable=False, robot=self.robot, scale=px(1.0))
        draw_plan(ax, self.path, self.waypoints, scale=px(1.0), numbers=lay.width >= 400, number_size=px(9.5))
        ax.set_xlim(*lay.xlim)
        ax.set_ylim(*lay.ylim)
        ax.set_aspect("auto")  # the rectangle already has the arena's aspect, to the pixel

        reach = max(self.robot.radius, world.settings.position_tolerance)
        self.current_wp = current_waypoints(trajectory, self.waypoints, world.goal, reach)
        self.contacts = np.asarray(trajectory.contacts, dtype=float).reshape(-1, 3)
        self.contact_xy = contact_points(world, trajectory, self.samples)
        self.slip = np.asarray(trajectory.slip).reshape(-1, 2).any(axis=1)
        self.fields: list[_Field] = []
        self.bars: list[_Bar] = []
        self.atlas: GlyphAtlas | None = None
        if lay.panel != "none":
            self._build_panel()

        self.canvas.draw()  # the static background: world, plan, panel labels
        self._world_bbox = Bbox.from_bounds(x0, y0, w, h)
        self._world_rows_cols = (lay.height - (y0 + h), lay.height - y0, x0, x0 + w)
        self._static = self.canvas.copy_from_bbox(self._world_bbox)
        buf = np.asarray(self.canvas.buffer_rgba())
        for bar in self.bars:
            bar.saved = buf[bar.row0 - 2:bar.row1 + 2, bar.col0 - 1:bar.col1 + 1].copy()
        self._written: dict[int, tuple[str, str]] = {}
        self._yuv: np.ndarray | None = None  # I420 of the background (world: chunk; panel: as written)
        self._yuv_out: np.ndarray | None = None
        self._chunk_key: int | None = None
        self._chunk_bg = None
        self._colors = {k: _rgba(v) for k, v in COLORS.items()}
        m = ax.transData.get_affine().get_matrix()  # metres → display pixels (a pure scale and shift)
        self._affine = (float(m[0, 0]), float(m[0, 2]), float(m[1, 1]), float(m[1, 2]))
        self._make_pens()

    # -- construction helpers

    def _px(self, pixels: float) -> float:
        """A size given in pixels at 800×600, as points at this frame size (never below 55 %)."""
        return pixels * PT * max(self.ui, 0.55)

    def _figure_rect(self, rect: tuple[int, int, int, int], color: str, zorder: float = 1.0):
        """A filled rectangle in display pixels (x0, y0, w, h), origin bottom-left."""
        from matplotlib.patches import Rectangle

        return Rectangle(rect[:2], rect[2], rect[3], transform=None, facecolor=color, edgecolor="none",
                         linewidth=0, antialiased=False, zorder=zorder)

    def _make_pens(self) -> None:
        renderer = self.canvas.get_renderer()
        clip = self.ax.bbox
        k = max(self.ui, 0.55)  # pixel widths scale with the frame, but not below 55 %
        self._marks: list[tuple[float, float, float, float]] = []

        def pen(**kw) -> _Pen:
            for name in ("width_px",):
                if name in kw:
                    kw[name] *= k
            if "dashes_px" in kw:
                kw["dashes_px"] = [d * k for d in kw["dashes_px"]]
            return _Pen(renderer, clip, marks=self._marks, **kw)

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
        r = max(rb.radius, 3.0 / self.layout.scale)  # at least 3 px, for thumbnails
        self.draw_radius = r
        wl = 2 * rb.wheel_radius * r / rb.radius
        ww = max(rb.wheel_width, 2.0 / self.layout.scale)
        half_axle = min(rb.axle_length / 2 * r / rb.radius, r - ww / 2)
        self._wheel_local = [
            np.array([(-wl / 2, s * half_axle - ww / 2), (wl / 2, s * half_axle - ww / 2),
                      (wl / 2, s * half_axle + ww / 2), (-wl / 2, s * half_axle + ww / 2)])
            for s in (1.0, -1.0)  # left, right
        ]
        self._heading_local = np.array([(0.92 * r, 0.0), (0.2 * r, 0.38 * r), (0.2 * r, -0.38 * r)])
        self._poly4 = _polygon_codes(4)
        self._poly3 = _polygon_codes(3)

    # -- the readout panel

    def _build_panel(self) -> None:
        lay = self.layout
        cw, ch = lay.cell
        pad = max(4, int(round(8 * self.ui)))
        baseline = int(round((ch - lay.font_px) / 2 + 0.26 * lay.font_px))
        self.atlas = GlyphAtlas(lay.cell, lay.font_px, baseline,
                                [COLORS["text"], COLORS["warn"], COLORS["muted"], COLORS["ok"]], COLORS["panel"])
        px0, py0, pw, ph = lay.panel_rect
        fig = self.figure
        if lay.panel == "side":
            fig.add_artist(self._figure_rect((px0, py0, 1, ph), "#d1d5db"))
        else:
            fig.add_artist(self._figure_rect((px0, py0 + ph - 1, pw, 1), "#d1d5db"))

        robot = self.robot
        title = f"{self.world.name} · {robot.name}"
        sections: list[list[list[tuple]]] = [[
            [(0, title[:COLUMN_CHARS], "title")],
            [(0, "t", "label"), (3, ("t", 10), "field")],
            [(0, ("target", COLUMN_CHARS), "field")],
            [(0, "ρ", "label"), (3, ("rho", 9), "field"), (13, "m", "unit")],
            [(0, "α", "label"), (3, ("alpha", 9), "field"), (13, "rad", "unit")],
            [(0, "η", "label"), (3, ("eta", 9), "field"), (13, "rad", "unit")],
        ], [
            [(0, "wheels  rad/s", "label"), (15, f"±{robot.max_wheel_speed:.2f}"[:8], "unit")],
            [(0, "L", "label"), (2, "req", "unit"), (6, ("reqL", 6), "field"), (13, "app", "unit"),
             (17, ("appL", 6), "field")],
            [(0, ("L", 0), "bar")],
            [(0, "R", "label"), (2, "req", "unit"), (6, ("reqR", 6), "field"), (13, "app", "unit"),
             (17, ("appR", 6), "field")],
            [(0, ("R", 0), "bar")],
            [(0, ("status", COLUMN_CHARS), "field")],
        ]]
        legend = [("line", COLORS["trail"], "driven")]
        if self.slip.any():
            legend.append(("line", COLORS["slip"], "wheel slip"))
        if self.path is not None:
            legend.append(("dash", COLORS["path"], "planned path"))
        if len(self.waypoints):
            legend.append(("ring", COLORS["waypoint"], "waypoint"))
            legend.append(("ring2", COLORS["current"], "current waypoint"))
        if np.isfinite(self.trajectory.target[:, :2]).any():
            legend.append(("plus", COLORS["target"], "controller target"))
        if len(self.contacts):
            legend.append(("x", COLORS["contact"], "contact"))
        if self.show_estimate and np.isfinite(self.trajectory.estimate[:, :2]).any():
            legend.append(("ghost", COLORS["estimate"], "pose estimate"))
        legend += [("ring", COLORS["start"], "start"), ("ring", COLORS["goal"], "goal")]
        sections.append([[(0, item, "legend")] for item in legend])

        col_w = COLUMN_CHARS * cw
        top = py0 + ph - pad  # display y of the top of the first line
        placed: list[tuple[int, int, list]] = []
        if lay.panel == "side":
            y = top
            for si, sec in enumerate(sections):
                if si and y - (len(sec) + 1) * ch < py0 + pad:
                    break  # no room: leave the legend out
                if si:
                    y -= ch
                for line in sec:
                    placed.append((px0 + pad, y - ch, line))
                    y -= ch
        else:
            for ci, sec in enumerate(sections[:lay.columns]):
                x, y = px0 + pad + ci * (col_w + 2 * pad), top
                for line in sec:
                    if y - ch < py0 + pad // 2:
                        break
                    placed.append((x, y - ch, line))
                    y -= ch
        for x, ybot, line in placed:
            for offset, content, kind in line:
                xx = x + offset * cw
                if kind in ("label", "unit", "title"):
                    fig.text(xx, ybot + baseline, content, transform=None, fontfamily=MONO,
                             fontsize=lay.font_px * PT, ha="left", va="baseline",
                             color=COLORS["muted"] if kind == "unit" else COLORS["text"],
                             fontweight="bold" if kind == "title" else "normal")
                elif kind == "field":
                    key, chars = content
                    self.fields.append(_Field(key, lay.height - (ybot + ch), xx, chars))
                elif kind == "bar":
                    bar_h = max(4, int(round(ch * 0.42)))
                    b0 = ybot + (ch - bar_h) // 2
                    x_start, x_end = xx + 2 * cw, x + col_w - cw
                    fig.add_artist(self._figure_rect((x_start, b0, x_end - x_start, bar_h), COLORS["track"]))
                    mid = (x_start + 1 + x_end - 1) // 2
                    fig.add_artist(self._figure_rect((mid, b0 - 2, 1, bar_h + 4), COLORS["muted"]))
                    self.bars.append(_Bar(content[0], lay.height - (b0 + bar_h) + 1, lay.height - b0 - 1,
                                          x_start + 1, x_end - 1))
                elif kind == "legend":
                    self._legend_entry(xx, ybot, content, baseline)

    def _legend_entry(self, x: int, ybot: int, item: tuple, baseline: int) -> None:
        from matplotlib.lines import Line2D

        style, color, text = item
        lay = self.layout
        cw, ch = lay.cell
        px = self._px
        yc = ybot + ch / 2
        xs = [x + 0.3 * cw, x + 2.7 * cw]
        if style == "line":
            art = Line2D(xs, [yc, yc], transform=None, color=color, linewidth=px(2.4), solid_capstyle="round")
        elif style == "dash":
            art = Line2D(xs, [yc, yc], transform=None, color=color, linewidth=px(1.6), linestyle=(0, (4, 2.5)))
        else:
            marker = {"ring": "o", "ring2": "o", "plus": "+", "x": "x", "ghost": "o"}[style]
            art = Line2D([sum(xs) / 2], [yc], transform=None, linestyle="none", marker=marker,
                         markersize=px(8.5 if style == "ring2" else 8), markerfacecolor="none", markeredgecolor=color,
                         markeredgewidth=px(2.2 if style in ("ring2", "x", "plus") else 1.3))
        self.figure.add_artist(art)
        self.figure.text(x + 4 * cw, ybot + baseline, text, transform=None, fontfamily=MONO,
                         fontsize=lay.font_px * PT, ha="left", va="baseline", color=COLORS["text"])

    # -- public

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

    def _to_i420(self, buf: np.ndarray, planes: np.ndarray, rect: tuple[int, int, int, int]) -> None:
        """Convert the RGBA pixels of ``rect`` (rows r0:r1, columns c0:c1, widened to even
        bounds) into the I420 buffer ``planes``."""
        width, height = self.size
        r0, r1, c0, c1 = rect
        r0, c0 = max(0, r0 - r0 % 2), max(0, c0 - c0 % 2)
        r1, c1 = min(height, r1 + r1 % 2), min(width, c1 + c1 % 2)
        if r1 <= r0 or c1 <= c0:
            return
        n = width * height
        y = planes[:n].reshape(height, width)
        u = planes[n:n + n // 4].reshape(height // 2, width // 2)
        v = planes[n + n // 4:].reshape(height // 2, width // 2)
        y[r0:r1, c0:c1], u[r0 // 2:r1 // 2, c0 // 2:c1 // 2], v[r0 // 2:r1 // 2, c0 // 2:c1 // 2] = \
            rgba_to_i420(buf[r0:r1, c0:c1])

    def close(self) -> None:
        """Drop the figure and the cached backgrounds."""
        self.figure.clear()
        self._static = self._chunk_bg = None

    # -- per frame

    def _to_px(self, pts: np.ndarray) -> np.ndarray:
        sx, tx, sy, ty = self._affine
        out = np.empty(pts.shape[:-1] + (2,))
        out[..., 0] = pts[..., 0] * sx + tx
        out[..., 1] = pts[..., 1] * sy + ty
        return out

    def _circle(self, pen: _Pen, center_px: np.ndarray, radius_px: float) -> None:
        pen.draw(self._circle_vertices * radius_px + center_px, self._circle_codes)

    def _crosses(self, pen: _Pen, centers_px: np.ndarray, half: float, diagonal: bool) -> None:
        if not len(centers_px):
            return
        d = np.array([[-half, -half], [half, half], [-half, half], [half, -half]]) if diagonal else \
            np.array([[-half, 0.0], [half, 0.0], [0.0, -half], [0.0, half]])
        verts = (centers_px[:, None, :] + d[None]).reshape(-1, 2)
        pen.draw(verts, _segment_codes(2 * len(centers_px)))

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
            self._chunk_bg = self.canvas.copy_from_bbox(self._world_bbox)
            self._chunk_key = c
            self._chunk_dirty = None
            if prev is not None and c > prev:
                # what the trail and the contacts added since the previous chunk's start row
                self._chunk_dirty = []
                a = prev * self.chunk_rows
                if self.show_trail and start > 0:
                    pad = max(self.pen_trail.pad, self.pen_slip.pad)
                    self._chunk_dirty.append(_bbox(self._to_px(self.samples.pose[a:start + 1, :2]), pad))
                    t_a = self.samples.t[a] if a > 0 else -math.inf
                    new = (self.contacts[:, 0] > t_a) & (self.contacts[:, 0] <= self.samples.t[start])
                    if new.any():
                        self._chunk_dirty.append(_bbox(self._to_px(self.contact_xy[new]),
                                                       self.marker_px + self.pen_contact.pad))
        else:
            self.canvas.restore_region(self._chunk_bg)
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
        if want_yuv and self._yuv is None:
            self._yuv = np.empty(self.size[0] * self.size[1] * 3 // 2, dtype=np.uint8)
            self._to_i420(buf, self._yuv, (0, self.size[1], 0, self.size[0]))
        elif self._yuv is not None:  # keep the I420 background in step with the RGBA one
            if self._chunk_dirty is None:
                self._to_i420(buf, self._yuv, self._world_rows_cols)
            else:
                for box in self._chunk_dirty:
                    self._to_i420(buf, self._yuv, self._rect(box))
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
                self.pen_box.draw(_closed(self._to_px(box_vertices(size, bpose))), self._poly4)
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
        for local in self._wheel_local:
            self.pen_wheel.draw(_closed(self._to_px(local @ rot + pose[:2])), self._poly4)
        self.pen_heading.draw(_closed(self._to_px(self._heading_local @ rot + pose[:2])), self._poly3)
        moved = [self._rect(box) for box in self._marks]
        if self.atlas is not None:
            self._readout(buf, time, row, pose)
            moved += [(b.row0 - 2, b.row1 + 2, b.col0 - 1, b.col1 + 1) for b in self.bars]
        if not want_yuv:
            return buf
        out = self._yuv_out
        if out is None:
            out = self._yuv_out = np.empty_like(self._yuv)
        np.copyto(out, self._yuv)
        for rect in _merge(moved):
            self._to_i420(buf, out, rect)
        return out

    def _readout(self, buf: np.ndarray, time: float, row: int, pose: np.ndarray) -> None:
        """Write the changing readout values (glyph atlas) and the wheel bars into ``buf``."""
        tr = self.trajectory
        atlas = self.atlas
        assert atlas is not None
        text, warn, muted, ok = COLORS["text"], COLORS["warn"], COLORS["muted"], COLORS["ok"]
        target = tr.target[row]
        known = bool(np.isfinite(target[:2]).all())
        ref = Pose(*target) if known else self.world.goal
        rho, alpha, eta = pose_errors(Pose(*pose), ref)
        if not math.isfinite(ref.theta):
            eta = math.nan
        k = len(self.waypoints)
        wp = int(self.current_wp[row])
        goal = self.world.goal
        if known and k and wp < k and math.hypot(self.waypoints[wp, 0] - target[0],
                                                 self.waypoints[wp, 1] - target[1]) < 1e-3:
            what = f"→ waypoint {wp + 1}/{k}"
        elif known and math.hypot(target[0] - goal.x, target[1] - goal.y) >= 1e-3:
            what = f"→ target ({target[0]:.2f}, {target[1]:.2f})"
        else:
            what = "→ goal"
        req, app, sat = tr.requested[row], tr.applied[row], tr.saturated[row]
        status, status_color = "", text
        outcome = (tr.meta or {}).get("outcome")
        if row == len(tr) - 1 and time >= self.samples.end and isinstance(outcome, str) and outcome:
            status = outcome
            good = outcome.lower().startswith(("reach", "success", "goal", "ok", "pass", "done"))
            status_color = ok if good else warn
        elif tr.bumped[row]:
            status, status_color = "● contact", warn
        elif tr.slip[row].any():
            status, status_color = "wheel slip " + "".join("LR"[i] for i in range(2) if tr.slip[row, i]), warn
        elif sat.any():
            status, status_color = "saturated " + "".join("LR"[i] for i in range(2) if sat[i]), warn

        def num(v: float, fmt: str, width: int) -> str:
            return (format(v, fmt) if math.isfinite(v) else "—").rjust(width)[:width]

        values: dict[str, tuple[str, str]] = {
            "t": (num(time, ".2f", 8) + " s", text),
            "target": (what, muted),
            "rho": (num(rho, ".3f", 9), text),
            "alpha": (num(alpha, "+.3f", 9), text),
            "eta": (num(eta, "+.3f", 9), text),
            "reqL": (num(req[0], "+.2f", 6), warn if sat[0] else text),
            "reqR": (num(req[1], "+.2f", 6), warn if sat[1] else text),
            "appL": (num(app[0], "+.2f", 6), text),
            "appR": (num(app[1], "+.2f", 6), text),
            "status": (status, status_color),
        }
        for i, f in enumerate(self.fields):
            value, color = values[f.key]
            value = value[:f.chars].ljust(f.chars)
            if self._written.get(i) != (value, color):  # the panel is not restored between frames
                atlas.put(buf, f.row, f.col, value, color)
                self._written[i] = (value, color)
                if self._yuv is not None:
                    self._to_i420(buf, self._yuv, (f.row, f.row + atlas.cell_h, f.col, f.col + f.chars * atlas.cell_w))
        limit = self.robot.max_wheel_speed
        for bar in self.bars:
            i = 0 if bar.key == "L" else 1
            buf[bar.row0 - 2:bar.row1 + 2, bar.col0 - 1:bar.col1 + 1] = bar.saved
            mid = (bar.col0 + bar.col1) // 2
            half = (bar.col1 - bar.col0) // 2
            a = float(np.clip(app[i] / limit, -1.0, 1.0)) if limit > 0 and math.isfinite(app[i]) else 0.0
            end = mid + int(round(a * half))
            lo, hi = (end, mid) if end < mid else (mid + 1, end + 1)
            if hi > lo:
                buf[bar.row0:bar.row1, lo:hi] = self._colors["warn" if sat[i] else "bar"]
            q = float(np.clip(req[i] / limit, -1.0, 1.0)) if limit > 0 and math.isfinite(req[i]) else 0.0
            tick = min(max(mid + int(round(q * half)), bar.col0), bar.col1 - 2)
            buf[bar.row0 - 2:bar.row1 + 2, tick:tick + 2] = self._colors["warn" if sat[i] else "text"]
