"""Writes the lab notebooks, ``labs/<lab>/notebook.ipynb``: this script is their source.

    python labs/make_notebooks.py            # (re)write all six
    python labs/make_notebooks.py --check    # exit 1 if a committed notebook differs from this script

Edit the cells here, not in the .ipynb files (``tests/test_notebooks.py`` checks that the two
agree and runs every notebook headless). The "your turn" cell is the lab's ``template.py``
verbatim, so regenerate after changing a template. The notebooks are written without outputs.

Each notebook: a short introduction (the lab's README has the full text), the reference solution
run on the lab's default course (its summary figure, one frame, a small inline video; lab 4 also
the OMPL plan), then the student's cell — ``%%writefile my_labN.py`` and the template's stubs —
and the cells that run and check that file. With the stubs as they are, every cell still runs:
the check reports 0 points with "not implemented" hints.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

LABS = Path(__file__).resolve().parent

#: Cell tags the tests look for (``tests/test_notebooks.py``).
TAGS = ("setup", "reference", "summary", "commands", "plan", "sensors", "paths", "frame", "video", "student", "run-mine",
        "check")

VIDEO = "fps=15, speedup=8, size=(320, 240)"  # small: a few kB of MP4, rendered in well under a second


@dataclass(frozen=True)
class LabNotebook:
    number: int
    folder: str
    title: str
    intro: str  # markdown, after the title
    reference_note: str  # markdown: what the reference run shows
    extra: tuple[tuple[str, str, str], ...] = ()  # (tag, markdown, code) after the reference run


NOTEBOOKS = (
    LabNotebook(
        1, "lab1_fk_odometry", "Lab 1 — Forward kinematics and odometry",
        "Two wheel speeds are all a differential-drive robot can set. How do they move it, and where\n"
        "is it after a while if all you can count are the encoder ticks of its wheels? You write\n"
        "`forward_kinematics`, `robot_to_world`, `update_odometry` and `odometry_from_encoders`.",
        "The reference drives a square open loop (fixed wheel speeds, no feedback) while its dead\n"
        "reckoning follows along; the message says how far the estimate drifted from the true pose.",
    ),
    LabNotebook(
        2, "lab2_ik_three_command", "Lab 2 — Inverse kinematics, the error terms, three commands",
        "Now the other way round: which wheel speeds give the forward speed and turn rate you want, and\n"
        "where is the goal as seen from the robot (ρ, α, η)? With both, three open-loop commands — turn,\n"
        "drive, turn — take the robot to a goal pose. You write `inverse_kinematics`, `pose_errors` and\n"
        "`three_commands`. Mind the sign of α: our z axis points *out of* the table.",
        "The reference turns to face the goal, drives to it and turns to the goal heading, with a short\n"
        "pause at rest between the commands.",
        (("commands", "The three commands the reference returned, `[phi_l, phi_r, duration]` each:",
          "for phi_l, phi_r, duration in run_lab_course(lab).commands:\n"
          "    print(f\"phi_l = {phi_l:+6.2f} rad/s   phi_r = {phi_r:+6.2f} rad/s   for {duration:6.3f} s\")"),),
    ),
    LabNotebook(
        3, "lab3_feedback", "Lab 3 — A feedback controller to a pose",
        "Open-loop commands trust the robot to do exactly what it is told. A feedback controller looks\n"
        "again at every control tick: it measures ρ, α, η from where the robot *is* and sends new wheel\n"
        "speeds, so errors get corrected instead of adding up. You write `class Controller`; the README\n"
        "explains the three ways the plain control law fails and what to do about each.",
        "The reference drives to a goal beside it that faces the other way: watch it turn towards the\n"
        "goal first and shift to the goal heading as it gets close.",
    ),
    LabNotebook(
        4, "lab4_waypoints", "Lab 4 — A waypoint state machine through an obstacle course",
        "A planner (OMPL) knows the obstacles and returns a collision-free path as a list of waypoints.\n"
        "Your `WaypointController` drives to them one after the other and stops at the last one, the\n"
        "goal pose, without touching anything.",
        "The reference follows the planned waypoints through the slalom.",
        (("plan", "## The plan\n\n"
                  "The waypoints come from OMPL's RRTConnect with a fixed seed (what `lab.toml` asks for), so the\n"
                  "plan — and the list your controller is given — is the same every time. The shaded discs are\n"
                  "the robot's footprint at each waypoint.",
          "from sandbox.planning import plan\n"
          "from sandbox.render.notebook import plan_image\n"
          "\n"
          "planned = plan(world, planner=\"RRTConnect\", seed=0)\n"
          "print(\"solved:\", planned.solved, \"—\", planned.message)\n"
          "# what WaypointController(robot, waypoints) receives: pass through these, end at the goal pose\n"
          "waypoints = [[round(w.x, 3), round(w.y, 3), None] for w in planned.waypoints[:-1]] + [list(world.goal)]\n"
          "print(len(waypoints), \"waypoints:\", waypoints[:2], \"…\", waypoints[-1])\n"
          "plan_image(world, planned)"),),
    ),
    LabNotebook(
        5, "lab5_obstacles", "Lab 5 — Past obstacles, with nothing but the robot's own sensors",
        "No map this time: your `Controller` knows where it is, where the goal is and what its sensors\n"
        "say right now — the e-puck's IR ring, the TurtleBot3's lidar, the bump flag. A Bug2 state machine\n"
        "gets it round any obstacle, or tells it (`self.gave_up = True`) that the goal cannot be reached.",
        "The reference drives into the U-shaped trap, follows its walls out and round, and leaves them on\n"
        "the line from the start to the goal once it is nearer the goal than where it met them.",
        (("sensors", "## What the robot senses\n\n"
                     "The first observation of a run on the trap course: the IR ranges (metres from the rim,\n"
                     "along `robot[\"ir_bearings\"]`; 0.07 means nothing in sight).",
          "import math\n"
          "from sandbox.labs import robot_dict\n"
          "from sandbox.sim import Simulation\n"
          "\n"
          "robot = robot_dict(world.robot)\n"
          "first = Simulation(world).reset(0).as_dict()\n"
          "for bearing, distance in zip(robot[\"ir_bearings\"], first[\"ir\"]):\n"
          "    print(f\"{math.degrees(bearing):+6.0f}°  {distance * 100:5.1f} cm\")"),),
    ),
    LabNotebook(
        6, "lab6_shortest_paths", "Lab 6 — Shortest paths on a map",
        "You get the map — an occupancy grid, already grown by the robot's footprint — and write the\n"
        "planner: `dijkstra`, `astar` and `smooth`. The lab-4 follower then drives your smoothed path\n"
        "in the physics.",
        "The reference searches the cluttered field with A*, smooths the path to a few legs, and the\n"
        "reference follower drives it.",
        (("paths", "## The paths on the map\n\n"
                   "The grid path, the smoothed one, OMPL's plan and the shortest path there is, on one map\n"
                   "(the shaded band is the growth by the footprint).",
          "from sandbox.render.notebook import PngImage, figure_png\n"
          "from sandbox.render.paths_figure import paths_figure, run_paths\n"
          "\n"
          "run = run_lab_course(lab)\n"
          "PngImage(figure_png(paths_figure(run.answers.course.grid, run_paths(run), dpi=70)))"),),
    ),
)


def _md(tag: str, n: int, text: str):
    return new_markdown_cell(text, id=f"lab{n}-{tag}-md")


def _code(tag: str, n: int, source: str):
    return new_code_cell(source, id=f"lab{n}-{tag}", metadata={"tags": [tag]})


def build_notebook(spec: LabNotebook) -> nbformat.NotebookNode:
    """The notebook for one lab, without outputs."""
    n = spec.number
    mine = f"my_lab{n}.py"
    template = (LABS / spec.folder / "template.py").read_text(encoding="utf-8").rstrip("\n")
    cells = [
        _md("intro", n, f"# {spec.title}\n\n{spec.intro}\n\n"
                        "The full challenge — the equations, what each function receives and returns, the tests —\n"
                        "is in this folder's [README.md](README.md); the rules all the labs share are in\n"
                        "[../README.md](../README.md)."),
        _code("setup", n,
              "from PIL import Image\n"
              "\n"
              "from sandbox.labs import LabError, check_lab, load_lab, run_lab, run_lab_course\n"
              "from sandbox.render import FrameRenderer, render_html5_video\n"
              "from sandbox.render.notebook import course_world, show\n"
              "\n"
              f"lab = load_lab({n})\n"
              "print(lab.describe())"),
        _md("reference", n, "## The reference solution\n\n"
                            "`run_lab(lab)` runs the lab's own `solution.py` on its default course and returns a\n"
                            "`RunResult`: the outcome, a one-line message and the trajectory (one row per control tick).\n"
                            f"{spec.reference_note}"),
        _code("reference", n,
              "result = run_lab(lab)\n"
              "print(result.outcome, \"—\", result.message)\n"
              "trajectory = result.trajectory\n"
              "print(len(trajectory), \"rows; final pose\", trajectory.final_pose)"),
        _md("summary", n, "The run summary: the path over the course, the wheel speeds and the errors over time.\n"
                          "`show(result, world)` draws it over the course the lab drove, with that course's start and\n"
                          "goal. (`trajectory` on its own displays as this figure too, but over its world file as\n"
                          "saved, whose start and goal can differ from the course's.)"),
        _code("summary", n,
              "world = course_world(lab)  # the course run_lab drove: arena, obstacles, start, goal, robot\n"
              "show(result, world)"),
    ]
    for tag, markdown, code in spec.extra:
        cells += [_md(tag, n, markdown), _code(tag, n, code)]
    cells += [
        _md("frame", n, "### One frame\n\n"
                        "`FrameRenderer(world, trajectory, size).frame(k)` draws row `k` of the trajectory (a float\n"
                        "is a time in seconds instead) as an image array, H×W×3."),
        _code("frame", n,
              "k = len(trajectory) // 2  # halfway through the run\n"
              "Image.fromarray(FrameRenderer(world, trajectory, (480, 360)).frame(k))"),
        _md("video", n, "### The whole run\n\n"
                        "`render_html5_video` encodes an MP4 in memory and shows it inline (8× real time here)."),
        _code("video", n, f"render_html5_video(world, trajectory, {VIDEO})"),
        _md("student", n, "## Your turn\n\n"
                          f"The next cell is a copy of `template.py`. Running it writes **`{mine}`** next to this\n"
                          "notebook. Fill in the code in the cell (replace each `raise NotImplementedError`) and run it\n"
                          "again; then run the cells below it. Your file must not import `sandbox`: plain Python with\n"
                          "`math`, and `numpy` if you like."),
        _code("student", n, f"%%writefile {mine}\n{template}\n"),
        _md("run-mine", n, "Your code on the same course (until it is filled in, this says what is missing):"),
        _code("run-mine", n,
              "try:\n"
              f"    mine = run_lab_course(lab, \"{mine}\")\n"
              "except LabError as exc:\n"
              "    print(\"Your code cannot drive yet:\", exc)\n"
              "else:\n"
              "    print(mine.result.outcome, \"—\", mine.result.message)\n"
              "    display(show(mine))\n"
              f"    display(render_html5_video(world, mine.result.trajectory, {VIDEO}))"),
        _md("check", n, "The public checks, with a hint for each one that fails — the same as\n"
                        f"`sandbox lab check {n} --solution {mine}`. Hidden tests are graded later."),
        _code("check", n,
              f"report = check_lab(lab, \"{mine}\")\n"
              "print(report.summary())"),
    ]
    nb = new_notebook(cells=cells, metadata={
        "kernelspec": {"name": "python3", "display_name": "Python 3 (ipykernel)", "language": "python"},
        "language_info": {"name": "python"},
    })
    nbformat.validate(nb)
    return nb


def notebook_path(spec: LabNotebook) -> Path:
    return LABS / spec.folder / "notebook.ipynb"


def render(spec: LabNotebook) -> str:
    text = nbformat.writes(build_notebook(spec))
    return text if text.endswith("\n") else text + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only compare; exit 1 if a notebook is out of date")
    args = parser.parse_args(argv)
    stale = []
    for spec in NOTEBOOKS:
        path, text = notebook_path(spec), render(spec)
        current = path.read_text(encoding="utf-8") if path.exists() else None
        if current == text:
            continue
        if args.check:
            stale.append(path)
        else:
            path.write_text(text, encoding="utf-8")
            print(f"wrote {path.relative_to(LABS.parent)}")
    for path in stale:
        print(f"out of date: {path.relative_to(LABS.parent)} (run: python labs/make_notebooks.py)", file=sys.stderr)
    return 1 if stale else 0


if __name__ == "__main__":
    sys.exit(main())
