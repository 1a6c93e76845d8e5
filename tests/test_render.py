"""Off-screen rendering: frames, videos, summary and plan figures, from synthetic trajectories."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from sandbox.geometry import Pose
from sandbox.kinematics import inverse_kinematics, odometry_arc, pose_errors
from sandbox.trajectory import Trajectory, TrajectoryRecorder
from sandbox.world import load_world

REPO = Path(__file__).resolve().parent.parent


def synthetic_run(world, points, duration: float = 4.0, hz: int = 20, box_push: float = 0.0) -> Trajectory:
    """A go-to-point drive through ``points`` (x, y), integrated with odometry_arc; boxes slide
    along +x at ``box_push`` [m/s]; contacts, slip and saturation sprinkled in."""
    robot = world.robot
    r, d, limit = robot.wheel_radius, robot.axle_length, robot.max_wheel_speed
    boxes = [(o.center[0], o.center[1], o.angle) for o in world.obstacles if o.movable]
    rec = TrajectoryRecorder(box_count=len(boxes))
    pose, estimate = world.start, world.start
    j, dt = 0, 1.0 / hz
    for k in range(int(round(duration * hz)) + 1):
        goal = points[j]
        rho, alpha, _ = pose_errors(pose, Pose(goal[0], goal[1], 0.0))
        if rho < 0.04 and j < len(points) - 1:
            j += 1
        req = inverse_kinematics(0.5 * rho, 4.0 * alpha, r, d) if k else (0.0, 0.0)
        scale = max(1.0, max(abs(q) for q in req) / limit)  # keep the curvature when saturating
        app = tuple(q / scale for q in req)
        rec.rows["t"].append(k * dt)
        rec.rows["pose"].append(tuple(pose))
        rec.rows["requested"].append(req)
        rec.rows["applied"].append(app)
        rec.rows["saturated"].append(tuple(abs(q) > limit for q in req))
        rec.rows["encoders"].append((0, 0))
        rec.rows["slip"].append((k % 23 == 5, False))
        rec.rows["bumped"].append(k % 30 == 10)
        rec.rows["target"].append((goal[0], goal[1], math.nan))
        rec.rows["estimate"].append(tuple(estimate))
        if k % 30 == 10:
            rec.contacts.append((k * dt, -1, 0.01))
        rec.boxes.append([(x + box_push * k * dt, y, a) for x, y, a in boxes])
        pose = odometry_arc(pose, app[0], app[1], dt, r, d)
        estimate = odometry_arc(estimate, app[0] * 1.02, app[1], dt, r, d)
    meta = {"world": world.name, "robot": robot.name, "outcome": "reached goal",
            "waypoints": [[x, y, math.nan] for x, y in points[:-1]],
            "plan_path": [[world.start.x, world.start.y]] + [list(p) for p in points]}
    return rec.build(meta)


@pytest.fixture(scope="module")
def cluttered():
    return load_world("cluttered")


@pytest.fixture(scope="module")
def run(cluttered):
    return synthetic_run(cluttered, [(0.3, 0.9), (0.75, 0.75), (1.2, 1.05)], duration=4.0)


@pytest.fixture(scope="module")
def renderer(cluttered, run):
    from sandbox.render import FrameRenderer

    return FrameRenderer(cluttered, run, size=(800, 600))


ROBOT_RGB = np.array([0xE8, 0x59, 0x0C])


def robot_mask(img: np.ndarray, tol: int = 40) -> np.ndarray:
    return np.abs(img.astype(int) - ROBOT_RGB).sum(axis=2) < tol


# --- frames --------------------------------------------------------------------------------------


def test_frame_is_rgb_uint8_of_the_requested_size(cluttered, run, renderer):
    from sandbox.render import FrameRenderer

    img = renderer.frame(0)
    assert img.shape == (600, 800, 3) and img.dtype == np.uint8
    for size in [(320, 240), (333, 201), (1280, 720)]:
        small = FrameRenderer(cluttered, run, size=size).frame(1.5)
        assert small.shape == (size[1], size[0], 3) and small.dtype == np.uint8


def test_projection_agrees_with_the_world_drawing(cluttered, renderer):
    from sandbox.render.frame import COLORS

    disc = next(o for o in cluttered.obstacles if o.kind == "circle")
    col, row = np.round(renderer.project(disc.center)).astype(int)
    grey = np.array([int(COLORS["obstacle"][i:i + 2], 16) for i in (1, 3, 5)])
    img = renderer.frame(0)
    assert np.abs(img[row, col].astype(int) - grey).sum() < 12
    # y up in the world is up in the picture; the arena's corners land inside the frame
    (c0, r0), (c1, r1) = renderer.project(np.array(cluttered.bounds).reshape(2, 2))
    assert c1 > c0 and r1 < r0 and 0 <= c0 < c1 <= 800 and 0 <= r1 < r0 <= 600
    disp = renderer.ax.transData.transform([disc.center])[0]
    assert np.allclose(renderer.project(disc.center), (disp[0], 600 - disp[1]))


def test_robot_is_drawn_where_its_pose_says_and_moves_with_it(renderer, run):
    rows = [0, 30, len(run) - 1]
    centres = []
    for row in rows:
        img = renderer.frame(row)
        col, r = np.round(renderer.project(run.pose[row, :2])).astype(int)
        assert robot_mask(img)[r, col], f"row {row}: pixel at the projected pose is {img[r, col]}"
        ys, xs = np.nonzero(robot_mask(img))
        centres.append((xs.mean(), ys.mean()))
        # the body's pixels gather around the pose (the white heading wedge shifts them back a little)
        assert math.hypot(xs.mean() - col, ys.mean() - r) < 4.0
    moved = math.dist(centres[0], centres[1])
    expected = float(np.hypot(*(renderer.project(run.pose[30, :2]) - renderer.project(run.pose[0, :2]))))
    assert expected > 30 and abs(moved - expected) < 4.0
    # where the robot was at row 0 there is no robot any more at row 30
    col0, r0 = np.round(renderer.project(run.pose[0, :2])).astype(int)
    assert not robot_mask(renderer.frame(30))[r0, col0]


def test_pose_is_interpolated_between_rows(cluttered):
    from sandbox.render import FrameRenderer

    slow = synthetic_run(cluttered, [(0.3, 0.9)], duration=4.0, hz=2)  # rows 0.5 s apart: far apart on screen
    fr = FrameRenderer(cluttered, slow, size=(800, 600))
    a, b = fr.project(slow.pose[2, :2]), fr.project(slow.pose[3, :2])
    assert np.hypot(*(b - a)) > 12
    ys, xs = np.nonzero(robot_mask(fr.frame(float(0.5 * (slow.t[2] + slow.t[3])))))
    mid = 0.5 * (a + b)
    assert math.hypot(xs.mean() - mid[0], ys.mean() - mid[1]) < 3.0


def test_frames_are_identical_whatever_the_order_of_access(cluttered, run, renderer):
    from sandbox.render import FrameRenderer

    other = FrameRenderer(cluttered, run, size=(800, 600))
    sequence = [other.frame(k / 10) for k in range(0, 41, 7)]
    again = [renderer.frame(k / 10) for k in reversed(range(0, 41, 7))][::-1]
    for a, b in zip(sequence, again):
        assert np.array_equal(a, b)
    assert not np.array_equal(sequence[0], sequence[-1])


@pytest.mark.parametrize("world_name", ["cluttered", "push"])
def test_incremental_i420_equals_converting_the_whole_frame(world_name):
    """The MP4 path converts only what moved; any pixel drawn outside the tracked regions
    would leave a stale value here."""
    from sandbox.render import FrameRenderer
    from sandbox.render.frame import rgba_to_i420
    from sandbox.render.video import frame_times

    world = load_world(world_name)
    points = [(0.3, 0.9), (0.75, 0.75)] if world_name == "cluttered" else [(1.3, 0.5)]
    run = synthetic_run(world, points, duration=3.0, box_push=0.05 if world_name == "push" else 0.0)
    fr = FrameRenderer(world, run, size=(640, 480))
    times = list(frame_times(run, fps=30))
    for t in times + [times[50], times[7], times[80], times[3]]:  # in order, then jumping about
        fast = fr.frame_yuv420(float(t)).copy()
        y, u, v = rgba_to_i420(fr.frame_rgba(float(t)))
        assert np.array_equal(fast, np.concatenate([y.ravel(), u.ravel(), v.ravel()])), f"t = {t}"


def test_converting_rectangles_in_one_pass_gives_the_bytes_of_converting_the_whole_frame():
    from sandbox.render._yuv import convert_rects, rgba_to_i420

    rng = np.random.default_rng(5)
    height, width = 60, 80
    rgba = rng.integers(0, 256, size=(height, width, 4), dtype=np.uint8)
    whole = np.concatenate([plane.ravel() for plane in rgba_to_i420(rgba)])
    for _ in range(50):  # odd bounds, overlaps, rectangles off the frame or empty
        rects = []
        for _ in range(int(rng.integers(1, 6))):
            r0, c0 = int(rng.integers(-4, height)), int(rng.integers(-4, width))
            rects.append((r0, r0 + int(rng.integers(-2, 30)), c0, c0 + int(rng.integers(-2, 30))))
        planes = np.zeros_like(whole)
        convert_rects(rgba, planes, rects)
        touched = np.zeros((height, width), dtype=bool)
        for r0, r1, c0, c1 in rects:  # widened to even bounds, clipped
            touched[max(0, r0 - r0 % 2):max(0, r1 + r1 % 2), max(0, c0 - c0 % 2):max(0, c1 + c1 % 2)] = True
        chroma = touched[::2, ::2].ravel()
        mask = np.concatenate([touched.ravel(), chroma, chroma])
        assert np.array_equal(planes[mask], whole[mask]) and not planes[~mask].any(), rects


def test_the_glyph_atlas_colours_are_the_glyphs_drawn_in_each_colour():
    """The atlas draws its glyphs once and blends each colour from their coverage with the Agg
    blender's arithmetic: the same bytes as drawing the glyphs in that colour."""
    from sandbox.render._glyphs import GlyphAtlas, rendered_tiles
    from sandbox.render._style import COLORS

    colors = (COLORS["text"], COLORS["warn"])
    atlas = GlyphAtlas((9, 19), 12.5, 5, colors, COLORS["panel"], weight="bold")
    for k, color in enumerate(colors):
        assert np.array_equal(atlas.tiles[k], rendered_tiles((9, 19), 12.5, 5, color, COLORS["panel"], "bold"))


def test_pushed_boxes_are_drawn_where_they_are_now():
    from sandbox.render import FrameRenderer
    from sandbox.render.frame import COLORS

    world = load_world("push")
    run = synthetic_run(world, [(0.5, 0.5)], duration=2.0, box_push=0.1)
    fr = FrameRenderer(world, run, size=(800, 600))
    box = np.array([int(COLORS["box"][i:i + 2], 16) for i in (1, 3, 5)])
    upper = next(o for o in world.obstacles if o.name == "upper box")
    start, end = np.array(upper.center), np.array(upper.center) + (0.2, 0.0)
    img0, img1 = fr.frame(0), fr.frame(len(run) - 1)
    for img, here, gone in ((img0, start, end), (img1, end, start)):
        c, r = np.round(fr.project(here)).astype(int)
        assert np.abs(img[r, c].astype(int) - box).sum() < 30
        c, r = np.round(fr.project(gone)).astype(int)
        assert np.abs(img[r, c].astype(int) - box).sum() > 60


def test_readout_changes_with_time_and_thumbnails_have_none(cluttered, run, renderer):
    from sandbox.render import FrameRenderer

    x0, _, pw, _ = renderer.layout.panel_rect
    assert renderer.layout.panel in ("side", "bottom") and pw > 0
    a, b = renderer.frame(1.0), renderer.frame(2.0)
    panel_a, panel_b = a[:, x0 + 1:], b[:, x0 + 1:]
    assert not np.array_equal(panel_a, panel_b)
    assert FrameRenderer(cluttered, run, size=(320, 240)).layout.panel != "none"  # the notebooks' inline size
    assert FrameRenderer(cluttered, run, size=(240, 180)).layout.panel == "none"


def test_bad_inputs_are_refused(cluttered, run, renderer):
    from sandbox.render import FrameRenderer

    with pytest.raises(IndexError):
        renderer.frame(len(run))
    with pytest.raises(ValueError):
        renderer.frame(float("nan"))
    empty = TrajectoryRecorder().build()
    with pytest.raises(ValueError, match="empty"):
        FrameRenderer(cluttered, empty)


def _as_recorded(trajectory: Trajectory, n: int) -> Trajectory:
    """The record of a live run after ``n`` rows, as Simulation.trajectory() gives it: the last
    row is the current state, without a command, target or estimate yet."""
    from dataclasses import fields

    cols = {f.name: np.array(getattr(trajectory, f.name)[:n]) for f in fields(trajectory)
            if f.name not in ("contacts", "meta")}
    cols["requested"][-1] = cols["saturated"][-1] = 0
    cols["target"][-1] = cols["estimate"][-1] = math.nan
    contacts = trajectory.contacts[trajectory.contacts[:, 0] <= trajectory.t[n - 1]]
    return Trajectory(contacts=contacts, meta=trajectory.meta, **cols)


@pytest.mark.parametrize("world_name", ["cluttered", "push"])
def test_set_trajectory_gives_the_frames_of_a_fresh_renderer(world_name):
    """One renderer kept through a growing run (legend entries appearing on the way), a shorter
    run, a run changed halfway and another start and goal: every frame, RGB and I420, is the one
    a new renderer gives, and the glyph atlas is built once."""
    from dataclasses import replace

    from sandbox.render import FrameRenderer

    world = load_world(world_name)
    points = [(0.3, 0.9), (0.75, 0.75)] if world_name == "cluttered" else [(1.3, 0.5)]
    full = synthetic_run(world, points, duration=3.0, box_push=0.05 if world_name == "push" else 0.0)
    options = dict(size=(480, 360), chunk_rows=4)
    live = FrameRenderer(world, _as_recorded(full, 1), **options)
    atlas = live.atlas

    def check(trajectory, world=world, probes=()):
        fresh = FrameRenderer(world, trajectory, **options)
        for at in (len(trajectory) - 1, *probes):
            assert np.array_equal(live.frame(at), fresh.frame(at)), f"{len(trajectory)} rows, at {at}"
            assert np.array_equal(live.frame_yuv420(at), fresh.frame_yuv420(at)), f"{len(trajectory)} rows, at {at}"
        fresh.close()

    for n in range(2, len(full) + 1):
        live.set_trajectory(_as_recorded(full, n))
        live.frame_yuv420(n - 1)
        if n in (2, 6, 12, 33, len(full)):  # the first target, slip, contact; chunks in between
            check(live.trajectory, probes=(0.4, n // 2))
    shorter = _as_recorded(full, 30)
    live.set_trajectory(shorter)
    check(shorter, probes=(1.0,))
    live.set_trajectory(full)
    live.frame(-1)
    later = np.arange(len(full))[:, None] >= 20
    moved = replace(full, pose=full.pose + np.where(later, (0.02, 0.03, 0.0), 0.0))  # the contacts move too
    live.set_trajectory(moved)
    check(moved, probes=(0.5, 2.0))
    retargeted = replace(moved, target=np.where(later, (world.goal.x, world.goal.y, math.nan), moved.target))
    live.set_trajectory(retargeted)  # the same poses, driving to the goal instead of the waypoint
    check(retargeted, probes=(1.2,))
    elsewhere = replace(world, start=Pose(world.start.x + 0.05, world.start.y, 0.3))
    live.set_trajectory(full, elsewhere)
    assert live.world is elsewhere
    check(full, elsewhere)
    assert live.atlas is atlas


# --- videos --------------------------------------------------------------------------------------


def test_frame_times_follow_simulated_time(run):
    from sandbox.render.video import frame_times, gif_durations

    times = frame_times(run, fps=10, speedup=2.0)
    assert len(times) == 21 and times[0] == run.t[0] and times[-1] == run.t[-1]
    assert np.allclose(np.diff(times), 0.2)
    assert len(frame_times(run, fps=30, speedup=0.7)) == math.ceil(4.0 * 30 / 0.7) + 1
    assert sum(gif_durations(30, 30)) == 1000
    one_row = synthetic_run(load_world("empty"), [(1.0, 1.0)], duration=0.0)
    assert len(one_row) == 1 and list(frame_times(one_row)) == [0.0]


def _decode(path: Path) -> tuple[dict, list[np.ndarray]]:
    import imageio_ffmpeg

    gen = imageio_ffmpeg.read_frames(str(path))
    meta = next(gen)
    w, h = meta["size"]
    return meta, [np.frombuffer(f, np.uint8).reshape(h, w, 3) for f in gen]


def test_mp4_decodes_with_the_expected_frames_and_duration(tmp_path, cluttered, run):
    from sandbox.render import FrameRenderer, render_video
    from sandbox.render.video import frame_times

    out = render_video(cluttered, run, tmp_path / "run.mp4", fps=10, speedup=2.0, size=(480, 360), progress=False)
    meta, frames = _decode(out)
    assert len(frames) == 21
    assert meta["fps"] == 10 and meta["size"] == (480, 360)
    assert abs(meta["duration"] - 2.1) < 0.05
    reference = FrameRenderer(cluttered, run, size=(480, 360)).frame(float(frame_times(run, 10, 2.0)[10]))
    assert np.abs(frames[10].astype(int) - reference).mean() < 4.0  # lossy, but the same picture

    again = render_video(cluttered, run, tmp_path / "again.mp4", fps=10, speedup=2.0, size=(480, 360),
                         progress=False)
    assert out.read_bytes() == again.read_bytes()  # deterministic encode


def test_mp4_needs_even_sizes_and_known_suffixes(tmp_path, cluttered, run):
    from sandbox.render import render_video

    with pytest.raises(ValueError, match="even"):
        render_video(cluttered, run, tmp_path / "odd.mp4", size=(321, 240), progress=False)
    with pytest.raises(ValueError, match="mp4"):
        render_video(cluttered, run, tmp_path / "run.avi", progress=False)


def test_gif_opens_with_pillow_with_the_right_timing(tmp_path, cluttered, run):
    from PIL import Image, ImageSequence

    from sandbox.render import FrameRenderer, render_video

    out = render_video(cluttered, run, tmp_path / "run.gif", fps=10, speedup=2.0, size=(480, 360), progress=False)
    with Image.open(out) as im:
        assert im.size == (480, 360)
        assert im.n_frames == 21  # the clock in the readout changes every frame
        frames = [(f.info["duration"], np.asarray(f.convert("RGB"))) for f in ImageSequence.Iterator(im)]
    assert sum(d for d, _ in frames) == 2100
    reference = FrameRenderer(cluttered, run, size=(480, 360)).frame(run.t[-1].item())
    assert np.abs(frames[-1][1].astype(int) - reference).mean() < 4.0


def test_png_frames_are_the_frames(tmp_path, cluttered, run):
    from PIL import Image

    from sandbox.render import FrameRenderer, save_frames_png

    paths = save_frames_png(cluttered, run, tmp_path / "frames", fps=5, speedup=4.0, size=(320, 240))
    assert len(paths) == 6 and paths[0].name == "frame_00000.png"
    expected = FrameRenderer(cluttered, run, size=(320, 240)).frame(1.6)
    assert np.array_equal(np.asarray(Image.open(paths[2]).convert("RGB")), expected)


def test_html5_video_for_notebooks(cluttered, run):
    from sandbox.render import render_html5_video

    video = render_html5_video(cluttered, run, fps=5, speedup=4.0, size=(320, 240))
    assert video.mp4[4:8] == b"ftyp"
    assert video._repr_html_().startswith("<video") and "base64," in video.html


# --- figures -------------------------------------------------------------------------------------


def test_summary_figure_and_repr_png(tmp_path, cluttered, run):
    from PIL import Image

    from sandbox.render import save_summary_figure

    out = save_summary_figure(cluttered, run, tmp_path / "summary.png")
    with Image.open(out) as im:
        assert im.size == (1200, 660)
        img = np.asarray(im.convert("RGB"))
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 50  # something was drawn
    png = run._repr_png_()  # the world is found from meta["world"]
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    assert run._repr_png_() == png
    orphan = Trajectory(**{k: getattr(run, k) for k in ("t", "pose", "requested", "applied", "saturated", "encoders",
                                                        "slip", "bumped", "target", "estimate")})
    assert orphan._repr_png_()[:4] == b"\x89PNG"  # no world known: the trajectory alone


def test_plan_figure(tmp_path, cluttered):
    from PIL import Image

    from sandbox.render import save_plan_figure

    path = np.array([[0.15, 0.15], [0.3, 0.9], [1.85, 1.85]])
    result = SimpleNamespace(path=path, waypoints=(Pose(0.3, 0.9, math.nan), Pose(1.85, 1.85, 0.78)),
                             solved=False, planner="RRTConnect", length=2.4, message="timed out")
    out = save_plan_figure(cluttered, result, tmp_path / "plan.png")
    with Image.open(out) as im:
        assert im.size[0] > 300 and im.size[1] > 300


def test_plan_figure_shows_each_footprint_and_the_ticks_in_view(tmp_path, cluttered):
    """The footprints are one collection (not a patch each) and only the ticks in view are made:
    the figure still shows a tinted footprint at every waypoint and the same tick labels."""
    from matplotlib.collections import PatchCollection
    from matplotlib.ticker import AutoLocator
    from PIL import Image

    from sandbox.render.frame import COLORS
    from sandbox.render.plan import plan_figure

    waypoints = (Pose(0.3, 0.9, math.nan), Pose(1.2, 1.1, math.nan), Pose(1.85, 1.85, 0.78))
    result = SimpleNamespace(path=np.array([[0.15, 0.15]] + [w[:2] for w in waypoints]), waypoints=waypoints,
                             solved=True, planner="RRTConnect", length=2.6, message="found")
    fig = plan_figure(cluttered, result)
    ax = fig.axes[0]
    (footprints,) = [c for c in ax.collections if isinstance(c, PatchCollection)]
    boxes = np.array([[p.vertices.min(axis=0), p.vertices.max(axis=0)] for p in footprints.get_paths()])
    assert np.allclose(boxes.mean(axis=1), [w[:2] for w in waypoints], atol=1e-6)  # centred on each waypoint
    assert np.allclose((boxes[:, 1] - boxes[:, 0]) / 2, cluttered.robot.radius, atol=1e-6)  # the footprint radius
    for axis, (low, high) in ((ax.xaxis, ax.get_xlim()), (ax.yaxis, ax.get_ylim())):
        expected = [t for t in AutoLocator().tick_values(low, high) if low <= t <= high]
        assert list(axis.get_majorticklocs()) == pytest.approx(expected)
    fig.savefig(tmp_path / "plan.png")
    image = np.asarray(Image.open(tmp_path / "plan.png").convert("RGB")).astype(int)
    floor = np.array([int(COLORS["floor"][i:i + 2], 16) for i in (1, 3, 5)])
    for w in waypoints:  # inside the footprint, off the path line and the waypoint marker: tinted, not floor
        x, y = ax.transData.transform((w.x, w.y - 0.7 * cluttered.robot.radius))
        pixel = image[image.shape[0] - int(round(y)), int(round(x))]
        assert 3 < np.abs(pixel - floor).sum() < 80, (w, pixel)


# --- headless and light --------------------------------------------------------------------------


def test_renders_without_a_display_and_without_pyplot(tmp_path):
    code = f"""
import sys, math
sys.path.insert(0, {str(REPO / 'tests')!r})
from test_render import synthetic_run
from sandbox.world import load_world
import sandbox.render
assert "matplotlib" not in sys.modules, "importing sandbox.render must not import matplotlib"
from sandbox.render import FrameRenderer, save_summary_figure
world = load_world("doorway")
run = synthetic_run(world, [(0.6, 0.6), (1.4, 0.9)], duration=1.0)
img = FrameRenderer(world, run, size=(400, 300)).frame(0.5)
assert img.shape == (300, 400, 3)
save_summary_figure(world, run, {str(tmp_path / 'headless.png')!r})
assert "matplotlib.pyplot" not in sys.modules
print("ok")
"""
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "MPLBACKEND")}
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120,
                          cwd=str(REPO))
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "ok"


def test_progress_bar_writes_a_few_lines_when_not_on_a_terminal():
    import io

    from sandbox.render.video import Progress

    stream = io.StringIO()
    bar = Progress(8, "run.mp4", stream=stream)
    for _ in range(8):
        bar.update()
    bar.close()
    lines = stream.getvalue().splitlines()
    assert len(lines) == 4 and lines[-1].startswith("run.mp4 100%") and "8/8 frames" in lines[-1]
    quiet = io.StringIO()
    off = Progress(8, "run.mp4", enabled=False, stream=quiet)
    off.update(8)
    off.close()
    assert quiet.getvalue() == ""
