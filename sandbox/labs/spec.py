"""A lab's spec: ``labs/<lab>/lab.toml`` read into frozen dataclasses (format: labs/README.md).

Everything about a lab comes from its folder: its number and title, the functions and classes
the student writes and their signatures, which functions an open-loop run calls for odometry
(and with what), its course sets and its tests. Every error names the file and the field.
"""

from __future__ import annotations

import difflib
import math
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import MappingProxyType
from typing import Any, Mapping, Sequence

import numpy as np

from ..contracts import ContractError, short_repr, wheel_commands
from ..errors import InputError
from ..fields import FieldReader
from ..folders import LABS_DIR, WORLDS_DIR
from ..geometry import Pose, wrap_angle
from ..robots import Robot, get_robot
from ..world import World, WorldError, load_world

__all__ = ["CHECK_KINDS", "CLOSED_LOOP_KINDS", "COURSE_KINDS", "ODOMETRY_INPUTS", "Course", "CourseSet", "Lab", "LabError",
           "SpecError", "TestSpec", "fit_course", "fit_lab", "fit_world", "lab_directory", "lab_folders", "list_labs",
           "load_lab", "parse_lab"]


#: What each kind of course runs: the student entry point it needs, by default.
COURSE_KINDS: Mapping[str, str] = MappingProxyType({
    "open_loop": "",  # fixed wheel commands; the student's odometry functions ride along
    "three_commands": "three_commands",  # the student's three commands, played back
    "controller": "Controller",  # the student's feedback controller, closed loop
    "waypoints": "WaypointController",  # the student's waypoint state machine on planned waypoints
    "obstacles": "Controller",  # the student's controller among unknown obstacles, on its own sensors (lab 5)
    "map": "",  # the student's grid searches on the course's occupancy grid, the result driven (lab 6)
})

#: Which course kinds each check can be run on ("" = a pure-function check, no course).
CHECK_KINDS: Mapping[str, tuple[str, ...]] = MappingProxyType({
    "function": (),
    "odometry": ("open_loop",),
    "reach": ("three_commands", "controller", "waypoints", "obstacles"),
    "wheel_limit": ("three_commands", "controller", "waypoints", "obstacles"),
    "collisions": ("open_loop", "three_commands", "controller", "waypoints", "obstacles"),
    "path_length": ("waypoints", "obstacles"),
    "bumps": ("obstacles",),  # at most max_bumps bump episodes per run
    "gives_up": ("obstacles",),  # an unreachable goal: gave_up set within the time limit
    "grid_path": ("map",),  # the function's path is valid on the grid and in the world
    "grid_shortest": ("map",),  # … and at most max_ratio × the grid optimum
    "fewer_expansions": ("map",),  # astar expands fewer cells than dijkstra
    "no_path": ("map",),  # the function answers None on an unsolvable course
    "smoothing": ("map",),  # smooth: fewer cells, in sight, ≤ max_ratio × the shortest path
    "drive": ("map",),  # the smoothed A* path driven by the reference follower: reached, no collision
})

#: Checks that test one named student function (``function`` in the test's table).
FUNCTION_KEYED = frozenset({"function", "odometry", "grid_path", "grid_shortest", "no_path"})

#: What an odometry function is given each tick of an open-loop run, by the name lab.toml uses.
ODOMETRY_INPUTS: Mapping[str, str] = MappingProxyType({
    "encoder_ticks": "(pose, delta_ticks_l, delta_ticks_r, ticks_per_rev, r, d): the encoder ticks of the tick",
    "wheel_speeds": "(pose, phi_l, phi_r, dt, r, d): the wheel speeds the encoders measured over the tick",
})


class LabError(InputError):
    """A lab, lab spec or solution file that cannot be used. ``str()`` is one line."""


class SpecError(LabError):
    """The instructor's side is at fault, never the student's: a lab spec, a hidden spec or a
    course that cannot be used (unreadable, unsolvable, ...). One line, exit status 3."""

    exit_status = 3


#: The course kinds that run in closed loop (the student's controller, or for a map the path it planned):
#: world files of a hidden folder join their hidden course sets.
CLOSED_LOOP_KINDS = ("controller", "waypoints", "obstacles", "map")


# --- the spec -------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Course:
    """One run of a course set: a world (with its start, goal and robot applied)."""

    label: str
    world: World
    commands: tuple[tuple[float, float, float], ...] = ()  # open-loop (φ̇_L, φ̇_R [rad/s], duration [s])
    time_scale: float = 1.0  # a course set's own time limit is stretched by this for a slower robot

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
    settle_time: float = 0.5  # [s] controller, waypoints: at rest in the goal this long to have reached it
    resolution: float = 0.01  # [m] map: the occupancy grid's cell size

    def time_limit_for(self, course: Course) -> float:
        return course.world.settings.time_limit if self.time_limit is None else self.time_limit * course.time_scale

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
    # reach: how a run's credit splits (sandbox/grading/rubric.py); the shares sum to 1
    position_share: float = 0.6  # full within the position tolerance, linear to 0 at zero_at × it
    heading_share: float = 0.3  # the same curve on |η|, times the position credit
    time_share: float = 0.1  # reached runs: full up to par_time × the time limit, linear to 0 at it
    zero_at: float = 5.0  # × the tolerance: no credit for a final error this large
    par_time: float = 0.5  # × the time limit
    max_bumps: int = 3  # bumps: bump episodes allowed per run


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
    odometry: Mapping[str, str]  # function → one of ODOMETRY_INPUTS, called by open-loop runs (first: shown)
    signatures: Mapping[str, str]  # function or class → its contract, for hints ("" keys absent: the engine's)
    run_courses: str  # the course set `sandbox lab run` uses
    run_index: int  # …and which of its runs
    course_sets: Mapping[str, CourseSet]
    tests: tuple[TestSpec, ...]
    source: str
    limits: Mapping[str, float] = field(default_factory=lambda: MappingProxyType({}))  # LIMIT_KEYS → [s]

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
        super().__init__(source, lambda source, where, expected: SpecError(f"{source}: {where}: {expected}"))
        self.directory = directory
        self._worlds: dict[str, World] = {}

    def pose(self, value: Any, where: str) -> Pose:
        x, y, theta = self.numbers(value, where, 3, "[x, y, theta] (m, m, rad)")
        return Pose(x, y, wrap_angle(theta))

    def world(self, name: Any, where: str) -> World:
        """A built-in world by name ('maze'), or a world file by its path — relative to this
        spec's own folder, never to the current directory."""
        name = self.string(name, where)
        if name not in self._worlds:
            path = Path(name)
            is_path = path.suffix.lower() in (".toml", ".yaml", ".yml") or len(path.parts) > 1
            source = (path if path.is_absolute() else self.directory / path) if is_path else None
            if source is not None and not source.is_file():
                raise self.fail(where, f"expected a world file at {source} (paths are relative to the spec's "
                                       f"folder), found nothing")
            if source is None:  # a built-in world's name (load_world's message names the known ones)
                builtin = WORLDS_DIR / f"{name}.toml"
                source = builtin if builtin.is_file() else name
            try:
                self._worlds[name] = load_world(source)
            except WorldError as exc:
                raise self.fail(where, f"expected a built-in world or a world file ({exc})") from None
        return self._worlds[name]

    def commands(self, value: Any, where: str) -> tuple[tuple[float, float, float], ...]:
        """'left,right,seconds;…' → ((φ̇_L, φ̇_R, duration), …)."""
        try:
            return wheel_commands(self.string(value, where))
        except ContractError as exc:
            raise self.fail(where, str(exc)) from None


_LAB_KEYS = {"number", "title", "summary", "robot", "true_pose", "student", "run", "courses", "tests", "limits"}

#: ``[limits]`` of lab.toml: the isolated grader's budgets a lab may raise (its runs are long, or
#: its functions search big grids), in seconds.
LIMIT_KEYS = ("call_seconds", "total_seconds", "cpu_seconds")
_SET_KEYS = {"kind", "entry", "runs", "random", "true_pose", "time_limit", "position_tolerance", "heading_tolerance",
             "encoder_noise", "seed", "planner", "planner_seed", "stop_time", "settle_time", "robot", "commands",
             "resolution"}
_RUN_KEYS = {"world", "start", "goal", "robot", "label", "commands"}
_RANDOM_KEYS = {"world", "count", "seed", "low", "high"}
_TEST_KEYS = {"name", "check", "points", "hidden", "description", "hint", "function", "cases", "seed", "courses",
              "position_tolerance", "heading_tolerance", "max_ratio", "max_collisions", "max_saturation_time",
              "position_share", "heading_share", "time_share", "zero_at", "par_time",
              "max_bumps"}
_SHARE_KEYS = ("position_share", "heading_share", "time_share")


def _course(read: _Reader, world: World, where: str, robot: str, label: str, start: Pose | None = None,
            goal: Pose | None = None, commands: tuple = ()) -> Course:
    changes = {}
    if start is not None:
        changes["start"] = start
    if goal is not None:
        changes["goal"] = goal
    try:
        placed = replace(world, **changes).with_robot(world.robot_name)  # with_robot validates the poses
        fitted = fit_world(placed, robot)
    except (WorldError, KeyError) as exc:
        raise read.fail(where, f"expected poses clear of the obstacles of '{world.name}' ({exc})") from None
    return Course(label, fitted, commands, fitted.settings.time_limit / placed.settings.time_limit)


def fit_world(world: World, robot: str) -> World:
    """The one way a course is fitted to a robot, for ``robot =`` in a spec and ``--robot`` alike:
    :meth:`World.fitted_to` (scaled up for a larger footprint, more time for a slower robot)."""
    return world.fitted_to(robot)


def fit_course(course: Course, robot: str) -> Course:
    """``course`` fitted to ``robot``; its time scale grows with the world's time limit."""
    fitted = fit_world(course.world, robot)
    stretch = fitted.settings.time_limit / course.world.settings.time_limit
    return replace(course, world=fitted, time_scale=course.time_scale * stretch)


def fit_lab(lab: "Lab", robot: str | None) -> "Lab":
    """Every course of ``lab`` fitted to ``robot`` (``--robot`` on lab run, lab check and grade)."""
    if not robot:
        return lab
    try:
        get_robot(robot)
    except KeyError as exc:
        raise LabError(f"--robot: {exc.args[0]}") from None
    sets = {name: replace(cs, runs=tuple(fit_course(c, robot) for c in cs.runs)) for name, cs in lab.course_sets.items()}
    return replace(lab, robot=get_robot(robot).name, course_sets=MappingProxyType(sets))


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
        settle_time=_settle_time(read, t, where, kind),
        resolution=read.number(t.get("resolution", 0.01), f"{where}.resolution", positive=True),
    )


def _settle_time(read: _Reader, t: Mapping[str, Any], where: str, kind: str) -> float:
    if "settle_time" not in t:
        return 0.5
    if kind not in ("controller", "waypoints"):
        raise read.fail(f"{where}.settle_time", f"only controller and waypoints courses settle; this one is {kind}")
    return read.number(t["settle_time"], f"{where}.settle_time", nonnegative=True)


def _rubric(read: _Reader, t: Mapping[str, Any], where: str, check: str) -> dict[str, float]:
    """A reach test's credit split (position, heading, time shares; zero_at; par_time)."""
    given = [key for key in _SHARE_KEYS + ("zero_at", "par_time") if key in t]
    if not given:
        return {}
    if check != "reach":
        raise read.fail(f"{where}.{given[0]}", f"only reach tests split their credit; this is a {check} test")
    kw = {key: read.number(t[key], f"{where}.{key}", nonnegative=True) for key in given}
    defaults = TestSpec("", "", 1.0)
    shares = [kw.get(key, getattr(defaults, key)) for key in _SHARE_KEYS]
    if abs(sum(shares) - 1.0) > 1e-9:
        field = next(k for k in given if k in _SHARE_KEYS)
        raise read.fail(f"{where}.{field}", f"expected position_share + heading_share + time_share = 1, got "
                                            f"{' + '.join(f'{v:g}' for v in shares)} = {sum(shares):g}")
    if kw.get("zero_at", 5.0) <= 1.0:
        raise read.fail(f"{where}.zero_at", f"expected a number above 1 (× the tolerance), got {kw['zero_at']:g}")
    if not 0.0 < kw.get("par_time", 0.5) <= 1.0:
        raise read.fail(f"{where}.par_time", f"expected a fraction of the time limit in (0, 1], got {kw['par_time']:g}")
    return kw


def _read_test(read: _Reader, value: Any, index: int, sets: Mapping[str, CourseSet], functions: Sequence[str],
               force_hidden: bool = False) -> TestSpec:
    where = f"tests[{index}]"
    t = read.table(value, where, {"name", "check", "points"}, _TEST_KEYS - {"name", "check", "points"})
    name = read.string(t["name"], f"{where}.name")
    where = f"tests[{index}] '{name}'"
    check = read.string(t["check"], f"{where}.check", tuple(CHECK_KINDS))
    kw: dict[str, Any] = {}
    if check in FUNCTION_KEYED:
        if "function" not in t:
            raise read.fail(f"{where}.function", f"missing; a {check} check needs the student function it tests")
        kw["function"] = read.string(t["function"], f"{where}.function")
        if kw["function"] not in functions:
            raise read.fail(f"{where}.function", f"expected one of the lab's student.functions "
                                                 f"({', '.join(functions) or 'none'}), got {kw['function']!r}")
    if check != "function":  # (the engine's function checks are looked up when the checks run)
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
    for key in ("cases", "seed", "max_collisions", "max_bumps"):
        if key in t:
            kw[key] = read.integer(t[key], f"{where}.{key}", 1 if key == "cases" else 0)
    for key in ("position_tolerance", "heading_tolerance", "max_ratio"):
        if key in t:
            kw[key] = read.number(t[key], f"{where}.{key}", positive=True)
    if "max_saturation_time" in t:
        kw["max_saturation_time"] = read.number(t["max_saturation_time"], f"{where}.max_saturation_time",
                                                nonnegative=True)
    kw.update(_rubric(read, t, where, check))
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
    student = read.table(data["student"], "student", set(), {"functions", "classes", "helpers", "odometry",
                                                             "signatures"})
    functions = read.strings(student.get("functions", []), "student.functions")
    classes = read.strings(student.get("classes", []), "student.classes")
    helpers = read.strings(student.get("helpers", []), "student.helpers")
    odometry = read.table(student.get("odometry", {}), "student.odometry", set(), set(functions))
    for name, inputs in odometry.items():
        read.string(inputs, f"student.odometry.{name}", tuple(ODOMETRY_INPUTS))
    signatures = read.table(student.get("signatures", {}), "student.signatures", set(), set(functions + classes))
    for name, text in signatures.items():
        read.string(text, f"student.signatures.{name}")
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

    limits_table = read.table(data.get("limits", {}), "limits", set(), set(LIMIT_KEYS))
    limits = {key: read.number(value, f"limits.{key}", positive=True) for key, value in limits_table.items()}

    return Lab(number=number, slug=directory.name, title=title, summary=summary, directory=directory, robot=robot,
               true_pose=true_pose, functions=functions, classes=classes, helpers=helpers,
               odometry=MappingProxyType(dict(odometry)), signatures=MappingProxyType(dict(signatures)),
               run_courses=run_courses,
               run_index=run_index, course_sets=MappingProxyType(sets), tests=tests, source=source,
               limits=MappingProxyType(limits))


def lab_folders(directory: Path = LABS_DIR) -> dict[int, Path]:
    """Lab number → folder, for every folder under ``directory`` with a lab.toml (read lightly:
    only its ``number``; a folder whose spec does not say is left out until it is loaded)."""
    found: dict[int, Path] = {}
    for path in sorted(directory.glob("*/lab.toml")):
        try:
            number = tomllib.loads(path.read_text(encoding="utf-8")).get("number")
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
            continue
        if isinstance(number, int) and not isinstance(number, bool) and number not in found:
            found[number] = path.parent
    return dict(sorted(found.items()))


def list_labs(directory: Path = LABS_DIR) -> list[Lab]:
    """Every lab under ``directory`` (folders with a lab.toml), by number."""
    labs = [load_lab(path.parent) for path in sorted(directory.glob("*/lab.toml"))]
    return sorted(labs, key=lambda lab: lab.number)


def lab_directory(name: int | str | Path, directory: Path = LABS_DIR) -> Path:
    """The folder of a lab given by number, folder name or path; LabError (one line, with a
    'did you mean') when there is none."""
    text = str(name).strip()
    path = Path(text)
    if path.name == "lab.toml":
        path = path.parent
    if (path / "lab.toml").is_file():
        return path
    folders = sorted(p.parent for p in directory.glob("*/lab.toml"))
    if text.isdigit():
        numbered = lab_folders(directory)
        matches = [numbered[int(text)]] if int(text) in numbered else []
    else:
        matches = [p for p in folders if p.name == text or p.name.startswith(text)]
    if len(matches) == 1:
        return matches[0]
    known = ", ".join(p.name for p in folders) or "none"
    close = difflib.get_close_matches(text.lower(), [p.name for p in folders], n=1, cutoff=0.6)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    raise LabError(f"unknown lab {text!r}: expected the number or folder name of a lab ({known}) "
                   f"or the path of a lab folder{hint}")


def load_lab(name: int | str | Path | Lab, directory: Path = LABS_DIR) -> Lab:
    """A lab by number (3), folder name ('lab3_feedback') or path; raises LabError (one line)."""
    if isinstance(name, Lab):
        return name
    folder = lab_directory(name, directory)
    path = folder / "lab.toml"
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise LabError(f"{path}: cannot read the lab spec ({exc})") from None
    return parse_lab(text, folder, source=str(path))
