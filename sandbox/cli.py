"""The ``sandbox`` command. Each sub-command is a small function; heavy modules load lazily.

Bad input (a world file, a submission, an impossible plan) is answered with one line on stderr
and exit status 2, never a traceback from our internals.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Callable, Sequence

from .cli_args import ascii_name
from .errors import InputError

__all__ = [
    "EXIT_BAD_INPUT", "UserError", "build_parser", "cmd_demo", "cmd_drive", "cmd_plan", "cmd_render", "cmd_show",
    "cmd_worlds", "entry_point", "main",
]


EXIT_BAD_INPUT = 2


class UserError(InputError):
    """An error in what the user gave us; its text is the one line we print."""


# --- sub-commands --------------------------------------------------------------------------------


def cmd_worlds(args: argparse.Namespace) -> int:
    from .world import builtin_world_names, load_world

    names = builtin_world_names()
    width = max(map(len, names))
    for name in names:
        print(f"{name:<{width}}  {load_world(name).description}")
    return 0


def cmd_show(args: argparse.Namespace) -> int:
    world = _load(args)
    print(world.summary())
    labels = [obstacle.label for obstacle in world.obstacles]
    width = max(map(len, labels), default=0)
    for label, obstacle in zip(labels, world.obstacles):
        xmin, ymin, xmax, ymax = (_metres(v) for v in obstacle.extent())
        extra = f", {obstacle.mass * 1000:.0f} g, μ = {obstacle.friction:g}" if obstacle.movable else ""
        print(f"    {label:<{width}}  {obstacle.kind:<7} [{xmin}, {ymin}] – [{xmax}, {ymax}] m{extra}")
    return 0


def _metres(value: float) -> str:
    """A coordinate to the centimetre, never '-0.00'."""
    return f"{round(value, 2) + 0.0:.2f}"


def cmd_drive(args: argparse.Namespace) -> int:
    """Open-loop driving: a fixed list of (left, right, seconds) wheel commands."""
    from .controllers.openloop import parse_commands, run_open_loop

    world = _load(args)
    commands = parse_commands(args.commands)
    trajectory = run_open_loop(world, commands, seed=args.seed, encoder_noise=args.encoder_noise)
    print(_run_summary(world, trajectory))
    if args.save:
        print(f"trajectory saved to {trajectory.save(args.save)}")
    return 0


def _load(args: argparse.Namespace):
    """The world named on the command line, fitted to ``--robot`` and given ``--start``/``--goal``
    (X,Y,HEADING_DEG in metres and degrees, in the coordinates of the fitted course) when given."""
    import math

    from .geometry import Pose
    from .rosmap import is_ros_map, load_ros_map
    from .world import DEFAULT_WORLD, WorldError, load_world, resolve_world_path

    poses = {}
    for key in ("start", "goal"):
        if getattr(args, key, None) is not None:
            x, y, heading = getattr(args, key)
            poses[key] = Pose(x, y, math.radians(heading))
    path = resolve_world_path(getattr(args, "world", None) or DEFAULT_WORLD)
    if is_ros_map(path):
        try:
            world = load_ros_map(path, **poses)
        except WorldError as exc:
            if exc.field not in ("sandbox.start", "sandbox.goal"):
                raise
            key = exc.field.split(".")[1]
            raise WorldError(exc.source, exc.field, f"missing; pass --{key} X,Y,HEADING_DEG (metres, metres, "
                             f"degrees) or add a 'sandbox: {{{key}: {{x: ..., y: ..., heading_deg: ...}}}}' "
                             "mapping to the YAML") from None
    else:
        world = load_world(path)
    if getattr(args, "robot", None):
        world = world.fitted_to(args.robot)
    return world.with_poses(**poses) if poses else world


def cmd_plan(args: argparse.Namespace) -> int:
    from .planning import plan

    world = _load(args)
    result = plan(world, planner=args.planner, space=args.space, seed=args.seed, time_limit=args.time,
                  iterations=args.iterations, margin=args.margin)
    if not result.solved:
        raise UserError(f"{world.source}: {result.message}")
    print(result.message)
    print(f"  clearance {result.min_clearance * 1000:.1f} mm beyond the footprint (margin {result.margin * 1000:.0f} mm); "
          f"stop: {result.stop}; {'reproducible' if result.reproducible else 'not reproducible'} with seed {result.seed}")
    for i, w in enumerate(result.waypoints):
        print(f"  waypoint {i + 1:>2}: {w}")
    if not args.no_picture:
        from .render.plan import save_plan_figure

        out = Path(args.out or f"renders/plan-{ascii_name(world.name)}-{ascii_name(result.planner)}.png")
        print(f"picture: {save_plan_figure(world, result, out)}")
    return 0


def cmd_demo(args: argparse.Namespace) -> int:
    from .pipeline import plan_and_follow

    if args.no_render and (args.fps is not None or args.speedup is not None):
        raise UserError(f"{'--fps' if args.fps is not None else '--speedup'}: not used with --no-render "
                        "(it writes no video); leave one of them out")
    world = _load(args)
    what = "plan and follow" if args.no_render else "plan, follow and render"
    print(f"sandbox demo: {what} '{world.name}' with the {world.robot.name}")
    course = plan_and_follow(world, planner=args.planner, seed=args.seed)
    print(f"  plan: {course.plan.message}" if course.plan is not None else "  plan: fixed waypoints from the world file")
    if course.run is None:
        raise UserError(f"{world.source}: {course.plan.message}")
    run = course.run
    print(f"  run:  {run.message}")
    print(_run_summary(world, run.trajectory))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    stem = f"demo-{ascii_name(world.name)}"
    print(f"  trajectory: {run.trajectory.save(out / f'{stem}.npz')}")
    pushed = [f"{o.name or o.label} {d * 1000:.0f} mm" for o, d in zip([o for o in world.obstacles if o.movable],
                                                                        course.boxes_moved) if d > 0.005]
    if pushed:
        print(f"  boxes pushed     {', '.join(pushed)}; {course.collisions} contact(s) with walls or fixed obstacles")
    if not args.no_render:
        from .render.summary import save_summary_figure
        from .render.video import render_video

        figure = save_summary_figure(world, run.trajectory, out / f"{stem}-summary.png")
        video = render_video(world, run.trajectory, out / f"{stem}.mp4",
                             fps=args.fps or 30.0, speedup=args.speedup or 4.0)
        print(f"  summary figure: {figure}\n  video: {video}")
    return 0 if course.ok else 1


def _detect_lab(solution: str) -> int:
    """Which lab a solution file answers, from what it defines (without running it): the lab with
    the largest share of its student functions and classes defined (then the most, then the
    highest number)."""
    import ast

    from .labs import list_labs

    try:
        tree = ast.parse(Path(solution).read_text(encoding="utf-8"), filename=solution)
    except OSError as exc:
        raise UserError(f"{solution}: cannot read the file ({exc.strerror or exc})") from None
    except SyntaxError as exc:
        raise UserError(f"{solution}, line {exc.lineno}: SyntaxError: {exc.msg}") from None
    names = {node.name for node in tree.body if isinstance(node, (ast.FunctionDef, ast.ClassDef))}
    scores = []
    for lab in list_labs():
        entries = set(lab.functions + lab.classes)
        found = len(entries & names)
        if found:
            scores.append((found / len(entries), found, lab.number))
    if scores:
        return max(scores)[2]
    raise UserError(f"{solution}: expected a lab solution (none of the labs' functions or classes is defined); "
                    f"name the lab with --lab")


def cmd_render(args: argparse.Namespace) -> int:
    """Render a run of a solution (the reference pipeline by default) on a course."""
    html_out = bool(args.out) and Path(args.out).suffix.lower() == ".html"
    if args.open and not html_out:
        raise UserError("--open: expected --out NAME.html (a viewer page to open)")
    suffix = Path(args.out).suffix.lower() if args.out else ".mp4"
    if suffix not in (".mp4", ".gif") and not args.frames:
        for flag, value in (("--fps", args.fps), ("--speedup", args.speedup), ("--size", args.size)):
            if value is not None:
                raise UserError(f"{flag}: not used for a {suffix} file (only for a video or --frames)")
    fps, speedup, size = args.fps or 30.0, args.speedup or 1.0, args.size or (800, 600)
    world = _load(args)
    lab_run = None
    if args.solution or args.lab:
        from .labs import run_lab_course

        lab = args.lab or _detect_lab(args.solution)
        lab_run = run_lab_course(lab, solution=args.solution, world=world, seed=args.seed)
        run = lab_run.result
        reference = f"lab{lab}" if str(lab).isdigit() else Path(str(lab)).name
        label = Path(args.solution).stem if args.solution else f"{reference}-reference"
    else:
        from .pipeline import plan_and_follow

        course = plan_and_follow(world, seed=args.seed)
        if course.run is None:
            raise UserError(f"{world.source}: {course.plan.message}")
        run, label = course.run, "reference"
    print(f"{world.name}, {label}: {run.message}")
    out = Path(args.out or f"renders/{ascii_name(world.name)}-{ascii_name(label)}.mp4")
    if html_out:
        from .render.viewer import write_lab_viewer, write_viewer

        page = write_lab_viewer(lab_run, out) if lab_run is not None else write_viewer(run.trajectory, out, world=world)
        print(f"viewer: {page}")
        _open_page(page, args.open)
    elif out.suffix.lower() == ".png":
        from .render.summary import save_summary_figure

        print(f"summary figure: {save_summary_figure(world, run.trajectory, out)}")
    else:
        from .render.video import render_video

        print(f"video: {render_video(world, run.trajectory, out, fps=fps, speedup=speedup, size=size)}")
    if args.frames:
        from .render.video import save_frames_png

        frames = save_frames_png(world, run.trajectory, args.frames, fps=fps, speedup=speedup, size=size)
        print(f"{len(frames)} PNG frames in {args.frames}")
    if args.save:
        print(f"trajectory: {run.trajectory.save(args.save)}")
    return 0


def cmd_view(args: argparse.Namespace) -> int:
    """A saved trajectory (.npz) as a viewer page."""
    from .render.viewer import ViewerError, write_viewer
    from .trajectory import Trajectory

    source = Path(args.run)  # the parser checked both paths' kinds
    out = Path(args.out) if args.out else source.with_suffix(".html")
    try:
        trajectory = Trajectory.load(source)
    except (OSError, ValueError, KeyError) as exc:
        raise UserError(f"{source}: cannot read a trajectory ({exc})") from None
    world = None
    if args.world:
        world = _load(args).as_run(trajectory.meta or {})
    try:
        page = write_viewer(trajectory, out, world=world)
    except ViewerError as exc:
        raise UserError(f"{source}: {exc}") from None
    print(f"viewer: {page}")
    _open_page(page, args.open)
    return 0


def _open_page(page: Path, wanted: bool) -> None:
    if not wanted:
        return
    from .render.viewer import open_in_browser

    if not open_in_browser(page):
        print(f"(no browser to open; open {page.resolve().as_uri()} yourself)")


def _run_summary(world, trajectory) -> str:
    from .kinematics import pose_errors

    rho, alpha, eta = pose_errors(trajectory.final_pose, world.goal)
    lines = [
        f"{world.name}: {trajectory.duration:.2f} s simulated, {len(trajectory)} control ticks "
        f"({trajectory.meta.get('control_hz')} Hz control, {trajectory.meta.get('physics_hz')} Hz physics)",
        f"  final pose       {trajectory.final_pose}   goal {world.goal}",
        f"  goal error       ρ = {rho * 1000:.1f} mm, "
        + (f"α = {alpha:+.3f} rad, " if rho > world.settings.position_tolerance else "")  # α means little at the goal
        + f"η = {eta:+.3f} rad",
        f"  path driven      {trajectory.path_length:.3f} m",
        f"  collisions       {trajectory.collision_count} ({len(trajectory.contacts)} contact records)",
        f"  wheel saturation {trajectory.saturation_time():.2f} s with a request beyond the limit",
        f"  wheel slip       {100 * trajectory.slip.any(axis=1).mean():.1f} % of ticks",
    ]
    outcome = trajectory.meta.get("outcome")
    if outcome:
        lines.insert(1, f"  outcome          {outcome}")
    return "\n".join(lines)


# --- parser --------------------------------------------------------------------------------------


def build_parser() -> argparse.ArgumentParser:
    from . import cli_args as kinds

    parser = kinds.Parser(
        prog="sandbox",
        description="A 2D physics teaching sandbox for differential-drive robots.",
    )
    parser.add_argument("--version", action=kinds.VersionAction)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    def add(name: str, func: Callable[[argparse.Namespace], int], help_text: str) -> argparse.ArgumentParser:
        p = sub.add_parser(name, help=help_text, description=help_text)
        p.set_defaults(func=func)
        return p

    def robot(p: argparse.ArgumentParser) -> None:
        p.add_argument("--robot", type=kinds.ROBOT, metavar="NAME",
                       help="robot preset: e-puck, sparki or turtlebot3-burger (the course is scaled up for a larger robot)")

    def seed(p: argparse.ArgumentParser, what: str) -> None:
        p.add_argument("--seed", type=kinds.SEED, default=0, help=f"{what} (default: %(default)s)")

    def poses(p: argparse.ArgumentParser) -> None:
        for key in ("start", "goal"):
            p.add_argument(f"--{key}", type=kinds.POSE, metavar="X,Y,HEADING_DEG",
                           help=f"the robot's {key} pose in metres and degrees (instead of the world file's; "
                                f"needed for a ROS map without a 'sandbox:' block)")

    world_help = "a built-in world (see 'sandbox worlds'), a .toml world file or a ROS map .yaml"
    fps_help = "video frames per second, in (0, 120] (default: %(default)s)"
    speedup_help = "simulated seconds per video second, in [0.1, 1000] (default: %(default)s)"
    fps, speedup = kinds.number(above=0, at_most=120), kinds.number(at_least=0.1, at_most=1000)

    p = add("demo", cmd_demo, "plan, follow and render the default course; print a summary")
    p.add_argument("--world", type=kinds.WORLD, default=None, metavar="WORLD", help=world_help + " (default: cluttered)")
    robot(p)
    poses(p)
    p.add_argument("--planner", type=kinds.PLANNER, default="RRTConnect", metavar="NAME",
                   help="OMPL planner: RRTConnect, RRT, RRTstar, InformedRRTstar, BITstar or PRMstar (default: %(default)s)")
    seed(p, "planning and simulation seed")
    p.add_argument("--out", type=kinds.OUTPUT_FOLDER, default="renders", metavar="DIR",
                   help="folder for the trajectory, and (unless --no-render) the video and figure (default: %(default)s)")
    p.add_argument("--fps", type=fps, default=None, help=fps_help.replace("%(default)s", "30"))
    p.add_argument("--speedup", type=speedup, default=None, help=speedup_help.replace("%(default)s", "4"))
    p.add_argument("--no-render", action="store_true", help="write only the trajectory: no video, no figure")

    p = add("plan", cmd_plan, "plan a path around the obstacles with OMPL and draw it")
    p.add_argument("world", type=kinds.WORLD, help=world_help)
    p.add_argument("--planner", type=kinds.PLANNER, default="RRTConnect", metavar="NAME",
                   help="RRTConnect, RRT, RRTstar, InformedRRTstar, BITstar or PRMstar (default: %(default)s)")
    p.add_argument("--space", type=kinds.SPACE, default="plane", metavar="NAME",
                   help="state space: plane, se2, dubins or reedsshepp (default: %(default)s)")
    seed(p, "planner seed: the same seed gives the same path")
    p.add_argument("--time", type=kinds.number(above=0, at_most=3600, unit="s"), default=None,
                   help="time limit [s] (not reproducible for RRT*/BIT*)")
    p.add_argument("--iterations", type=kinds.whole(1, 10_000_000), default=None,
                   help="iteration budget (reproducible)")
    p.add_argument("--margin", type=kinds.number(at_least=0, at_most=1, unit="m"), default=None,
                   help="safety margin beyond the footprint [m] (default: the world's)")
    robot(p)
    poses(p)
    p.add_argument("--out", type=kinds.output_file(".png", ".svg", ".pdf"), metavar="FILE",
                   help="the picture's path (default renders/plan-WORLD-PLANNER.png)")
    p.add_argument("--no-picture", action="store_true", help="print the plan only; draw no picture")

    p = add("render", cmd_render, "render a run of a solution (the reference by default) to a video or figure")
    p.add_argument("world", type=kinds.WORLD, help=world_help)
    p.add_argument("--solution", type=kinds.input_file(".py"), metavar="FILE.py",
                   help="a lab solution file (the lab is detected from what it defines)")
    p.add_argument("--lab", type=kinds.LAB, metavar="N", help="the lab the solution is for (default: detected from the solution)")
    p.add_argument("--out", type=kinds.output_file(".mp4", ".gif", ".png", ".html"), metavar="FILE",
                   help="renders/NAME.mp4, .gif (a video), .png (the run summary figure) or .html (a step-through viewer)")
    robot(p)
    poses(p)
    seed(p, "simulation seed")
    p.add_argument("--fps", type=fps, help=fps_help.replace("%(default)s", "30"))
    p.add_argument("--speedup", type=speedup, help=speedup_help.replace("%(default)s", "1"))
    p.add_argument("--size", type=kinds.SIZE, metavar="WIDTHxHEIGHT", help="video size in pixels (default: 800x600)")
    p.add_argument("--frames", type=kinds.OUTPUT_FOLDER, metavar="DIR", help="also write every frame as a PNG into this folder")
    p.add_argument("--save", type=kinds.output_file(".npz"), metavar="FILE.npz", help="also save the trajectory (.npz)")
    p.add_argument("--open", action="store_true", help="open the .html viewer page in the default browser")

    p = add("view", cmd_view, "a saved trajectory (.npz) as a step-through viewer page (.html)")
    p.add_argument("run", type=kinds.TRAJECTORY, help="a trajectory file (.npz) from --save, `drive --save` or Trajectory.save")
    p.add_argument("--out", type=kinds.output_file(".html"), metavar="FILE.html",
                   help="the page (default: the trajectory's name with .html)")
    p.add_argument("--world", type=kinds.WORLD, help="the world it was driven in (default: the one the trajectory names)")
    p.add_argument("--open", action="store_true", help="open the page in the default browser")

    add("worlds", cmd_worlds, "list the built-in obstacle courses")

    p = add("show", cmd_show, "print a summary of a world file")
    p.add_argument("world", type=kinds.WORLD, help=world_help)
    robot(p)
    poses(p)

    p = add("drive", cmd_drive, "drive open loop with fixed wheel commands and print a summary")
    p.add_argument("world", nargs="?", type=kinds.WORLD, default="empty", help=world_help + " (default: %(default)s)")
    p.add_argument("--commands", type=kinds.COMMANDS, default="3,3,2;-2,2,1;4,2,3",
                   help="'left,right,seconds;…' wheel speeds in rad/s (default: %(default)s)")
    robot(p)
    seed(p, "simulation seed (encoder noise)")
    p.add_argument("--encoder-noise", type=kinds.number(at_least=0), default=None,
                   help="encoder noise std [ticks per tick] (default: the robot's)")
    p.add_argument("--save", type=kinds.output_file(".npz"), metavar="FILE.npz", help="write the trajectory to this .npz file")
    from .grading.cli import register as register_grading

    register_grading(add)
    from .cli_lab import register as register_lab

    register_lab(add)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version, or a bad argument (one line already printed)
        return int(exc.code or 0)
    if not getattr(args, "func", None):
        parser.print_help()
        return EXIT_BAD_INPUT
    try:
        status = args.func(args)
    except InputError as exc:
        print(f"{args.prog}: {exc}", file=sys.stderr)
        status = getattr(exc, "exit_status", EXIT_BAD_INPUT)  # 3: the instructor's side is at fault
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        status = 130
    except BrokenPipeError:  # output piped into `head` and the like
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    sys.stdout.flush()
    sys.stderr.flush()
    return status


def entry_point() -> None:
    """Console entry: exit without running interpreter teardown when OMPL was loaded, so its
    nanobind layer cannot print 'leaked instances' warnings at the user."""
    status = main()
    if "ompl" in sys.modules:
        from .planning import quiet_exit

        quiet_exit(status)
    sys.exit(status)


if __name__ == "__main__":
    entry_point()
