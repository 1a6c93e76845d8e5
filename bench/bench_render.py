"""Rendering speed: drawing, encoding and end-to-end frames per second for an MP4 of a run.

    .venv/bin/python bench/bench_render.py                # 60 s of cluttered.toml, 30 fps, 800×600
    .venv/bin/python bench/bench_render.py --seconds 20 --size 1280x720 --gif --repeat 5

A synthetic 60 s trajectory (20 Hz control, a go-to-point drive back and forth through the free
space of worlds/cluttered.toml) stands in for a physics run. Wall-clock frames per second
depend on what else the machine runs, so the CPU time per frame is printed as well
(this process plus ffmpeg). The encoder alone (the same ffmpeg command fed ready I420 frames)
and the end-to-end render are run ``--repeat`` times, alternately; their medians and the ratio
of end to end to the encoder alone are printed, in frames per second (wall) and in CPU per
frame, with the load average. Then the plan figure of ``sandbox plan maze`` (PNG, warm: the
median of ``--repeat`` saves after a first one) beside a reference from the same run: the same
size of figure with one empty axes, saved the same way (what any matplotlib PNG costs).
Not a test: nothing is asserted.
"""

from __future__ import annotations

import argparse
import math
import os
import resource
import statistics
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from sandbox.geometry import Pose  # noqa: E402
from sandbox.kinematics import inverse_kinematics, odometry_arc, pose_errors  # noqa: E402
from sandbox.trajectory import Trajectory, TrajectoryRecorder  # noqa: E402
from sandbox.world import World, load_world  # noqa: E402

ROUTE = [(0.75, 0.25), (1.2, 0.65), (1.15, 1.2), (1.35, 1.3), (1.7, 1.3), (1.85, 1.85)]


def synthetic_run(world: World, seconds: float = 60.0, hz: int = 20) -> Trajectory:
    """Drive the route there and back until ``seconds`` [s] have passed; odometry drifts 2 %."""
    robot = world.robot
    r, d, limit = robot.wheel_radius, robot.axle_length, robot.max_wheel_speed
    points = ROUTE + ROUTE[-2::-1] + [(world.start.x, world.start.y)]
    rec = TrajectoryRecorder()
    pose = estimate = world.start
    j, dt = 0, 1.0 / hz
    for k in range(int(round(seconds * hz)) + 1):
        goal = points[j % len(points)]
        rho, alpha, _ = pose_errors(pose, Pose(goal[0], goal[1], 0.0))
        if rho < 0.05:
            j += 1
        req = inverse_kinematics(0.6 * rho, 3.0 * alpha, r, d) if k else (0.0, 0.0)
        scale = max(1.0, max(abs(q) for q in req) / limit)  # keep the curvature when saturating
        app = tuple(q / scale for q in req)
        rec.rows["t"].append(k * dt)
        rec.rows["pose"].append(tuple(pose))
        rec.rows["requested"].append(req)
        rec.rows["applied"].append(app)
        rec.rows["saturated"].append(tuple(abs(q) > limit for q in req))
        rec.rows["encoders"].append((0, 0))
        rec.rows["slip"].append((False, False))
        rec.rows["bumped"].append(False)
        rec.rows["target"].append((goal[0], goal[1], math.nan))
        rec.rows["estimate"].append(tuple(estimate))
        pose = odometry_arc(pose, app[0], app[1], dt, r, d)
        estimate = odometry_arc(estimate, app[0] * 1.02, app[1], dt, r, d)
    path = [[world.start.x, world.start.y]] + [list(p) for p in ROUTE]
    return rec.build({"world": world.name, "robot": robot.name, "outcome": "synthetic run",
                      "waypoints": [[x, y, math.nan] for x, y in ROUTE[:-1]], "plan_path": path})


def cpu() -> float:
    """CPU seconds used so far by this process and its finished children (ffmpeg)."""
    me, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def figure_times(save, repeat: int) -> tuple[float, float, float]:
    """(first wall, median wall, median CPU) [s] of ``save()`` called 1 + ``repeat`` times."""
    t0 = time.perf_counter()
    save()
    first = time.perf_counter() - t0
    walls, cpus = [], []
    for _ in range(max(1, repeat)):
        t0, c0 = time.perf_counter(), cpu()
        save()
        walls.append(time.perf_counter() - t0)
        cpus.append(cpu() - c0)
    return first, statistics.median(walls), statistics.median(cpus)


def bench_plan_figure(repeat: int, folder: Path) -> None:
    """The plan figure of ``sandbox plan maze`` against an empty figure of the same size."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from sandbox.planning import plan
    from sandbox.render.plan import plan_figure, save_plan_figure

    world = load_world("maze")
    result = plan(world)
    size = plan_figure(world, result).get_size_inches()

    def empty() -> None:
        fig = Figure(figsize=size, dpi=100, facecolor="white")
        FigureCanvasAgg(fig)
        fig.add_axes((0.1, 0.1, 0.8, 0.8))
        fig.savefig(folder / "empty.png", dpi=100)

    load = os.getloadavg()[0]
    plan_first, plan_wall, plan_cpu = figure_times(lambda: save_plan_figure(world, result, folder / "plan.png"), repeat)
    _, empty_wall, empty_cpu = figure_times(empty, repeat)
    print(f"plan figure (maze, {size[0] * 100:.0f}×{size[1] * 100:.0f} px PNG): first {plan_first:.3f} s; warm "
          f"{plan_wall:.3f} s wall, {plan_cpu:.3f} s CPU (median of {max(1, repeat)}); an empty figure of that size "
          f"{empty_wall:.3f} s wall, {empty_cpu:.3f} s CPU ({plan_wall / empty_wall:.1f}× in wall); load average "
          f"{load:.2f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--world", default="cluttered")
    parser.add_argument("--seconds", type=float, default=60.0, help="simulated time [s]")
    parser.add_argument("--fps", type=float, default=30.0)
    parser.add_argument("--size", default="800x600", help="WIDTHxHEIGHT [px]")
    parser.add_argument("--preset", default="veryfast", help="libx264 preset")
    parser.add_argument("--gif", action="store_true", help="also time a GIF of the same run")
    parser.add_argument("--keep", type=Path, help="write the MP4 here instead of a temporary file")
    parser.add_argument("--repeat", type=int, default=3, help="runs of the encoder alone and of the end to end")
    parser.add_argument("--quick", action="store_true", help="1 s at 160×120: does the benchmark still work?")
    args = parser.parse_args()
    if args.quick:
        args.seconds, args.size, args.repeat = 1.0, "160x120", 1
    size = tuple(int(v) for v in args.size.lower().split("x"))

    from sandbox.render import FrameRenderer, render_video
    from sandbox.render.video import FFmpegWriter, ffmpeg_command, frame_times

    world = load_world(args.world)
    run = synthetic_run(world, args.seconds)
    times = frame_times(run, args.fps)
    n = len(times)
    print(f"{world.name}: {args.seconds:g} s simulated, {len(run)} rows, {n} frames at {args.fps:g} fps, "
          f"{size[0]}×{size[1]}, libx264 {args.preset}")

    t0, c0 = time.perf_counter(), cpu()
    renderer = FrameRenderer(world, run, size=size)
    setup = time.perf_counter() - t0
    t0, c0 = time.perf_counter(), cpu()
    for t in times:
        renderer.frame_rgba(float(t))
    draw_s, draw_cpu = time.perf_counter() - t0, cpu() - c0

    renderer = FrameRenderer(world, run, size=size)
    t0, c0 = time.perf_counter(), cpu()
    for t in times:
        renderer.frame_yuv420(float(t))
    yuv_s, yuv_cpu = time.perf_counter() - t0, cpu() - c0
    renderer = FrameRenderer(world, run, size=size)
    keep = [renderer.frame_yuv420(float(t)).copy() for t in times[:300]]  # for the encoder alone

    load_before = os.getloadavg()
    encoder: list[tuple[float, float]] = []
    end_to_end: list[tuple[float, float]] = []
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "bench.mp4"
        target = args.keep or Path(tmp) / "run.mp4"
        for _ in range(max(1, args.repeat)):  # alternately, so that both see the same load
            t0, c0 = time.perf_counter(), cpu()
            writer = FFmpegWriter(ffmpeg_command(out, size, args.fps, preset=args.preset), size[0] * size[1] * 3 // 2)
            for k in range(n):
                writer.write(keep[k % len(keep)])
            writer.close()
            encoder.append((time.perf_counter() - t0, cpu() - c0))

            t0, c0 = time.perf_counter(), cpu()
            render_video(world, run, target, fps=args.fps, size=size, progress=False, preset=args.preset)
            end_to_end.append((time.perf_counter() - t0, cpu() - c0))
        mp4_bytes = target.stat().st_size

        if args.gif:
            t0 = time.perf_counter()
            gif = render_video(world, run, Path(tmp) / "run.gif", fps=args.fps, size=size, progress=False)
            gif_s, gif_bytes = time.perf_counter() - t0, gif.stat().st_size
    load_after = os.getloadavg()
    enc_s, enc_cpu = (statistics.median(v) for v in zip(*encoder))
    e2e_s, e2e_cpu = (statistics.median(v) for v in zip(*end_to_end))

    def row(name: str, seconds: float, cpu_s: float | None = None) -> None:
        extra = f"   {1000 * cpu_s / n:5.2f} ms CPU/frame" if cpu_s is not None else ""
        print(f"  {name:<28} {n / seconds:7.0f} frames/s   ({seconds:6.2f} s){extra}")

    print(f"  {'renderer set-up':<28} {setup:7.2f} s (static world, glyph atlas)")
    row("drawing (blitted, RGBA)", draw_s, draw_cpu)
    row("drawing + I420 of changes", yuv_s, yuv_cpu)
    row("encoding (pipe + libx264)", enc_s, enc_cpu)
    row("end to end (render_video)", e2e_s, e2e_cpu)
    print(f"  end to end / encoder alone:  {enc_s / e2e_s:.2f}× in frames/s (wall), {enc_cpu / e2e_cpu:.2f}× in CPU "
          f"per frame (medians of {len(encoder)} alternate runs each; the renderer's set-up included); load average "
          f"{load_before[0]:.2f} before, {load_after[0]:.2f} after")
    print(f"  MP4 {mp4_bytes / 1e6:.2f} MB for {n / args.fps:.1f} s of video"
          + (f"; written to {args.keep}" if args.keep else ""))
    if args.gif:
        print(f"  {'GIF end to end':<28} {n / gif_s:7.0f} frames/s   ({gif_s:6.2f} s), {gif_bytes / 1e6:.2f} MB")
    with tempfile.TemporaryDirectory() as tmp:
        bench_plan_figure(args.repeat if not args.quick else 1, Path(tmp))


if __name__ == "__main__":
    main()
