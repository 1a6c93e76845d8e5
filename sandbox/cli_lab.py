"""``sandbox lab``: list the labs, show a challenge, run a solution (optionally step by step),
check a solution against the lab's public tests.

Registered into the main parser by :func:`register`. Bad input (an unknown lab, a missing file,
a solution that does not import or fails while running) raises :class:`sandbox.labs.LabError`,
which ``sandbox.cli`` prints as one line with exit status 2. ``lab check`` keeps ``grade``'s exit
contract (:mod:`sandbox.grading.cli`): 0 every test passed, 1 not (a file that does not load
too: it is graded 0, the reason in the report), 2 bad input, 3 the instructor's side at fault.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Callable, TextIO

__all__ = ["EXIT_FAILED_CHECKS", "Stepper", "StopRun", "cmd_lab", "format_tick", "register", "run_summary"]


EXIT_FAILED_CHECKS = 1


def register(add: Callable[[str, Callable[[argparse.Namespace], int], str], argparse.ArgumentParser]) -> argparse.ArgumentParser:
    """Add the ``lab`` command with the helper ``add(name, func, help)`` of ``sandbox.cli.build_parser``."""
    from . import cli_args as kinds

    parser = add("lab", cmd_lab, "the labs: list them, show a challenge, run or check a solution")
    actions = parser.add_subparsers(dest="lab_action", metavar="ACTION")

    p = actions.add_parser("list", help="list the labs", description="List the labs with their points.")
    p.set_defaults(lab_func=_cmd_list)

    p = actions.add_parser("show", help="print a lab's challenge text and its tests",
                           description="Print a lab's challenge text (its README) and the tests it is graded on.")
    p.add_argument("lab", type=kinds.LAB, help="lab number, folder name or path (`sandbox lab list`)")
    p.set_defaults(lab_func=_cmd_show)

    p = actions.add_parser("run", help="run a solution on the lab's course and print a summary",
                           description="Run a solution (the lab's reference solution when none is given) on the "
                                       "lab's default course, or on --world, and print a summary.")
    p.add_argument("lab", type=kinds.LAB, help="lab number, folder name or path (`sandbox lab list`)")
    p.add_argument("--solution", metavar="FILE", type=kinds.input_file(".py"), help="your solution file (default: the lab's reference)")
    p.add_argument("--world", metavar="W", type=kinds.WORLD, help="a built-in world or a .toml file, from its start to its goal")
    p.add_argument("--seed", type=kinds.SEED, default=0, help="simulation seed (encoder noise)")
    p.add_argument("--robot", type=kinds.ROBOT, metavar="NAME",
                   help="run with this robot, the course fitted to it (scaled up, more time)")
    p.add_argument("--step", nargs="?", const="auto", choices=("auto", "tick", "waypoint"), default=None,
                   help="pause after every control tick (lab 4: every waypoint) until Enter; "
                        "a number skips that many, c runs to the end, q quits; end of input runs to the end")
    p.add_argument("--save", metavar="FILE", type=kinds.output_file(".npz"), help="write the trajectory to this .npz file")
    # const=True, not "": argparse runs `type` on a str const, and "" is no .html file
    p.add_argument("--view", nargs="?", const=True, metavar="FILE", type=kinds.output_file(".html"),
                   help="write a step-through viewer page (.html; default renders/labN-SOLUTION.html)")
    p.add_argument("--open", action="store_true", help="open the viewer page in the default browser (implies --view)")
    p.set_defaults(lab_func=_cmd_run)

    p = actions.add_parser("check", help="run the lab's public checks on a solution",
                           description="Run the lab's public checks on a solution and say what passed, with a "
                                       "hint for each failure. Exit status 0 when every check passes, 1 otherwise.")
    p.add_argument("lab", type=kinds.LAB, help="lab number, folder name or path (`sandbox lab list`)")
    p.add_argument("--solution", metavar="FILE", type=kinds.input_file(".py"), help="your solution file (default: the lab's reference)")
    p.add_argument("--hidden", action="store_true", help="include the hidden tests (instructors)")
    p.add_argument("--hidden-dir", metavar="DIR", type=kinds.INPUT_FOLDER,
                   help="a folder of hidden world files and lab specs, as `grade --hidden` (implies --hidden)")
    p.add_argument("--robot", type=kinds.ROBOT, metavar="NAME",
                   help="run every course with this robot, the course fitted to it (scaled up, more time)")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.set_defaults(lab_func=_cmd_check)

    p = actions.add_parser("validate", help="instructors: check that the reference passes every course",
                           description="Load every course of a lab (and of --hidden), plan it and run the lab's "
                                       "reference on it with every test; report each course the reference cannot "
                                       "pass. Exit status 0 when it passes them all, 3 otherwise.")
    p.add_argument("lab", type=kinds.LAB, help="lab number, folder name or path (`sandbox lab list`)")
    p.add_argument("--hidden", metavar="DIR", type=kinds.INPUT_FOLDER,
                   help="a folder of hidden world files and lab specs to validate with the lab's own courses")
    p.add_argument("--robot", type=kinds.ROBOT, metavar="NAME", help="validate every course fitted to this robot")
    p.set_defaults(lab_func=_cmd_validate)
    return parser


def cmd_lab(args: argparse.Namespace) -> int:
    func = getattr(args, "lab_func", None)
    if func is None:
        print("sandbox lab: expected an action: list, show N, run N [--solution FILE], check N --solution FILE",
              file=sys.stderr)
        return 2
    return func(args)


# --- list, show ---------------------------------------------------------------------------------


def _cmd_list(args: argparse.Namespace) -> int:
    from .labs import list_labs

    for lab in list_labs():
        hidden = lab.points - lab.public_points
        extra = f" (+{hidden:g} hidden)" if hidden else ""
        print(f"{lab.number}  {lab.slug:<22} {lab.title}  [{lab.public_points:g} points{extra}]")
    return 0


def _cmd_show(args: argparse.Namespace) -> int:
    from .labs import load_lab

    lab = load_lab(args.lab)
    print(lab.readme().rstrip())
    print()
    print(lab.describe())
    return 0


# --- run --------------------------------------------------------------------------------------


class StopRun(Exception):
    """The user asked to quit a step-by-step run."""


def _deg(angle: float) -> str:
    return "   nan°" if not math.isfinite(angle) else f"{math.degrees(angle):+7.1f}°"


def _speeds(pair, marks=(False, False), mark="*") -> str:
    return "[" + ", ".join(f"{v:+6.2f}{mark if m else ' '}" for v, m in zip(pair, marks)) + "]"


#: The step view's legend, printed above its first line.
STEP_LEGEND = ("time [s] · true pose (x [m], y [m], θ) · ρ [mm], α, η [rad] to the target · wheel speeds "
               "[rad/s] requested and applied; * beyond the speed limit, ~ held back by the acceleration limit")


def format_tick(info) -> str:
    """One line of the step-through view: ``*`` marks a request beyond the wheel's speed limit,
    ``~`` a wheel the acceleration limit held back (see :data:`STEP_LEGEND`)."""
    p = info.pose
    parts = [f"t {info.t:8.3f} s", f"pose ({p.x:6.3f}, {p.y:6.3f}, {_deg(p.theta)})"]
    if info.estimate is not None:
        ex, ey, et = info.estimate
        parts.append(f"estimate ({ex:6.3f}, {ey:6.3f}, {_deg(et)})")
        parts.append(f"drift {math.hypot(ex - p.x, ey - p.y) * 1000:6.1f} mm")
    if math.isfinite(info.rho):
        eta = "   —  " if not math.isfinite(info.eta) else f"{info.eta:+6.3f}"
        parts.append(f"ρ {info.rho * 1000:7.1f} mm  α {info.alpha:+6.3f}  η {eta}")
    parts.append(f"requested {_speeds(info.requested, info.saturated)}")
    parts.append(f"applied {_speeds(info.applied, info.accel_limited, '~')}")
    if info.waypoint is not None:
        parts.append(f"waypoint {info.waypoint + 1}/{info.waypoints}")
    if any(info.saturated):
        parts.append("SATURATED")
    if any(info.accel_limited):
        parts.append("ACCELERATION LIMIT")
    if info.bumped:
        parts.append("BUMPED")
    if info.note:
        parts.append(info.note)
    return "  ".join(parts)


class Stepper:
    """The ``on_tick`` of a step-by-step run: prints a tick (or, by waypoint, the tick a new
    waypoint is reached) and waits for a line on ``stdin``. Enter: one more; a number: that
    many more; ``c``: run to the end; ``q``: quit. End of input runs to the end."""

    def __init__(self, unit: str = "tick", stdin: TextIO | None = None, out: TextIO | None = None,
                 interactive: bool | None = None):
        self.unit = unit
        self.stdin = stdin or sys.stdin
        self.out = out or sys.stdout
        self.interactive = self.stdin.isatty() if interactive is None else interactive
        self.stepping = True
        self.skip = 0
        self._waypoint: int | None = -1

    def __call__(self, info) -> None:
        if not self.stepping:
            return
        if self.unit == "waypoint":
            if info.waypoint == self._waypoint:
                return
            self._waypoint = info.waypoint
        print(format_tick(info), file=self.out)
        if self.skip > 0:
            self.skip -= 1
            return
        self._wait()

    def _wait(self) -> None:
        if self.interactive:
            what = "waypoint" if self.unit == "waypoint" else "tick"
            print(f"[Enter: next {what}, N: {what}s ahead, c: run to the end, q: quit] ", end="", file=self.out)
            self.out.flush()
        line = self.stdin.readline()
        if line == "":
            self.stepping = False
            print("(end of input: running to the end)", file=self.out)
            return
        command = line.strip().lower()
        if command in ("c", "continue"):
            self.stepping = False
        elif command in ("q", "quit", "exit"):
            raise StopRun()
        elif command.isdigit() and int(command) > 0:
            self.skip = int(command) - 1


def _outcome(result) -> str:
    """'reached the goal in 12.55 s; …' — the outcome's name only when the message does not start with it."""
    return result.message if result.message.startswith(result.outcome) else f"{result.outcome}: {result.message}"


def run_summary(lab, run, solution_name: str) -> str:
    """A few lines about a finished run."""
    result, course = run.result, run.course
    traj = result.trajectory
    lines = [f"lab {lab.number} on '{course.world.name}' ({course.label}), {course.robot.name}, {solution_name}",
             f"  outcome          {_outcome(result)}"]
    if run.course_set.kind != "open_loop":
        lines.append(f"  goal             {course.goal}   final pose {traj.final_pose}")
    else:
        lines.append(f"  start            {course.start}   final pose {traj.final_pose}")
        for name, rows in run.estimates.items():
            if name in run.function_errors:
                lines.append(f"  {name:<22} {run.function_errors[name]}")
                continue
            error = math.hypot(rows[-1, 0] - traj.pose[-1, 0], rows[-1, 1] - traj.pose[-1, 1])
            worst = max(math.hypot(a - c, b - e) for (a, b, _), (c, e, _) in zip(rows, traj.pose))
            lines.append(f"  {name:<22} drift at the end {error * 1000:.1f} mm, at most {worst * 1000:.1f} mm")
    if run.commands:
        shown = "; ".join(f"[{left:+.3f}, {right:+.3f}] for {d:.3f} s" for left, right, d in run.commands)
        lines.append(f"  commands         {shown}")
    if run.waypoints:
        planned = f", the planner's path {run.plan.length:.3f} m" if run.plan is not None else ""
        lines.append(f"  waypoints        {len(run.waypoints)} (the last is the goal){planned}")
    lines += [
        f"  time             {traj.duration:.2f} s simulated, {len(traj)} ticks",
        f"  path driven      {traj.path_length:.3f} m",
        f"  collisions       {traj.collision_count}",
        f"  wheel saturation {traj.saturation_time():.2f} s with a request beyond the limit",
        f"  pose given       {'yes' if run.course_set.true_pose else 'no (odometry only)'}",
    ]
    return "\n".join(lines)


def _cmd_run(args: argparse.Namespace) -> int:
    from .labs import LabError, load_lab, run_lab_course

    lab = load_lab(args.lab)
    view_file = args.view if isinstance(args.view, str) else None  # bare --view: the default page
    if view_file and Path(view_file).suffix.lower() != ".html":
        raise LabError(f"--view {view_file}: expected a .html file")
    solution = args.solution
    name = solution or f"the reference solution ({lab.solution_path.relative_to(lab.directory.parent.parent) if lab.directory.parent.parent in lab.solution_path.parents else lab.solution_path})"
    on_tick = None
    if args.step:
        unit = args.step
        if unit == "auto":
            unit = "waypoint" if lab.course_set(lab.run_courses).kind == "waypoints" else "tick"
        on_tick = Stepper(unit)
        print(STEP_LEGEND)
    try:
        run = run_lab_course(lab, solution, world=args.world, seed=args.seed, on_tick=on_tick, robot=args.robot)
    except StopRun:
        print("stopped.")
        return 0
    print(run_summary(lab, run, name))
    if args.save:
        print(f"trajectory saved to {run.result.trajectory.save(args.save)}")
    if args.view is not None or args.open:
        from .render.viewer import open_in_browser, write_lab_viewer

        from .cli_args import ascii_name

        stem = ascii_name(Path(solution).stem) if solution else "reference"
        page = write_lab_viewer(run, view_file or f"renders/lab{lab.number}-{stem}.html",
                                title=f"lab {lab.number} · {run.course.world.name} · {stem}")
        print(f"viewer: {page}")
        if args.open and not open_in_browser(page):
            print(f"(no browser to open; open {page.resolve().as_uri()} yourself)")
    return 0


# --- check ------------------------------------------------------------------------------------


def _cmd_check(args: argparse.Namespace) -> int:
    from .grading.checks import run_checks
    from .labs import load_lab, submission_for

    lab = load_lab(args.lab)
    # a file that does not load is graded 0, the reason in the report; no --solution: the reference
    submission = submission_for(lab, args.solution)
    hidden = args.hidden or args.hidden_dir is not None
    report = run_checks(lab, submission, include_hidden=hidden, hidden_dir=args.hidden_dir, robot=args.robot)
    if args.json:
        print(json.dumps(report.to_dict(), indent=2, ensure_ascii=False))
    else:
        print(report.summary())
    return 0 if report.passed else EXIT_FAILED_CHECKS


# --- validate ---------------------------------------------------------------------------------

EXIT_INSTRUCTORS_FAULT = 3


def _cmd_validate(args: argparse.Namespace) -> int:
    from .grading.validate import validate_lab, validation_text

    result = validate_lab(args.lab, args.hidden, robot=args.robot)
    print(validation_text(result))
    return 0 if result.ok else EXIT_INSTRUCTORS_FAULT
