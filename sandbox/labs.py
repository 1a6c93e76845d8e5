"""The labs: their specs (``labs/<lab>/lab.toml``), loading a student's file, and running it.

A lab folder holds ``README.md`` (the challenge), ``template.py`` (what students fill in),
``solution.py`` (the reference, plain Python) and ``lab.toml`` (the grading spec). This module
reads the spec into frozen dataclasses, imports a solution file with messages a student can act
on, wraps a student's controller object (dict in, list out) into the runner's protocol, and runs
a lab's courses. The checks themselves live in :mod:`sandbox.grading.checks`.

From Python (a notebook)::

    from sandbox import labs
    lab = labs.load_lab(3)
    result = labs.run_lab(lab, "my_solution.py")        # a RunResult
    result.trajectory                                     # poses, wheel speeds, …
    report = labs.check_lab(lab, "my_solution.py")      # a LabReport
    print(report.summary())

The student contract (plain data both ways; student code never imports ``sandbox``):

* robot: ``{"name", "wheel_radius", "axle_length", "max_wheel_speed", "max_wheel_accel",
  "encoder_ticks_per_rev", "radius"}`` in m, rad/s, rad/s², ticks per revolution;
* a pose or goal: ``[x, y, theta]`` (m, m, rad); a waypoint: ``[x, y, theta or None]``;
* an observation: the dict of :meth:`sandbox.sim.Observation.as_dict` (``pose`` is None when
  the course withholds it, except at the first tick, when it is the start pose);
* a controller's ``step(obs)`` returns ``[phi_l, phi_r]`` in rad/s.
"""

from __future__ import annotations

import importlib.util
import itertools
import math
import sys
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import MappingProxyType, ModuleType
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from . import contracts
from .contracts import ContractError, short_repr, wheel_commands
from .errors import InputError
from .fields import FieldReader
from .geometry import Pose, wrap_angle
from .kinematics import pose_errors
from .robots import Robot, get_robot
from .runner import RunResult, goal_reached, run_controller
from .sim import Simulation
from .world import World, WorldError, load_world

LABS_DIR = Path(__file__).resolve().parent.parent / "labs"

#: What each kind of course runs: the student entry point it needs, by default.
COURSE_KINDS: Mapping[str, str] = MappingProxyType({
    "open_loop": "",  # fixed wheel commands; the student's odometry functions ride along
    "three_commands": "three_commands",  # the student's three commands, played back
    "controller": "Controller",  # the student's feedback controller, closed loop
    "waypoints": "WaypointController",  # the student's waypoint state machine on planned waypoints
})

#: Which course kinds each check can be run on ("" = a pure-function check, no course).
CHECK_KINDS: Mapping[str, tuple[str, ...]] = MappingProxyType({
    "function": (),
    "odometry": ("open_loop",),
    "reach": ("three_commands", "controller", "waypoints"),
    "wheel_limit": ("three_commands", "controller", "waypoints"),
    "collisions": ("open_loop", "three_commands", "controller", "waypoints"),
    "path_length": ("waypoints",),
})

PLAYBACK_HZ = 200  # [Hz] three-command playback rate (durations are rounded to 5 ms)
WAYPOINT_PASS_RADIUS = 0.03  # [m] the step view counts a waypoint as passed within this


class LabError(InputError):
    """A lab, lab spec or solution file that cannot be used. ``str()`` is one line."""


# --- the spec -------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Course:
    """One run of a course set: a world (with its start, goal and robot applied)."""

    label: str
    world: World
    commands: tuple[tuple[float, float, float], ...] = ()  # open-loop (φ̇_L, φ̇_R [rad/s], duration [s])

    @property
    def start(self) -> Pose:
        return self.world.start

    @property
    def goal(self) -> Pose:
        return self.world.goal

    @property
    def robot(self) -> Robot:
        return self.world.robot


@dataclass(frozen=True)
class CourseSet:
    """Runs that share their settings. Tolerances [m, rad] and the time limit [s] decide
    "reached"; ``true_pose`` False withholds the pose from the student (odometry only)."""

    name: str
    kind: str  # one of COURSE_KINDS
    entry: str  # the student's class or function it runs ("" for open_loop)
    runs: tuple[Course, ...]
    true_pose: bool = True
    time_limit: float | None = None  # [s]; None: each world's own
    position_tolerance: float | None = None  # [m]; None: each world's own
    heading_tolerance: float | None = None  # [rad]; None: each world's own
    encoder_noise: float | None = None  # [ticks per control period]; None: each world's own
    seed: int = 0  # simulation seed (encoder noise)
    planner: str = "RRTConnect"  # waypoints: the OMPL planner
    planner_seed: int = 0  # waypoints: its seed (plans are deterministic)
    stop_time: float = 0.3  # [s] three_commands: the robot stands still this long between commands

    def time_limit_for(self, course: Course) -> float:
        return course.world.settings.time_limit if self.time_limit is None else self.time_limit

    def tolerances_for(self, course: Course) -> tuple[float, float]:
        s = course.world.settings
        return (s.position_tolerance if self.position_tolerance is None else self.position_tolerance,
                s.heading_tolerance if self.heading_tolerance is None else self.heading_tolerance)


@dataclass(frozen=True)
class TestSpec:
    """One graded test. ``check`` is one of CHECK_KINDS; partial credit by the fraction of
    inputs (function checks) or runs (closed-loop checks) that pass."""

    __test__ = False  # not a pytest class

    name: str
    check: str
    points: float
    hidden: bool = False
    description: str = ""
    hint: str = ""  # a lab-specific hint shown when the test fails (the engine has defaults)
    function: str = ""  # function / odometry checks
    cases: int = 50  # function checks: seeded inputs
    seed: int = 0  # function checks: input generator seed
    courses: str = ""  # closed-loop checks: the course set
    position_tolerance: float = 0.01  # [m] odometry checks: allowed drift
    heading_tolerance: float = 0.05  # [rad] odometry checks: allowed heading drift
    max_ratio: float = 1.5  # path_length: path driven ≤ max_ratio × the planner's length
    max_collisions: int = 0  # collisions: allowed contact episodes per run
    max_saturation_time: float = 0.0  # [s] wheel_limit: time commanding beyond the limit, per run


@dataclass(frozen=True)
class Lab:
    """A lab folder and its grading spec."""

    number: int
    slug: str
    title: str
    summary: str
    directory: Path
    robot: str
    true_pose: bool
    functions: tuple[str, ...]  # module-level functions the student writes (checked by name)
    classes: tuple[str, ...]  # classes the student writes
    helpers: tuple[str, ...]  # optional helpers the template offers (not checked)
    run_courses: str  # the course set `sandbox lab run` uses
    run_index: int  # …and which of its runs
    course_sets: Mapping[str, CourseSet]
    tests: tuple[TestSpec, ...]
    source: str

    @property
    def readme_path(self) -> Path:
        return self.directory / "README.md"

    @property
    def template_path(self) -> Path:
        return self.directory / "template.py"

    @property
    def solution_path(self) -> Path:
        return self.directory / "solution.py"

    @property
    def points(self) -> float:
        return sum(t.points for t in self.tests)

    @property
    def public_points(self) -> float:
        return sum(t.points for t in self.tests if not t.hidden)

    def readme(self) -> str:
        try:
            return self.readme_path.read_text(encoding="utf-8")
        except OSError as exc:
            raise LabError(f"{self.readme_path}: cannot read the lab text ({exc.strerror or exc})") from None

    def course_set(self, name: str) -> CourseSet:
        try:
            return self.course_sets[name]
        except KeyError:
            raise LabError(f"{self.source}: courses.{name}: no such course set; expected one of "
                           f"{', '.join(self.course_sets)}") from None

    def test(self, name: str) -> TestSpec:
        for spec in self.tests:
            if spec.name == name:
                return spec
        raise LabError(f"{self.source}: no test named {name!r}")

    def describe(self) -> str:
        """A few lines: the title, what the student writes, the tests and their points."""
        entries = [f"{f}()" for f in self.functions] + [f"class {c}" for c in self.classes]
        lines = [f"Lab {self.number}: {self.title}", f"  {self.summary}", f"  folder:  {self.directory}",
                 f"  write:   {', '.join(entries)}",
                 f"  pose:    {'the true pose is given' if self.true_pose else 'odometry only'}",
                 f"  tests:   {len(self.tests)}, {self.points:g} points "
                 f"({self.public_points:g} public, run by `sandbox lab check {self.number}`)"]
        for spec in self.tests:
            where = f"  [{spec.courses}]" if spec.courses else (f"  [{spec.cases} inputs]" if spec.check == "function" else "")
            lines.append(f"    {spec.name:<28} {spec.points:>5g} pt{'  hidden' if spec.hidden else '        '}"
                         f"  {spec.description}{where}")
        return "\n".join(lines)


# --- reading lab.toml -----------------------------------------------------------------------------


class _Reader(FieldReader):
    """The field reader, plus a lab spec's poses, worlds (cached) and command lists."""

    def __init__(self, source: str, directory: Path):
        super().__init__(source, lambda source, where, expected: LabError(f"{source}: {where}: {expected}"))
        self.directory = directory
        self._worlds: dict[str, World] = {}

    def pose(self, value: Any, where: str) -> Pose:
        x, y, theta = self.numbers(value, where, 3, "[x, y, theta] (m, m, rad)")
        return Pose(x, y, wrap_angle(theta))

    def world(self, name: Any, where: str) -> World:
        name = self.string(name, where)
        if name not in self._worlds:
            local = self.directory / name
            try:
                self._worlds[name] = load_world(local if local.suffix == ".toml" and local.exists() else name)
            except WorldError as exc:
                raise self.fail(where, f"expected a built-in world or a .toml file ({exc})") from None
        return self._worlds[name]

    def commands(self, value: Any, where: str) -> tuple[tuple[float, float, float], ...]:
        """'left,right,seconds;…' → ((φ̇_L, φ̇_R, duration), …)."""
        try:
            return wheel_commands(self.string(value, where))
        except ContractError as exc:
            raise self.fail(where, str(exc)) from None


_LAB_KEYS = {"number", "title", "summary", "robot", "true_pose", "student", "run", "courses", "tests"}
_SET_KEYS = {"kind", "entry", "runs", "random", "true_pose", "time_limit", "position_tolerance", "heading_tolerance",
             "encoder_noise", "seed", "planner", "planner_seed", "stop_time", "robot", "commands"}
_RUN_KEYS = {"world", "start", "goal", "robot", "label", "commands"}
_RANDOM_KEYS = {"world", "count", "seed", "low", "high"}
_TEST_KEYS = {"name", "check", "points", "hidden", "description", "hint", "function", "cases", "seed", "courses",
              "position_tolerance", "heading_tolerance", "max_ratio", "max_collisions", "max_saturation_time"}


def _course(read: _Reader, world: World, where: str, robot: str, label: str, start: Pose | None = None,
            goal: Pose | None = None, commands: tuple = ()) -> Course:
    changes = {}
    if start is not None:
        changes["start"] = start
    if goal is not None:
        changes["goal"] = goal
    try:
        placed = replace(world, **changes).with_robot(robot)  # with_robot validates the poses
    except (WorldError, KeyError) as exc:
        raise read.fail(where, f"expected poses clear of the obstacles of '{world.name}' ({exc})") from None
    return Course(label, placed, commands)


def _read_course_set(read: _Reader, name: str, value: Any, lab_robot: str, lab_true_pose: bool) -> CourseSet:
    where = f"courses.{name}"
    t = read.table(value, where, {"kind"}, _SET_KEYS - {"kind"})
    kind = read.string(t["kind"], f"{where}.kind", tuple(COURSE_KINDS))
    entry = read.string(t.get("entry", COURSE_KINDS[kind]), f"{where}.entry")
    robot = read.string(t.get("robot", lab_robot), f"{where}.robot")
    try:
        robot = get_robot(robot).name
    except KeyError as exc:
        raise read.fail(f"{where}.robot", str(exc.args[0])) from None
    default_commands = read.commands(t["commands"], f"{where}.commands") if "commands" in t else ()
    runs: list[Course] = []
    if not isinstance(t.get("runs", []), list):
        raise read.fail(f"{where}.runs", f"expected a list of {{world = ..., start = ..., goal = ...}} tables, "
                                         f"got {short_repr(t['runs'])}")
    for i, run in enumerate(t.get("runs", [])):
        rw = f"{where}.runs[{i}]"
        r = read.table(run, rw, {"world"}, _RUN_KEYS - {"world"})
        world = read.world(r["world"], f"{rw}.world")
        run_robot = read.string(r.get("robot", robot), f"{rw}.robot")
        start = read.pose(r["start"], f"{rw}.start") if "start" in r else None
        goal = read.pose(r["goal"], f"{rw}.goal") if "goal" in r else None
        commands = read.commands(r["commands"], f"{rw}.commands") if "commands" in r else default_commands
        if kind == "open_loop" and not commands:
            raise read.fail(f"{rw}.commands", "expected wheel commands 'left,right,seconds;…' for an open_loop run")
        label = read.string(r.get("label", world.name), f"{rw}.label")
        runs.append(_course(read, world, rw, run_robot, label, start, goal, commands))
    if "random" in t:
        rw = f"{where}.random"
        r = read.table(t["random"], rw, {"world", "count"}, _RANDOM_KEYS - {"world", "count"})
        world = read.world(r["world"], f"{rw}.world")
        count = read.integer(r["count"], f"{rw}.count", 1)
        rng = np.random.default_rng(read.integer(r.get("seed", 0), f"{rw}.seed"))
        low = read.number(r.get("low", world.bounds[0] + 0.2), f"{rw}.low")
        high = read.number(r.get("high", world.bounds[2] - 0.2), f"{rw}.high")
        if high <= low:
            raise read.fail(f"{rw}.high", f"expected more than low ({low:g}), got {high:g}")
        for k in range(count):
            sx, sy = rng.uniform(low, high, 2)
            s_theta = -rng.uniform(-math.pi, math.pi)  # (−π, π]
            gx, gy = rng.uniform(low, high, 2)
            g_theta = -rng.uniform(-math.pi, math.pi)
            runs.append(_course(read, world, f"{rw} (pose pair {k})", robot, f"{world.name} #{k}",
                                Pose(float(sx), float(sy), float(s_theta)), Pose(float(gx), float(gy), float(g_theta))))
    if not runs:
        raise read.fail(where, "expected at least one run (runs = [...] or random = {...})")

    def optional_number(key: str, **kw) -> float | None:
        return read.number(t[key], f"{where}.{key}", **kw) if key in t else None

    return CourseSet(
        name=name, kind=kind, entry=entry, runs=tuple(runs),
        true_pose=read.boolean(t.get("true_pose", lab_true_pose), f"{where}.true_pose"),
        time_limit=optional_number("time_limit", positive=True),
        position_tolerance=optional_number("position_tolerance", positive=True),
        heading_tolerance=optional_number("heading_tolerance", positive=True),
        encoder_noise=optional_number("encoder_noise", nonnegative=True),
        seed=read.integer(t.get("seed", 0), f"{where}.seed"),
        planner=read.string(t.get("planner", "RRTConnect"), f"{where}.planner"),
        planner_seed=read.integer(t.get("planner_seed", 0), f"{where}.planner_seed"),
        stop_time=read.number(t.get("stop_time", 0.3), f"{where}.stop_time", nonnegative=True),
    )


def _read_test(read: _Reader, value: Any, index: int, sets: Mapping[str, CourseSet], functions: Sequence[str],
               force_hidden: bool = False) -> TestSpec:
    where = f"tests[{index}]"
    t = read.table(value, where, {"name", "check", "points"}, _TEST_KEYS - {"name", "check", "points"})
    name = read.string(t["name"], f"{where}.name")
    where = f"tests[{index}] '{name}'"
    check = read.string(t["check"], f"{where}.check", tuple(CHECK_KINDS))
    kw: dict[str, Any] = {}
    if check in ("function", "odometry"):
        if "function" not in t:
            raise read.fail(f"{where}.function", f"missing; a {check} check needs the student function it tests")
        kw["function"] = read.string(t["function"], f"{where}.function")
        if kw["function"] not in functions:
            raise read.fail(f"{where}.function", f"expected one of the lab's student.functions "
                                                 f"({', '.join(functions) or 'none'}), got {kw['function']!r}")
    if check == "function":
        from .grading.checks import FUNCTION_CHECKS

        if kw["function"] not in FUNCTION_CHECKS:
            raise read.fail(f"{where}.function", f"expected a function the engine can check "
                                                 f"({', '.join(FUNCTION_CHECKS)}), got {kw['function']!r}")
    else:
        if "courses" not in t:
            raise read.fail(f"{where}.courses", f"missing; a {check} check runs on a course set")
        courses = read.string(t["courses"], f"{where}.courses")
        if courses not in sets:
            raise read.fail(f"{where}.courses", f"expected one of the course sets ({', '.join(sets) or 'none'}), "
                                                f"got {courses!r}")
        if sets[courses].kind not in CHECK_KINDS[check]:
            raise read.fail(f"{where}.courses", f"a {check} check runs on {' or '.join(CHECK_KINDS[check])} courses; "
                                                f"'{courses}' is {sets[courses].kind}")
        kw["courses"] = courses
    for key in ("description", "hint"):
        if key in t:
            kw[key] = read.string(t[key], f"{where}.{key}")
    for key in ("cases", "seed", "max_collisions"):
        if key in t:
            kw[key] = read.integer(t[key], f"{where}.{key}", 1 if key == "cases" else 0)
    for key in ("position_tolerance", "heading_tolerance", "max_ratio"):
        if key in t:
            kw[key] = read.number(t[key], f"{where}.{key}", positive=True)
    if "max_saturation_time" in t:
        kw["max_saturation_time"] = read.number(t["max_saturation_time"], f"{where}.max_saturation_time",
                                                nonnegative=True)
    hidden = force_hidden or read.boolean(t.get("hidden", False), f"{where}.hidden")
    return TestSpec(name=name, check=check, points=read.number(t["points"], f"{where}.points", positive=True),
                    hidden=hidden, **kw)


def parse_lab(text: str, directory: Path, source: str = "<string>") -> Lab:
    """Validate the TOML text of a lab spec; ``directory`` is the lab folder."""
    read = _Reader(source, directory)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise read.fail("TOML", f"expected valid TOML ({exc})") from None
    read.table(data, "", {"number", "title", "student", "courses", "tests"}, _LAB_KEYS)
    number = read.integer(data["number"], "number", 1)
    title = read.string(data["title"], "title")
    summary = read.string(data.get("summary", ""), "summary")
    robot = read.string(data.get("robot", "e-puck"), "robot")
    try:
        robot = get_robot(robot).name
    except KeyError as exc:
        raise read.fail("robot", str(exc.args[0])) from None
    true_pose = read.boolean(data.get("true_pose", True), "true_pose")
    student = read.table(data["student"], "student", set(), {"functions", "classes", "helpers"})
    functions = read.strings(student.get("functions", []), "student.functions")
    classes = read.strings(student.get("classes", []), "student.classes")
    helpers = read.strings(student.get("helpers", []), "student.helpers")
    if not functions and not classes:
        raise read.fail("student", "expected at least one of functions = [...] or classes = [...]")

    if not isinstance(data["courses"], dict) or not data["courses"]:
        raise read.fail("courses", f"expected [courses.<name>] tables, got {short_repr(data['courses'])}")
    sets = {name: _read_course_set(read, name, value, robot, true_pose) for name, value in data["courses"].items()}
    for name, cs in sets.items():
        if cs.entry and cs.entry not in functions + classes:
            raise read.fail(f"courses.{name}.entry", f"expected one of the lab's student functions or classes, "
                                                     f"got {cs.entry!r}")

    tests_value = data["tests"]
    if not isinstance(tests_value, list) or not tests_value:
        raise read.fail("tests", "expected at least one [[tests]] table")
    tests = tuple(_read_test(read, t, i, sets, functions) for i, t in enumerate(tests_value))
    names = [t.name for t in tests]
    for name in names:
        if names.count(name) > 1:
            raise read.fail("tests", f"test names must be unique; {name!r} appears {names.count(name)} times")

    run = read.table(data.get("run", {}), "run", set(), {"courses", "index"})
    run_courses = read.string(run.get("courses", next(iter(sets), "")), "run.courses")
    if run_courses not in sets:
        raise read.fail("run.courses", f"expected one of the course sets ({', '.join(sets)}), got {run_courses!r}")
    run_index = read.integer(run.get("index", 0), "run.index")
    if run_index >= len(sets[run_courses].runs):
        raise read.fail("run.index", f"expected an index below {len(sets[run_courses].runs)}, got {run_index}")

    return Lab(number=number, slug=directory.name, title=title, summary=summary, directory=directory, robot=robot,
               true_pose=true_pose, functions=functions, classes=classes, helpers=helpers, run_courses=run_courses,
               run_index=run_index, course_sets=MappingProxyType(sets), tests=tests, source=source)


def list_labs(directory: Path = LABS_DIR) -> list[Lab]:
    """Every lab under ``directory`` (folders with a lab.toml), by number."""
    labs = [load_lab(path.parent) for path in sorted(directory.glob("*/lab.toml"))]
    return sorted(labs, key=lambda lab: lab.number)


def _lab_directory(name: int | str | Path, directory: Path) -> Path:
    text = str(name).strip()
    path = Path(text)
    if path.name == "lab.toml":
        path = path.parent
    if (path / "lab.toml").is_file():
        return path
    folders = sorted(p.parent for p in directory.glob("*/lab.toml"))
    if text.isdigit():
        matches = [p for p in folders if p.name.startswith(f"lab{int(text)}_") or p.name == f"lab{int(text)}"]
    else:
        matches = [p for p in folders if p.name == text or p.name.startswith(text)]
    if len(matches) == 1:
        return matches[0]
    import difflib

    known = ", ".join(p.name for p in folders) or "none"
    close = difflib.get_close_matches(text.lower(), [p.name for p in folders], n=1, cutoff=0.6)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    raise LabError(f"unknown lab {text!r}: expected the number or folder name of a lab ({known}) "
                   f"or the path of a lab folder{hint}")


def load_lab(name: int | str | Path | Lab, directory: Path = LABS_DIR) -> Lab:
    """A lab by number (3), folder name ('lab3_feedback') or path; raises LabError (one line)."""
    if isinstance(name, Lab):
        return name
    folder = _lab_directory(name, directory)
    path = folder / "lab.toml"
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise LabError(f"{path}: cannot read the lab spec ({exc})") from None
    return parse_lab(text, folder, source=str(path))


def with_hidden_tests(lab: Lab, hidden_dir: str | Path) -> Lab:
    """The lab with the extra tests of ``hidden_dir/<slug>.toml`` (or ``hidden_dir/<slug>/lab.toml``);
    they may add course sets of their own and are all hidden. No file: the lab unchanged."""
    base = Path(hidden_dir)
    for path in (base / f"{lab.slug}.toml", base / lab.slug / "lab.toml", base / f"lab{lab.number}.toml"):
        if path.is_file():
            break
    else:
        return lab
    read = _Reader(str(path), lab.directory)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise read.fail("TOML", f"expected a readable TOML file ({exc})") from None
    read.table(data, "", {"tests"}, {"courses", "tests"})
    sets = dict(lab.course_sets)
    extra_sets = data.get("courses", {})
    if not isinstance(extra_sets, dict):
        raise read.fail("courses", f"expected [courses.<name>] tables, got {short_repr(extra_sets)}")
    for name, value in extra_sets.items():
        if name in sets:
            raise read.fail(f"courses.{name}", "a course set of this name is already in the lab spec")
        sets[name] = _read_course_set(read, name, value, lab.robot, lab.true_pose)
    if not isinstance(data["tests"], list):
        raise read.fail("tests", "expected [[tests]] tables")
    extra = tuple(_read_test(read, t, i, sets, lab.functions, force_hidden=True) for i, t in enumerate(data["tests"]))
    return replace(lab, course_sets=MappingProxyType(sets), tests=lab.tests + extra)


# --- the student's file ---------------------------------------------------------------------------

_module_counter = itertools.count(1)


def load_solution(path: str | Path) -> ModuleType:
    """Import a student's file in this process. Errors are LabError with one line a student
    can act on: ``solution.py, line 7: SyntaxError: invalid syntax``, or
    ``solution.py raised NameError: name 'x' is not defined while loading (solution.py, line 3)``."""
    from .grading.protocol import exception_result

    path = Path(path)
    if not path.is_file():
        raise LabError(f"{path}: no such file")
    if path.suffix != ".py":
        raise LabError(f"{path}: expected a Python file (.py)")
    name = f"_sandbox_solution_{next(_module_counter)}_{path.stem}"
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise LabError(f"{path}: cannot be imported as a Python module")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    folder = str(path.resolve().parent)
    sys.path.insert(0, folder)  # the student's own helper modules
    writes_bytecode = sys.dont_write_bytecode
    sys.dont_write_bytecode = True
    try:
        spec.loader.exec_module(module)
    except SyntaxError as exc:  # IndentationError and TabError too
        sys.modules.pop(name, None)
        where = Path(exc.filename).name if exc.filename else path.name
        raise LabError(f"{where}, line {exc.lineno}: {type(exc).__name__}: {exc.msg}") from None
    except KeyboardInterrupt:
        sys.modules.pop(name, None)
        raise
    except BaseException as exc:  # noqa: BLE001 - anything the student's top level does
        sys.modules.pop(name, None)
        result = exception_result(exc, str(path))
        where = path.name if result.line is None else f"{path.name}, line {result.line}"
        raise LabError(f"{path.name} raised {result.error} while loading ({where})") from None
    finally:
        sys.dont_write_bytecode = writes_bytecode
        try:
            sys.path.remove(folder)
        except ValueError:
            pass
    return module


def robot_dict(robot: Robot) -> dict:
    """The robot parameters a student's code receives (plain data, SI units)."""
    return {
        "name": robot.name,
        "wheel_radius": robot.wheel_radius,
        "axle_length": robot.axle_length,
        "max_wheel_speed": robot.max_wheel_speed,
        "max_wheel_accel": robot.max_wheel_accel,
        "encoder_ticks_per_rev": robot.encoder_ticks_per_rev,
        "radius": robot.radius,
    }


def _filename(submission) -> str:
    from .grading.protocol import filename_of

    return filename_of(submission)


def _fail(submission, name: str, result) -> LabError:
    from .grading.protocol import describe_failure

    return LabError(describe_failure(name, result, _filename(submission)))


def check_command(value: Any, name: str) -> tuple[float, float]:
    """A student's wheel command → (φ̇_L, φ̇_R); LabError naming ``name`` when it is not two finite numbers."""
    return contracts.wheel_command(value, f"{name} returned", LabError)


def check_pose(value: Any, name: str) -> list[float]:
    """A student's pose → [x, y, θ]; LabError naming ``name`` when it is not three finite numbers."""
    return contracts.pose(value, f"{name} returned", LabError)


class StudentController:
    """The runner's controller protocol around a student's object (dict in, list out).

    Each tick the observation becomes ``obs.as_dict()``; on a course that withholds the pose
    the first observation still carries the start pose. The returned command is checked: a
    failure, or anything but two finite numbers, raises LabError naming the method.
    ``target`` is the pose being driven to (the goal, or the waypoint the step view tracks).
    """

    def __init__(self, submission, handle, class_name: str, goal: Pose, start: Pose | None = None,
                 waypoints: Sequence[Pose] = (), true_pose: Callable[[], Pose] | None = None):
        self.submission, self.handle, self.class_name = submission, handle, class_name
        self.goal = goal
        self.start = start  # given at the first tick when the course withholds the pose
        self.waypoints = tuple(waypoints)
        self.waypoint = 0  # index of the waypoint the robot drives to, judged on the true pose
        self._previous = start
        self._true_pose = true_pose
        self.last_command: tuple[float, float] = (0.0, 0.0)
        self.ticks = 0

    @property
    def target(self) -> Pose:
        return self.waypoints[self.waypoint] if self.waypoints else self.goal

    @property
    def phase(self) -> str:
        """The waypoint driven to, as the record shows it (the student's own state is not read)."""
        return f"waypoint {self.waypoint + 1}/{len(self.waypoints)}" if self.waypoints else ""

    def _track(self, pose: Pose) -> None:
        """Advance the waypoint index the way a state machine would (for the record and the view)."""
        last = len(self.waypoints) - 1
        while self.waypoint < last:
            w = self.waypoints[self.waypoint]
            prev = self._previous or pose
            leg = (w.x - prev.x, w.y - prev.y)
            near = math.hypot(w.x - pose.x, w.y - pose.y) < WAYPOINT_PASS_RADIUS
            beyond = leg[0] * (pose.x - w.x) + leg[1] * (pose.y - w.y) > 0.0
            if not (near or beyond):
                break
            self._previous = w
            self.waypoint += 1

    def step(self, obs) -> tuple[float, float]:
        data = obs.as_dict()
        if data["pose"] is None and self.ticks == 0 and self.start is not None:
            data["pose"] = list(self.start)
        if self.waypoints and self._true_pose is not None:
            self._track(self._true_pose())
        name = f"{self.class_name}.step"
        result = self.submission.call_method(self.handle, "step", data)
        if not result.ok:
            raise _fail(self.submission, name, result)
        self.last_command = check_command(result.value, name)
        self.ticks += 1
        return self.last_command


# --- running a course -------------------------------------------------------------------------


@dataclass(frozen=True)
class TickInfo:
    """What the step-through view shows after one control tick (angles [rad], speeds [rad/s])."""

    tick: int
    t: float  # [s] after the tick
    pose: Pose  # the true pose
    estimate: tuple[float, float, float] | None  # the student's estimate (lab 1), if any
    target: Pose | None  # the goal or the current waypoint
    rho: float
    alpha: float
    eta: float
    requested: tuple[float, float]
    applied: tuple[float, float]
    saturated: tuple[bool, bool]  # the request was beyond the wheel's limit
    bumped: bool
    waypoint: int | None = None  # index of the waypoint driven to (lab 4)
    waypoints: int = 0
    note: str = ""
    limit: float = math.inf  # [rad/s] the wheel speed limit (the step view marks what the motors held back)


@dataclass(frozen=True)
class LabRun:
    """One run of a course with a student's code: the result, and what the checks need besides.

    ``error`` is set when the student's code failed during the run (then ``result`` may be None).
    ``estimates`` (open-loop runs) maps each odometry function to its N×3 estimates, one row per
    trajectory row (NaN where it failed); ``function_errors`` says why one failed.
    """

    course: Course
    course_set: CourseSet
    result: RunResult | None
    error: str | None = None
    estimates: Mapping[str, np.ndarray] = field(default_factory=dict)
    function_errors: Mapping[str, str] = field(default_factory=dict)
    commands: tuple[tuple[float, float, float], ...] = ()  # three_commands: what the student returned
    plan: Any = None  # waypoints: the PlanResult
    waypoints: tuple[Pose, ...] = ()  # waypoints: as given to the student (θ NaN = None)

    @property
    def trajectory(self):
        return None if self.result is None else self.result.trajectory


def _tick_info(sim: Simulation, tick: int, command, target: Pose | None, bumped: bool, estimate=None,
               waypoint=None, waypoints: int = 0, note: str = "") -> TickInfo:
    pose = sim.true_pose
    if target is not None and math.isfinite(target.x):
        rho, alpha, eta = pose_errors(pose, target)
        if math.isnan(target.theta):
            eta = math.nan
    else:
        rho = alpha = eta = math.nan
    limit = sim.robot.max_wheel_speed
    left, right = float(command[0]), float(command[1])
    applied = tuple(float(v) for v in sim.physics.wheel_speed)
    return TickInfo(tick, sim.time, pose, None if estimate is None else tuple(estimate), target, rho, alpha, eta,
                    (left, right), applied, (abs(left) > limit, abs(right) > limit), bool(bumped),
                    waypoint, waypoints, note, limit)


def _simulation(course: Course, course_set: CourseSet, **kw) -> Simulation:
    return Simulation(course.world, encoder_noise=course_set.encoder_noise, give_pose=course_set.true_pose, **kw)


def _open_loop_run(lab: Lab, course: Course, course_set: CourseSet, submission, functions: Sequence[str], seed: int,
                   on_tick, strict: bool) -> LabRun:
    """Fixed wheel commands; each odometry function the student has rides along on the encoders."""
    robot = course.robot
    r, d, tpr = robot.wheel_radius, robot.axle_length, robot.encoder_ticks_per_rev
    sim = _simulation(course, course_set)
    obs = sim.reset(seed)
    schedule = [(left, right) for left, right, duration in course.commands for _ in range(round(duration * sim.control_hz))]
    phases = [f"command {i + 1}/{len(course.commands)}" for i, (_, _, duration) in enumerate(course.commands)
              for _ in range(round(duration * sim.control_hz))]
    limit = course_set.time_limit_for(course)
    schedule = schedule[: round(limit * sim.control_hz)]
    live = [f for f in functions if submission.has(f)]
    errors: dict[str, str] = {f: _missing(submission, f) for f in functions if f not in live}
    if strict and functions and not live:  # `lab run` needs at least one odometry function to show
        raise LabError(next(iter(errors.values())))
    rows = {f: np.full((len(schedule) + 1, 3), np.nan) for f in functions}
    estimate = {f: list(course.start) for f in live}
    last_ticks = obs.encoders

    def update(k: int, obs) -> None:
        nonlocal last_ticks
        dl, dr = obs.encoders[0] - last_ticks[0], obs.encoders[1] - last_ticks[1]
        last_ticks = obs.encoders
        for f in list(estimate):
            if k > 0:
                if f == "odometry_from_encoders":
                    args = (estimate[f], dl, dr, tpr, r, d)
                else:  # update_odometry: the wheel speeds the encoders measured over the tick
                    scale = 2.0 * math.pi / tpr / obs.dt
                    args = (estimate[f], dl * scale, dr * scale, obs.dt, r, d)
                result = submission.call(f, *args)
                try:
                    if not result.ok:
                        raise _fail(submission, f, result)
                    estimate[f] = check_pose(result.value, f)
                except LabError as exc:
                    if strict:
                        raise
                    errors[f] = str(exc)
                    del estimate[f]
                    continue
            rows[f][k] = estimate[f]

    primary = next((f for f in ("odometry_from_encoders", "update_odometry") if f in estimate), None)
    update(0, obs)
    for k, command in enumerate(schedule):
        # row k of the record: the state at t_k, the estimate from the encoders at t_k, the command
        obs = sim.step(command, estimate=estimate.get(primary) if primary else None, phase=phases[k])
        update(k + 1, obs)
        if on_tick is not None:
            on_tick(_tick_info(sim, k + 1, command, None, obs.bumped, estimate.get(primary),
                               note=f"tick {k + 1}/{len(schedule)}"))
    trajectory = sim.trajectory({"controller": "open loop", "lab": lab.number, "course": course.label,
                                 "commands": [list(c) for c in course.commands]})
    if primary and primary in estimate:
        trajectory.estimate[-1] = estimate[primary]
    drift = ""
    if primary:
        diff = rows[primary][:, :2] - trajectory.pose[:, :2]
        final = float(np.hypot(*diff[-1])) if np.all(np.isfinite(diff[-1])) else math.nan
        drift = f"; odometry ({primary}) drift at the end {final * 1000:.1f} mm"
    message = (f"drove {len(course.commands)} open-loop commands for {sim.time:.2f} s{drift}; "
               f"{trajectory.collision_count} collision(s)")
    result = RunResult(trajectory, "stopped", False, sim.time, math.nan, math.nan, trajectory.collision_count, message)
    return LabRun(course, course_set, result, None, MappingProxyType(rows), MappingProxyType(errors))


def _missing(submission, name: str) -> str:
    from .grading.protocol import CallResult, describe_failure

    return describe_failure(name, CallResult(False, None, None, "missing"), _filename(submission))


def _validate_three(value: Any, name: str) -> tuple[tuple[float, float, float], ...]:
    expected = "expected [[phi_l, phi_r, duration], ×3]: three commands of two wheel speeds (rad/s) and a duration (s)"
    if isinstance(value, (str, bytes, dict)) or not hasattr(value, "__len__") or len(value) != 3:
        raise LabError(f"{name} returned {short_repr(value)}: {expected}")
    commands = []
    for i, item in enumerate(value):
        numbers = contracts.finite_numbers(item, 3)
        if numbers is None:
            raise LabError(f"{name} returned {short_repr(item)} as command {i + 1}: {expected}")
        if numbers[2] < 0:
            raise LabError(f"{name} returned a negative duration {numbers[2]:g} s in command {i + 1}: {expected}")
        commands.append(numbers)
    return tuple(commands)  # type: ignore[return-value]


def _three_command_run(lab: Lab, course: Course, course_set: CourseSet, submission, seed: int, on_tick,
                       strict: bool) -> LabRun:
    """The student's three commands, played back at 200 Hz from standstill, with a pause between."""
    name = course_set.entry
    if not submission.has(name):
        raise LabError(_missing(submission, name))
    result = submission.call(name, list(course.start), list(course.goal), robot_dict(course.robot))
    if not result.ok:
        raise _fail(submission, name, result)
    commands = _validate_three(result.value, name)
    sim = _simulation(course, course_set, control_hz=PLAYBACK_HZ, ir=False)
    sim.reset(seed)
    limit = course_set.time_limit_for(course)
    pause = round(course_set.stop_time * PLAYBACK_HZ)
    schedule: list[tuple[tuple[float, float], str]] = []
    for i, (left, right, duration) in enumerate(commands):
        schedule += [((left, right), f"command {i + 1}/3")] * round(duration * PLAYBACK_HZ)
        schedule += [((0.0, 0.0), f"pause after command {i + 1}")] * pause
    ticks = round(limit * PLAYBACK_HZ)
    outcome = "timeout" if len(schedule) > ticks else ""
    goal = course.goal
    for k, (command, note) in enumerate(schedule[:ticks]):
        obs = sim.step(command, target=goal, phase=note)
        if on_tick is not None:
            on_tick(_tick_info(sim, k + 1, command, goal, obs.bumped, note=note))
    trajectory = sim.trajectory({"controller": "three commands", "lab": lab.number, "course": course.label,
                                 "commands": [list(c) for c in commands], "goal": list(goal)})
    pos_tol, head_tol = course_set.tolerances_for(course)
    rho, _, eta = pose_errors(trajectory.final_pose, goal)
    reached = not outcome and goal_reached(trajectory.final_pose, goal, pos_tol, head_tol)
    outcome = outcome or ("reached" if reached else "stopped")
    trajectory.meta = replace(trajectory.meta, outcome=outcome)  # the figures and the viewer name it
    texts = {"reached": "ended within the goal tolerance", "stopped": "ended outside the goal tolerance",
             "timeout": f"the commands last longer than the {limit:g} s limit"}
    message = (f"{texts[outcome]} after {sim.time:.2f} s; final error ρ = {rho * 1000:.1f} mm, η = {eta:+.3f} rad, "
               f"{trajectory.collision_count} collision(s)")
    run = RunResult(trajectory, outcome, reached, sim.time, rho, eta, trajectory.collision_count, message)
    return LabRun(course, course_set, run, commands=commands)


_plan_cache: dict[tuple, Any] = {}


def planned_waypoints(course: Course, course_set: CourseSet):
    """The OMPL plan for a course (seeded, so deterministic; cached per process)."""
    key = (course.world, course_set.planner, course_set.planner_seed)
    if key not in _plan_cache:
        from .planning import plan

        result = plan(course.world, planner=course_set.planner, seed=course_set.planner_seed)
        if not result.solved:
            raise LabError(f"course {course.label!r}: the planner found no path ({result.message})")
        _plan_cache[key] = result
    return _plan_cache[key]


def _closed_loop_run(lab: Lab, course: Course, course_set: CourseSet, submission, seed: int, on_tick,
                     strict: bool) -> LabRun:
    """The student's controller object (lab 3) or waypoint state machine (lab 4), closed loop."""
    name = course_set.entry
    if not submission.has(name):
        raise LabError(_missing(submission, name))
    robot = course.robot
    plan, waypoints = None, ()
    if course_set.kind == "waypoints":
        if course.world.waypoints:  # fixed in the world file
            waypoints = tuple(course.world.waypoints) + (course.goal,)
        else:
            plan = planned_waypoints(course, course_set)
            waypoints = tuple(Pose(w.x, w.y, math.nan) for w in plan.waypoints[:-1]) + (course.goal,)
        args = (robot_dict(robot), [[w.x, w.y, None if math.isnan(w.theta) else w.theta] for w in waypoints])
    else:
        args = (robot_dict(robot), list(course.goal))
    created = submission.create(name, *args)
    created = _as_created(created)
    if not created.ok:
        raise _fail(submission, f"{name}({'robot, waypoints' if waypoints else 'robot, goal'})", created)
    sim = _simulation(course, course_set)
    controller = StudentController(submission, created.value, name, course.goal,
                                   start=None if course_set.true_pose else course.start,
                                   waypoints=waypoints, true_pose=lambda: sim.true_pose)
    tick = itertools.count(1)

    def tick_hook(obs, command, ctrl) -> None:
        on_tick(_tick_info(sim, next(tick), command, ctrl.target, obs.bumped,
                           waypoint=ctrl.waypoint if waypoints else None, waypoints=len(waypoints)))

    pos_tol, head_tol = course_set.tolerances_for(course)
    meta = {"lab": lab.number, "course": course.label, "true_pose": course_set.true_pose}
    if waypoints:
        meta["waypoints"] = [[w.x, w.y, w.theta] for w in waypoints]
        if plan is not None:
            meta["planned_length"] = plan.length
            meta["plan_path"] = plan.path.tolist()  # drawn by the renderer
    result = run_controller(course.world, controller, seed=seed, time_limit=course_set.time_limit_for(course),
                            position_tolerance=pos_tol, heading_tolerance=head_tol, sim=sim,
                            on_tick=tick_hook if on_tick is not None else None, meta=meta)
    return LabRun(course, course_set, result, plan=plan, waypoints=waypoints)


def _as_created(value):
    """``create`` returns a CallResult (or an object handle with ``ok`` and ``result``)."""
    from .grading.protocol import created

    return created(value)


def run_course(lab: Lab | int | str, courses: str | CourseSet | None = None, index: int | Course = 0,
               submission=None, seed: int | None = None, on_tick: Callable[[TickInfo], None] | None = None,
               strict: bool = True, functions: Sequence[str] | None = None) -> LabRun:
    """Run one course of a course set with a submission (default: the lab's reference solution).

    ``strict`` True raises LabError when the student's code fails; False records it in
    :attr:`LabRun.error` (what the checks do). ``on_tick`` receives a :class:`TickInfo` per tick.
    """
    lab = load_lab(lab)
    course_set = courses if isinstance(courses, CourseSet) else lab.course_set(courses or lab.run_courses)
    course = index if isinstance(index, Course) else course_set.runs[index]
    submission = _submission(lab, submission)
    seed = course_set.seed if seed is None else seed
    try:
        if course_set.kind == "open_loop":
            odometry = functions if functions is not None else tuple(
                f for f in ("odometry_from_encoders", "update_odometry") if f in lab.functions)
            return _open_loop_run(lab, course, course_set, submission, odometry, seed, on_tick, strict)
        if course_set.kind == "three_commands":
            return _three_command_run(lab, course, course_set, submission, seed, on_tick, strict)
        return _closed_loop_run(lab, course, course_set, submission, seed, on_tick, strict)
    except LabError as exc:
        if strict:
            raise
        return LabRun(course, course_set, None, str(exc))


def _submission(lab: Lab, solution):
    """A Submission for ``solution``: None → the lab's reference; a path → imported in-process."""
    if solution is None or isinstance(solution, (str, Path)):
        from .grading.checks import InProcessSubmission

        sub = InProcessSubmission(lab.solution_path if solution is None else Path(solution), capture_output=False)
        if sub.load_error:
            raise LabError(sub.load_error)
        return sub
    from .grading.protocol import load_error_of

    error = load_error_of(solution)
    if error:
        raise LabError(error)
    return solution


def course_for_world(lab: Lab, world: str | Path | World, courses: str | None = None) -> tuple[CourseSet, Course]:
    """The lab's run settings on another world (its own start and goal; the lab's first
    open-loop commands for lab 1)."""
    course_set = lab.course_set(courses or lab.run_courses)
    if not isinstance(world, World):
        try:
            world = load_world(world)
        except WorldError as exc:
            raise LabError(str(exc)) from None
    template = course_set.runs[lab.run_index]
    robot = template.robot.name if world.robot_name == template.world.robot_name else world.robot_name
    try:
        world = world.with_robot(robot)
    except WorldError as exc:
        raise LabError(str(exc)) from None
    return course_set, Course(world.name, world, template.commands)


def run_lab(lab: Lab | int | str, solution=None, world: str | Path | World | None = None, seed: int = 0,
            on_tick: Callable[[TickInfo], None] | None = None) -> RunResult:
    """Run a solution (default: the lab's reference ``solution.py``) on the lab's default course,
    or on ``world`` from its start to its goal, and return the :class:`~sandbox.runner.RunResult`
    (``.trajectory`` holds every tick). Raises LabError when the solution cannot run."""
    return run_lab_course(lab, solution, world, seed, on_tick).result


def run_lab_course(lab: Lab | int | str, solution=None, world: str | Path | World | None = None, seed: int = 0,
                   on_tick: Callable[[TickInfo], None] | None = None) -> LabRun:
    """:func:`run_lab`, returning the :class:`LabRun` (with the plan, waypoints and estimates)."""
    lab = load_lab(lab)
    if world is None:
        course_set = lab.course_set(lab.run_courses)
        course = course_set.runs[lab.run_index]
    else:
        course_set, course = course_for_world(lab, world)
    return run_course(lab, course_set, course, solution, seed=seed, on_tick=on_tick, strict=True)


def check_lab(lab: Lab | int | str, solution=None, include_hidden: bool = False, hidden_dir=None):
    """Run a lab's checks on a solution file (default: the reference) → LabReport."""
    from .grading.checks import run_checks

    lab = load_lab(lab)
    return run_checks(lab, _submission_for_checks(lab, solution), include_hidden=include_hidden, hidden_dir=hidden_dir)


def _submission_for_checks(lab: Lab, solution):
    if solution is None or isinstance(solution, (str, Path)):
        from .grading.checks import InProcessSubmission

        return InProcessSubmission(lab.solution_path if solution is None else Path(solution))
    return solution
