"""The check engine: a lab's tests run against a :class:`~sandbox.grading.protocol.Submission`.

The same checks run in this process (:class:`InProcessSubmission`, what ``sandbox lab check``
uses) and, later, on isolated student code: they only ever call the student's functions and
methods with plain data and judge the plain data that comes back.

* ``function`` tests compare a student function with the reference (:mod:`sandbox.kinematics`)
  on seeded inputs: partial credit by the fraction correct. A wrong answer is compared with the
  classic mistakes (the book's α sign convention, a missing angle wrap, ``atan`` for ``atan2``,
  wheel radius and axle length swapped, …) and the feedback names the one it matches.
* closed-loop tests (``odometry``, ``reach``, ``wheel_limit``, ``collisions``, ``path_length``)
  run the lab's courses in the physics (each run once per :func:`run_checks`, shared by the
  tests on that course set) and give credit by the fraction of runs that pass.

Everything is seeded: the same lab and file give the same report every time.
"""

from __future__ import annotations

import contextlib
import copy
import io
import math
import signal
import threading
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from .. import kinematics as K
from ..contracts import NotPlain, finite_numbers, one_line, to_plain
from ..geometry import Pose, wrap_angle
from ..labs import Lab, LabError, LabRun, TestSpec, load_lab, load_solution, robot_dict, run_course, with_hidden_tests
from ..robots import PRESETS
from .protocol import (CallResult, created, describe_failure, exception_result, filename_of, is_not_implemented,
                       load_error_of)

TAU = 2.0 * math.pi

# --- running the student's file in this process --------------------------------------------------


class _CallTimeout(BaseException):
    """Raised into student code when a call runs over its time budget (not an Exception, so a
    student's ``except Exception`` cannot swallow it)."""


class _Tail(io.TextIOBase):
    """A stdout stand-in that keeps only the last ``keep`` characters written."""

    def __init__(self, keep: int = 2000):
        self.keep, self.text, self.total = keep, "", 0

    def writable(self) -> bool:
        return True

    def write(self, s: str) -> int:
        self.total += len(s)
        self.text = (self.text + s)[-self.keep:]
        return len(s)


class InProcessSubmission:
    """A student's file imported into this process (see :class:`~sandbox.grading.protocol.Submission`).

    Arguments are deep-copied (the student cannot change the engine's data) and return values
    are turned into plain data, so a submission behaves here as it will in isolation. With
    ``capture_output`` what the student prints is kept (``stdout_tail``) instead of shown.
    ``call_timeout`` [s] bounds each call when running in the main thread (SIGALRM).
    """

    def __init__(self, path: str | Path, capture_output: bool = True, call_timeout: float | None = 10.0):
        self.path = Path(path)
        self.filename = self.path.name
        self.capture_output = capture_output
        self.call_timeout = call_timeout
        self._objects: dict[int, Any] = {}
        self._next = 1
        try:
            self.module = load_solution(self.path)
            self.load_error: str | None = None
        except LabError as exc:
            self.module, self.load_error = None, str(exc)

    def has(self, name: str) -> bool:
        return self.module is not None and callable(getattr(self.module, name, None))

    def _run(self, fn: Callable, args: tuple, default_line: int | None, convert: bool = True) -> CallResult:
        args = copy.deepcopy(args)
        tail = _Tail()
        timer = (self.call_timeout is not None and threading.current_thread() is threading.main_thread()
                 and hasattr(signal, "setitimer"))
        previous = None
        if timer:
            def on_alarm(signum, frame):
                raise _CallTimeout()
            previous = signal.signal(signal.SIGALRM, on_alarm)
            signal.setitimer(signal.ITIMER_REAL, self.call_timeout)
        try:
            with contextlib.ExitStack() as stack:
                if self.capture_output:
                    stack.enter_context(contextlib.redirect_stdout(tail))
                    stack.enter_context(contextlib.redirect_stderr(tail))
                value = fn(*args)
        except _CallTimeout:
            return CallResult(False, None, f"still running after {self.call_timeout:g} s", "timeout", None, tail.text)
        except KeyboardInterrupt:
            raise
        except BaseException as exc:  # noqa: BLE001 - whatever the student's code raises
            return exception_result(exc, str(self.path), tail.text, default_line)
        finally:
            if timer:
                signal.setitimer(signal.ITIMER_REAL, 0.0)
                signal.signal(signal.SIGALRM, previous)
        if not convert:
            return CallResult(True, value, None, "ok", None, tail.text)
        try:
            return CallResult(True, to_plain(value), None, "ok", None, tail.text)
        except NotPlain as exc:
            return CallResult(False, None, f"{exc}, not plain data (numbers, lists, dicts)", "bad_output", None,
                              tail.text)

    @staticmethod
    def _first_line(fn: Any) -> int | None:
        code = getattr(fn, "__code__", None) or getattr(getattr(fn, "__init__", None), "__code__", None)
        return getattr(code, "co_firstlineno", None)

    def _missing(self, what: str | None = None) -> CallResult:
        if self.module is None:
            return CallResult(False, None, self.load_error, "crashed")
        return CallResult(False, None, what, "missing")

    def call(self, function_name: str, *args: Any) -> CallResult:
        if not self.has(function_name):
            return self._missing()
        fn = getattr(self.module, function_name)
        return self._run(fn, args, self._first_line(fn))

    def create(self, class_name: str, *args: Any) -> CallResult:
        if not self.has(class_name):
            return self._missing()
        cls = getattr(self.module, class_name)
        result = self._run(cls, args, self._first_line(cls), convert=False)
        if not result.ok:
            return result
        handle = self._next
        self._next += 1
        self._objects[handle] = result.value
        return CallResult(True, handle, None, "ok", None, result.stdout_tail)

    def call_method(self, handle: Any, method_name: str, *args: Any) -> CallResult:
        obj = self._objects.get(handle)
        if obj is None:
            return self._missing("no such object")
        method = getattr(obj, method_name, None)
        if not callable(method):
            return self._missing(f"{type(obj).__name__} has no method {method_name}()")
        return self._run(method, args, self._first_line(method))

    def drop(self, handle: Any) -> None:
        self._objects.pop(handle, None)


# --- reports ------------------------------------------------------------------------------------


@dataclass(frozen=True)
class TestResult:
    """The outcome of one test. ``feedback`` says what happened (the function, one failing input,
    expected vs received); ``hint`` what to try. ``runs`` keeps closed-loop runs for figures."""

    __test__ = False  # not a pytest class

    name: str
    check: str
    score: float
    max_score: float
    passed: bool
    feedback: str
    hint: str | None = None
    hidden: bool = False
    description: str = ""
    cases: int = 0  # inputs or runs tried
    cases_passed: int = 0
    mistakes: tuple[str, ...] = ()  # classic mistakes recognised
    runs: tuple[LabRun, ...] = ()
    run_passed: tuple[bool, ...] = ()  # closed-loop tests: whether each of ``runs`` passed

    def to_dict(self) -> dict:
        return {"name": self.name, "check": self.check, "score": self.score, "max_score": self.max_score,
                "passed": self.passed, "feedback": self.feedback, "hint": self.hint, "hidden": self.hidden,
                "description": self.description, "cases": self.cases, "cases_passed": self.cases_passed,
                "mistakes": list(self.mistakes)}


@dataclass(frozen=True)
class LabReport:
    """Every test's result for one submission."""

    lab: Lab
    solution: str
    tests: tuple[TestResult, ...]
    load_error: str | None = None
    skipped_hidden: tuple[TestSpec, ...] = ()  # hidden tests not run (lab check)

    @property
    def score(self) -> float:
        return round(sum(t.score for t in self.tests), 2)

    @property
    def max_score(self) -> float:
        return round(sum(t.max_score for t in self.tests), 2)

    @property
    def passed(self) -> bool:
        return self.load_error is None and all(t.passed for t in self.tests)

    def result(self, name: str) -> TestResult:
        for t in self.tests:
            if t.name == name:
                return t
        raise KeyError(name)

    def summary(self) -> str:
        """The readable report (the same text ``sandbox grade`` prints), plus a note on the hidden
        tests that were not run."""
        from .report import text_report

        text = text_report({**self.to_dict(), "submission": self.solution})
        if self.skipped_hidden:
            points = sum(s.points for s in self.skipped_hidden)
            text += (f" (public tests); {len(self.skipped_hidden)} hidden test(s) worth {points:g} points "
                     f"are graded later")
        return text

    def to_dict(self) -> dict:
        return {"lab": self.lab.number, "title": self.lab.title, "solution": self.solution, "score": self.score,
                "max_score": self.max_score, "passed": self.passed, "load_error": self.load_error,
                "tests": [t.to_dict() for t in self.tests]}


# --- formatting -----------------------------------------------------------------------------------


def _fmt(value: Any) -> str:
    if isinstance(value, bool) or value is None:
        return repr(value)
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        return f"{float(value):.6g}"
    if isinstance(value, dict):
        return f"<robot {value['name']}>" if "name" in value else "{…}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_fmt(v) for v in value) + "]"
    return one_line(repr(value), 60)


def _call_text(name: str, args: Sequence[Any]) -> str:
    return f"{name}({', '.join(_fmt(a) for a in args)})"


# --- the function checks ---------------------------------------------------------------------------


def _close(a: float, b: float, atol: float = 1e-9, rtol: float = 1e-6) -> bool:
    return abs(a - b) <= atol + rtol * abs(b)


def _vector_equal(a: Sequence[float], b: Sequence[float]) -> bool:
    return all(_close(x, y) for x, y in zip(a, b))


def _angle_diff(a: float, b: float) -> float:
    return abs(math.remainder(a - b, TAU))


def _pose_equal(a: Sequence[float], b: Sequence[float], atol: float = 1e-7) -> bool:
    """Positions within ``atol`` [m], headings equal modulo 2π."""
    return (abs(a[0] - b[0]) <= atol + 1e-7 * abs(b[0]) and abs(a[1] - b[1]) <= atol + 1e-7 * abs(b[1])
            and _angle_diff(a[2], b[2]) <= 1e-7)


@dataclass(frozen=True)
class Mistake:
    """A classic mistake: ``matches(args, received)`` recognises it in a wrong answer."""

    name: str
    hint: str
    matches: Callable[[tuple, Any], bool]


@dataclass(frozen=True)
class FunctionCheck:
    """How to test one student function: seeded inputs, the judgement, the mistakes it knows."""

    name: str
    signature: str
    returns: str
    generate: Callable[[np.random.Generator], tuple]
    judge: Callable[[tuple, Any], tuple[bool, str]]  # (correct, what was expected)
    mistakes: tuple[Mistake, ...] = ()
    hint: str = ""


def _rd(rng: np.random.Generator) -> tuple[float, float]:
    return float(rng.uniform(0.01, 0.05)), float(rng.uniform(0.06, 0.2))


def _vector_judge(reference: Callable, n: int, what: str) -> Callable[[tuple, Any], tuple[bool, str]]:
    def judge(args: tuple, value: Any) -> tuple[bool, str]:
        expected = list(reference(*args))
        got = finite_numbers(value, n)
        if got is None:
            return False, f"expected {what}, {n} finite numbers: {_fmt(expected)}"
        return _vector_equal(got, expected), f"expected {_fmt(expected)}"
    return judge


def _variant(fn: Callable, n: int) -> Callable[[tuple, Any], bool]:
    def matches(args: tuple, value: Any) -> bool:
        got = finite_numbers(value, n)
        return got is not None and _vector_equal(got, list(fn(*args)))
    return matches


SWAPPED_R_D = ("wheel radius and axle length are swapped: the arguments are (…, r, d) with r the wheel "
               "radius and d the axle length, wheel to wheel")
LEFT_RIGHT = ("left and right are swapped: θ̇ = r(φ̇_R − φ̇_L)/d is positive (counter-clockwise, z out of the "
              "table) when the right wheel turns faster")
INVERSE_T = ("you rotated with T⁻¹(θ); robot → world is T(θ): ẋ_I = cos θ·ẋ_R − sin θ·ẏ_R, "
             "ẏ_I = sin θ·ẋ_R + cos θ·ẏ_R")
SIGN_CONVENTION = ("α has the book's sign convention: α = θ_r − atan((y_r − y_g)/(x_r − x_g)) assumes the z axis "
                   "into the table; ours points out of the table, so α = atan2(y_g − y_r, x_g − x_r) − θ_r "
                   "(positive when the goal is to the robot's left)")
ATAN = ("use math.atan2(y_g − y_r, x_g − x_r), not math.atan(dy/dx): atan cannot tell a goal ahead from one "
        "behind (it is off by π whenever x_g < x_r)")
NO_WRAP = ("wrap the angles into (−π, π], e.g. math.atan2(math.sin(a), math.cos(a)); unwrapped, α and η can be "
           "up to 2π and the robot turns the long way round")


# lab 1 ----------------------------------------------------------------------------------------

def _gen_fk(rng):
    r, d = _rd(rng)
    return float(rng.uniform(-10, 10)), float(rng.uniform(-10, 10)), r, d


def _gen_r2w(rng):
    return (float(rng.uniform(-math.pi, math.pi)), float(rng.uniform(-0.3, 0.3)), float(rng.uniform(-0.1, 0.1)),
            float(rng.uniform(-3, 3)))


def _gen_pose(rng, low=-2.0, high=2.0) -> list[float]:
    return [float(rng.uniform(low, high)), float(rng.uniform(low, high)), float(rng.uniform(-math.pi, math.pi))]


def _gen_update(rng):
    r, d = _rd(rng)
    return _gen_pose(rng), float(rng.uniform(-8, 8)), float(rng.uniform(-8, 8)), float(rng.uniform(0.01, 0.1)), r, d


def _gen_ticks(rng):
    r, d = _rd(rng)
    tpr = float(rng.choice([360.0, 1000.0, 4096.0]))
    return _gen_pose(rng), int(rng.integers(-80, 81)), int(rng.integers(-80, 81)), tpr, r, d


def _integrators(pose: Sequence[float], distance: float, turn: float) -> list[list[float]]:
    """The pose after moving ``distance`` while turning by ``turn``, by every first-order-or-better
    scheme we accept: Euler (old heading), Euler with the new heading, the midpoint rule, the exact arc."""
    x, y, theta = pose
    out = []
    for heading in (theta, theta + turn, theta + turn / 2.0):
        out.append([x + distance * math.cos(heading), y + distance * math.sin(heading), theta + turn])
    out.append(list(K.integrate_arc(Pose(x, y, theta), distance, turn)))
    return out


def _update_motion(pose, phi_l, phi_r, dt, r, d) -> tuple[float, float]:
    v, _, w = K.forward_kinematics(phi_l, phi_r, r, d)
    return v * dt, w * dt


def _ticks_motion(pose, dl, dr, tpr, r, d, scale: float = TAU) -> tuple[float, float]:
    s_l, s_r = r * scale * dl / tpr, r * scale * dr / tpr
    return (s_l + s_r) / 2.0, (s_r - s_l) / d


def _odometry_judge(motion: Callable[..., tuple[float, float]]) -> Callable[[tuple, Any], tuple[bool, str]]:
    def judge(args: tuple, value: Any) -> tuple[bool, str]:
        distance, turn = motion(*args)
        candidates = _integrators(args[0], distance, turn)
        expected = f"expected {_fmt([candidates[0][0], candidates[0][1], wrap_angle(candidates[0][2])])} (Euler)"
        got = finite_numbers(value, 3)
        if got is None:
            return False, expected + ": a pose [x, y, theta] of three finite numbers"
        if any(_pose_equal(got, c) for c in candidates):
            return True, expected
        # any other consistent integrator: no farther from the exact arc than Euler is
        arc = candidates[-1]
        spread = max(math.hypot(c[0] - arc[0], c[1] - arc[1]) for c in candidates[:-1])
        ok = math.hypot(got[0] - arc[0], got[1] - arc[1]) <= spread + 1e-9 and _angle_diff(got[2], arc[2]) <= 1e-7
        return ok, expected
    return judge


def _odometry_variant(motion: Callable[..., tuple[float, float]], transform: Callable | None = None):
    def matches(args: tuple, value: Any) -> bool:
        got = finite_numbers(value, 3)
        if got is None:
            return False
        distance, turn = motion(*args)
        candidates = _integrators(args[0], distance, turn)
        if transform is not None:
            candidates = [transform(args[0], c) for c in candidates]
        return any(_pose_equal(got, c, atol=1e-6) for c in candidates)
    return matches


def _mirror_y(pose, c):
    """The step rotated with T⁻¹(θ) instead of T(θ): the y displacement flips."""
    return [c[0], pose[1] - (c[1] - pose[1]), c[2]]


def _no_dt(args: tuple) -> tuple:
    pose, phi_l, phi_r, dt, r, d = args
    return pose, phi_l, phi_r, 1.0, r, d


# lab 2 ----------------------------------------------------------------------------------------

def _gen_ik(rng):
    r, d = _rd(rng)
    return float(rng.uniform(-0.3, 0.3)), float(rng.uniform(-4, 4)), r, d


def _gen_errors(rng):
    while True:
        pose, goal = _gen_pose(rng, 0.0, 2.0), _gen_pose(rng, 0.0, 2.0)
        rho, alpha, eta = K.pose_errors(Pose(*pose), Pose(*goal))
        if rho > 0.01 and abs(alpha) < math.pi - 1e-6 and abs(eta) < math.pi - 1e-6:
            return pose, goal


def _errors_reference(pose, goal) -> list[float]:
    return list(K.pose_errors(Pose(*pose), Pose(*goal)))


def _errors_judge(args: tuple, value: Any) -> tuple[bool, str]:
    expected = _errors_reference(*args)
    got = finite_numbers(value, 3)
    if got is None:
        return False, f"expected (rho, alpha, eta), three finite numbers: {_fmt(expected)}"
    ok = (_close(got[0], expected[0]) and abs(got[1] - expected[1]) <= 1e-7 and abs(got[2] - expected[2]) <= 1e-7)
    return ok, f"expected {_fmt(expected)}"


def _angle_is(value: float, *candidates: float) -> bool:
    """``value`` equals one of the candidates, wrapped into (−π, π] or left unwrapped."""
    return any(abs(value - c) <= 1e-7 or abs(value - wrap_angle(c)) <= 1e-7 for c in candidates)


def _component_mistake(index: int, variants: Callable[[list, list], tuple[float, ...]]):
    def matches(args: tuple, value: Any) -> bool:
        got = finite_numbers(value, 3)
        if got is None:
            return False
        expected = _errors_reference(*args)
        if abs(got[index] - expected[index]) <= 1e-7:
            return False
        # a variant that equals the right angle modulo 2π is a wrapping matter, not this mistake
        distinct = [c for c in variants(*args) if math.isfinite(c) and _angle_diff(c, expected[index]) > 1e-6]
        return _angle_is(got[index], *distinct)
    return matches


def _bearing(pose, goal) -> float:
    return math.atan2(goal[1] - pose[1], goal[0] - pose[0])


def _no_wrap(args: tuple, value: Any) -> bool:
    got = finite_numbers(value, 3)
    if got is None:
        return False
    expected = _errors_reference(*args)
    for i in (1, 2):
        if abs(got[i] - expected[i]) > 1e-7 and _angle_diff(got[i], expected[i]) <= 1e-7:
            return True
    return False


def _rho_squared(args: tuple, value: Any) -> bool:
    got = finite_numbers(value, 3)
    pose, goal = args
    return got is not None and _close(got[0], (goal[0] - pose[0]) ** 2 + (goal[1] - pose[1]) ** 2)


def _gen_three(rng):
    robots = [robot_dict(PRESETS[name]) for name in ("e-puck", "sparki", "turtlebot3-burger")]
    while True:
        pose, goal = _gen_pose(rng, 0.2, 1.8), _gen_pose(rng, 0.2, 1.8)
        if math.hypot(goal[0] - pose[0], goal[1] - pose[1]) > 0.05:
            return pose, goal, robots[int(rng.integers(len(robots)))]


def play_kinematic(pose: Sequence[float], commands: Sequence[Sequence[float]], robot: dict) -> list[Pose]:
    """The poses after each [φ̇_L, φ̇_R, duration] command, by exact kinematics (no physics)."""
    p = Pose(*pose)
    out = []
    for left, right, duration in commands:
        v, _, w = K.forward_kinematics(left, right, robot["wheel_radius"], robot["axle_length"])
        p = K.integrate_arc(p, v * duration, w * duration)
        out.append(p)
    return out


def _three_parse(value: Any) -> list[list[float]] | None:
    if not isinstance(value, list) or len(value) != 3:
        return None
    commands = [finite_numbers(c, 3) for c in value]
    if any(c is None or c[2] < 0 for c in commands):
        return None
    return commands  # type: ignore[return-value]


def _three_judge(args: tuple, value: Any) -> tuple[bool, str]:
    pose, goal, robot = args
    commands = _three_parse(value)
    if commands is None:
        return False, "expected [[phi_l, phi_r, duration], ×3] with durations ≥ 0"
    limit = robot["max_wheel_speed"] * (1 + 1e-9)
    if any(abs(c[0]) > limit or abs(c[1]) > limit for c in commands):
        return False, f"expected wheel speeds within ±{robot['max_wheel_speed']:.4g} rad/s (the robot's limit)"
    end = play_kinematic(pose, commands, robot)[-1]
    ok = math.hypot(end.x - goal[0], end.y - goal[1]) <= 1e-3 and _angle_diff(end.theta, goal[2]) <= 0.005
    return ok, f"expected them to end at the goal {_fmt(goal)} (they end at {_fmt(list(end))})"


def _three_mistake(kind: str):
    def matches(args: tuple, value: Any) -> bool:
        pose, goal, robot = args
        commands = _three_parse(value)
        if commands is None:
            return False
        rho, alpha, eta = _errors_reference(pose, goal)
        if kind == "beyond_limit":
            return any(max(abs(c[0]), abs(c[1])) > robot["max_wheel_speed"] * (1 + 1e-9) for c in commands)
        first = commands[0]
        turn = K.forward_kinematics(first[0], first[1], robot["wheel_radius"], robot["axle_length"])[2] * first[2]
        ends = play_kinematic(pose, commands, robot)
        if kind == "sign":  # −α, or the book's θ_r − atan2(y_r − y_g, x_r − x_g) = π − α
            return (_angle_diff(-alpha, alpha) > 0.05 and _angle_diff(turn, -alpha) <= 0.01) or (
                _angle_diff(turn, math.pi - alpha) <= 0.01 and _angle_diff(math.pi - alpha, alpha) > 0.05)
        if kind == "atan":
            return _angle_diff(turn, alpha + math.pi) <= 0.01 and math.hypot(ends[-1].x - goal[0], ends[-1].y - goal[1]) > 1e-3
        if kind == "last_turn":
            at_goal = math.hypot(ends[-1].x - goal[0], ends[-1].y - goal[1]) <= 1e-3
            return at_goal and _angle_diff(ends[-1].theta, goal[2]) > 0.005
        if kind == "swapped_r_d":
            swapped = dict(robot, wheel_radius=robot["axle_length"], axle_length=robot["wheel_radius"])
            end = play_kinematic(pose, commands, swapped)[-1]
            return math.hypot(end.x - goal[0], end.y - goal[1]) <= 1e-3 and _angle_diff(end.theta, goal[2]) <= 0.005
        return False
    return matches


def _signature_hint(check: "FunctionCheck") -> str:
    return f"the contract is {check.signature} -> {check.returns}"


FUNCTION_CHECKS: dict[str, FunctionCheck] = {}


def _register(check: FunctionCheck) -> None:
    FUNCTION_CHECKS[check.name] = check


_register(FunctionCheck(
    "forward_kinematics", "forward_kinematics(phi_l, phi_r, r, d)", "(x_dot_r, y_dot_r, theta_dot)", _gen_fk,
    _vector_judge(K.forward_kinematics, 3, "(x_dot_r, y_dot_r, theta_dot)"),
    (Mistake("swapped_r_d", SWAPPED_R_D, _variant(lambda pl, pr, r, d: K.forward_kinematics(pl, pr, d, r), 3)),
     Mistake("left_right", LEFT_RIGHT, _variant(lambda pl, pr, r, d: K.forward_kinematics(pr, pl, r, d), 3)),
     Mistake("half_axle", "θ̇ = r(φ̇_R − φ̇_L)/d with d the whole axle length (wheel to wheel), not d/2",
             _variant(lambda pl, pr, r, d: K.forward_kinematics(pl, pr, r, d / 2), 3)),
     Mistake("no_half", "ẋ_R is the mean of the two rim speeds: r(φ̇_L + φ̇_R)/2",
             _variant(lambda pl, pr, r, d: (r * (pl + pr), 0.0, r * (pr - pl) / d), 3))),
    "ẋ_R = r(φ̇_L + φ̇_R)/2, ẏ_R = 0, θ̇ = r(φ̇_R − φ̇_L)/d"))

_register(FunctionCheck(
    "robot_to_world", "robot_to_world(theta, x_dot_r, y_dot_r, theta_dot)", "(x_dot_i, y_dot_i, theta_dot)", _gen_r2w,
    _vector_judge(K.robot_to_world_velocity, 3, "(x_dot_i, y_dot_i, theta_dot)"),
    (Mistake("inverse_T", INVERSE_T, _variant(K.world_to_robot_velocity, 3)),
     Mistake("degrees", "θ is in radians: use math.cos(theta) directly, no conversion",
             _variant(lambda th, x, y, w: K.robot_to_world_velocity(math.radians(th), x, y, w), 3)),
     Mistake("ignores_y_dot_r", "ẏ_R is an input too: include the −sin θ·ẏ_R and cos θ·ẏ_R terms of T(θ)",
             _variant(lambda th, x, y, w: K.robot_to_world_velocity(th, x, 0.0, w), 3))),
    "ξ̇_I = T(θ)·ξ̇_R with T(θ) = [[cos θ, −sin θ, 0], [sin θ, cos θ, 0], [0, 0, 1]]"))

_register(FunctionCheck(
    "update_odometry", "update_odometry(pose, phi_l, phi_r, dt, r, d)", "[x, y, theta]", _gen_update,
    _odometry_judge(_update_motion),
    (Mistake("swapped_r_d", SWAPPED_R_D, _odometry_variant(lambda p, pl, pr, dt, r, d: _update_motion(p, pl, pr, dt, d, r))),
     Mistake("left_right", LEFT_RIGHT, _odometry_variant(lambda p, pl, pr, dt, r, d: _update_motion(p, pr, pl, dt, r, d))),
     Mistake("no_dt", "multiply the world velocity by Δt: pose(k+1) = pose(k) + T(θ)·ξ̇_R·Δt",
             _odometry_variant(lambda *a: _update_motion(*_no_dt(a)))),
     Mistake("inverse_T", INVERSE_T, _odometry_variant(_update_motion, _mirror_y))),
    "pose(k+1) = pose(k) + T(θ_k)·ξ̇_R·Δt with ξ̇_R from forward_kinematics"))

_register(FunctionCheck(
    "odometry_from_encoders", "odometry_from_encoders(pose, delta_ticks_l, delta_ticks_r, ticks_per_rev, r, d)",
    "[x, y, theta]", _gen_ticks, _odometry_judge(_ticks_motion),
    (Mistake("swapped_r_d", SWAPPED_R_D, _odometry_variant(lambda p, dl, dr, t, r, d: _ticks_motion(p, dl, dr, t, d, r))),
     Mistake("left_right", LEFT_RIGHT, _odometry_variant(lambda p, dl, dr, t, r, d: _ticks_motion(p, dr, dl, t, r, d))),
     Mistake("no_2pi", "ticks → radians: Δφ = 2π·Δticks/ticks_per_rev (one revolution is 2π rad)",
             _odometry_variant(lambda p, dl, dr, t, r, d: _ticks_motion(p, dl, dr, t, r, d, scale=1.0))),
     Mistake("degrees", "work in radians: Δφ = 2π·Δticks/ticks_per_rev, not 360·Δticks/ticks_per_rev",
             _odometry_variant(lambda p, dl, dr, t, r, d: _ticks_motion(p, dl, dr, t, r, d, scale=360.0))),
     Mistake("inverse_T", INVERSE_T, _odometry_variant(_ticks_motion, _mirror_y))),
    "each wheel rolls s = r·2π·Δticks/ticks_per_rev; the robot moves (s_L + s_R)/2 and turns (s_R − s_L)/d"))

_register(FunctionCheck(
    "inverse_kinematics", "inverse_kinematics(x_dot, theta_dot, r, d)", "(phi_l, phi_r)", _gen_ik,
    _vector_judge(K.inverse_kinematics, 2, "(phi_l, phi_r)"),
    (Mistake("swapped_r_d", SWAPPED_R_D, _variant(lambda x, w, r, d: K.inverse_kinematics(x, w, d, r), 2)),
     Mistake("left_right", LEFT_RIGHT, _variant(lambda x, w, r, d: K.inverse_kinematics(x, w, r, d)[::-1], 2)),
     Mistake("full_axle", "each wheel is d/2 from the centre: φ̇_L = (ẋ_R − θ̇·d/2)/r, φ̇_R = (ẋ_R + θ̇·d/2)/r",
             _variant(lambda x, w, r, d: K.inverse_kinematics(x, w, r, 2 * d), 2))),
    "φ̇_L = (ẋ_R − θ̇·d/2)/r, φ̇_R = (ẋ_R + θ̇·d/2)/r"))

_register(FunctionCheck(
    "pose_errors", "pose_errors(pose, goal)", "(rho, alpha, eta)", _gen_errors, _errors_judge,
    (Mistake("alpha_sign", SIGN_CONVENTION, _component_mistake(1, lambda p, g: (
        p[2] - math.atan2(p[1] - g[1], p[0] - g[0]), p[2] - _bearing(p, g),
        p[2] - math.atan((p[1] - g[1]) / (p[0] - g[0])) if p[0] != g[0] else math.nan))),
     Mistake("atan", ATAN, _component_mistake(1, lambda p, g: (
        math.atan((g[1] - p[1]) / (g[0] - p[0])) - p[2] if g[0] != p[0] else math.nan,))),
     Mistake("no_theta", "α is the bearing seen from the robot: subtract its heading, α = atan2(…) − θ_r",
             _component_mistake(1, lambda p, g: (_bearing(p, g),))),
     Mistake("eta_sign", "η = θ_g − θ_r: how far the robot still has to turn to the goal heading",
             _component_mistake(2, lambda p, g: (p[2] - g[2],))),
     Mistake("no_wrap", NO_WRAP, _no_wrap),
     Mistake("rho_squared", "ρ is the distance: take the square root, math.hypot(dx, dy)", _rho_squared)),
    "ρ = √(Δx² + Δy²), α = atan2(y_g − y_r, x_g − x_r) − θ_r, η = θ_g − θ_r, angles wrapped into (−π, π]"))

_register(FunctionCheck(
    "three_commands", "three_commands(pose, goal, robot)", "[[phi_l, phi_r, duration], ×3]", _gen_three,
    _three_judge,
    (Mistake("beyond_limit", "keep every wheel speed within robot['max_wheel_speed']: beyond it the motor saturates "
                             "and the robot does not turn or drive as far as you computed (problem 1)",
             _three_mistake("beyond_limit")),
     Mistake("sign", SIGN_CONVENTION, _three_mistake("sign")),
     Mistake("atan", ATAN, _three_mistake("atan")),
     Mistake("last_turn", "after the first turn the heading is θ_r + α; the last turn must be η − α (wrapped) to end "
                          "at the goal heading", _three_mistake("last_turn")),
     Mistake("swapped_r_d", SWAPPED_R_D, _three_mistake("swapped_r_d"))),
    "turn by α, drive ρ, turn by η − α; each command's wheel speeds from inverse_kinematics, durations ≥ 0"))

CLASS_SIGNATURES = {
    "Controller": "class Controller: __init__(self, robot, goal); step(self, obs) -> [phi_l, phi_r]",
    "WaypointController": "class WaypointController: __init__(self, robot, waypoints); step(self, obs) -> [phi_l, phi_r]",
}


def _signature(name: str) -> str:
    base = name.split(".")[0].split("(")[0]
    if base in FUNCTION_CHECKS:
        return FUNCTION_CHECKS[base].signature
    return CLASS_SIGNATURES.get(base, name)


def _failure_hint(name: str, result: CallResult, filename: str) -> str:
    """What to do about a call that did not return a value."""
    if result.kind == "missing":
        return f"define {_signature(name)} at the top level of {filename} (names as in the README)"
    if is_not_implemented(result):
        inner = getattr(result, "function", None)
        return f"replace the `raise NotImplementedError` in {inner or name} with your code"
    if result.kind == "exception" and "TypeError" in (result.error or "") and "argument" in (result.error or ""):
        return f"check the arguments: the contract is {_signature(name)}"
    if result.kind == "timeout":
        return "look for a loop that never ends; each call must return within a few milliseconds"
    if result.kind == "bad_output":
        return "return plain numbers in a list or tuple"
    return "run your function on this input yourself to see the error"


def _text_hint(text: str, signature: str) -> str:
    if "not implemented" in text:
        return "replace the `raise NotImplementedError` with your code"
    if " is missing from " in text:
        return f"define {signature} at the top level of your file (names as in the README)"
    if "TypeError" in text and "argument" in text:
        return f"check the arguments: the contract is {signature}"
    if "returned" in text and "expected" in text:
        return "return plain numbers in the shape the README gives"
    return "fix the error above first; the rest of the checks depend on it"


def _function_test(spec: TestSpec, submission, filename: str) -> TestResult:
    check = FUNCTION_CHECKS[spec.function]
    base = dict(name=spec.name, check=spec.check, max_score=spec.points, hidden=spec.hidden,
                description=spec.description)
    rng = np.random.default_rng(spec.seed)
    cases = [check.generate(rng) for _ in range(spec.cases)]
    if not submission.has(check.name):
        result = CallResult(False, None, None, "missing")
        return TestResult(score=0.0, passed=False, feedback=describe_failure(check.name, result, filename),
                          hint=_failure_hint(check.name, result, filename), cases=len(cases), **base)
    passed, first_failure, first_error, first_hint = 0, None, None, None
    mistakes: Counter[str] = Counter()
    for args in cases:
        result = submission.call(check.name, *args)
        if not result.ok:
            if first_error is None:
                first_error = f"{describe_failure(check.name, result, filename)} on {_call_text(check.name, args)}"
                first_hint = _failure_hint(check.name, result, filename)
            if result.kind in ("missing", "timeout", "crashed", "memory") or is_not_implemented(result):
                break  # every other input would fail the same way
            continue
        ok, expected = check.judge(args, result.value)
        if ok:
            passed += 1
            continue
        if first_failure is None:
            first_failure = f"{_call_text(check.name, args)} returned {_fmt(result.value)}; {expected}"
        for mistake in check.mistakes:
            try:
                if mistake.matches(args, result.value):
                    mistakes[mistake.name] += 1
            except (ArithmeticError, ValueError, TypeError):
                pass
    n = len(cases)
    score = round(spec.points * passed / n, 2)
    lines = [f"{passed} of {n} inputs correct"]
    for text in (first_error, first_failure):
        if text:
            lines.append(text)
    known = {m.name: m for m in check.mistakes}
    top = [name for name, _ in mistakes.most_common(2)]
    if top:
        named = ", ".join(f"{name} ({mistakes[name]} of {n - passed} wrong answers)" for name in top)
        lines.append(f"recognised mistake: {named}")
        hint = " — and ".join(known[name].hint for name in top)
    elif first_error and not first_failure:
        hint = first_hint
    else:
        hint = check.hint or _signature_hint(check)
    return TestResult(score=score, passed=passed == n, feedback="\n".join(lines), hint=hint, cases=n,
                      cases_passed=passed, mistakes=tuple(top), **base)


# --- closed-loop checks ---------------------------------------------------------------------------

DEFAULT_HINTS = {
    "wheel_limit": ("problem 1: when a wheel speed from inverse kinematics exceeds max_wheel_speed, scale *both* "
                    "wheels by the same factor (limit / the larger one): the ratio, and so the turn, is kept"),
    "collisions": "keep clear of obstacles and walls: turn on the spot when |α| is large instead of driving wide arcs",
    "path_length": ("stay on the planned path: pass the waypoints in order, and slow down or turn on the spot at "
                    "sharp corners instead of cutting or overshooting them"),
    "odometry": ("the function tests above show which step is off; a wrong formula shows up here as drift that "
                 "grows with the distance driven"),
}


def _run_label(run: LabRun) -> str:
    return run.course.label


def _limit_excess(run: LabRun) -> tuple[float, float]:
    """(time [s] with a request beyond the wheel limit, the largest request [rad/s])."""
    traj = run.trajectory
    limit = run.course.robot.max_wheel_speed
    requested = np.abs(traj.requested)
    beyond = (requested > limit * (1 + 1e-6) + 1e-9).any(axis=1)
    dt = np.diff(traj.t, append=traj.t[-1])
    return float(dt[beyond].sum()), float(requested.max()) if len(requested) else 0.0


def _collision_text(run: LabRun) -> str:
    traj = run.trajectory
    if not len(traj.contacts):
        starts = np.flatnonzero(np.diff(np.concatenate([[0], traj.bumped.astype(np.int8)])) == 1)
        return f"the first at t = {traj.t[starts[0]]:.2f} s" if len(starts) else ""
    t, index, _ = traj.contacts[0]
    index = int(index)
    obstacles = run.course.world.obstacles
    what = "the arena wall" if index < 0 or index >= len(obstacles) else obstacles[index].label
    return f"the first at t = {t:.2f} s with {what}"


def _probe_obs(robot) -> dict:
    return {"t": 0.0, "dt": 0.05, "encoders": [0, 0], "pose": [0.0, 0.0, 0.0], "bumped": False,
            "ir": [robot.ir.max_range] * len(robot.ir.angles), "lidar": []}


def _probe(submission, run: LabRun) -> str | None:
    """Ask a fresh controller what it does at two simple poses; a hint when it turns or drives
    the wrong way (the classic sign-convention mistake)."""
    robot = run.course.robot
    entry = run.course_set.entry
    r, d = robot.wheel_radius, robot.axle_length
    for goal, want in (([0.5, 0.5 * math.tan(0.3), 0.0], "left"), ([0.5, 0.0, 0.0], "forward")):
        args = (robot_dict(robot), [goal + []] if run.course_set.kind == "waypoints" else goal)
        made = created(submission.create(entry, *args))
        if not made.ok:
            return None
        result = submission.call_method(made.value, "step", _probe_obs(robot))
        drop = getattr(submission, "drop", None)
        if drop is not None:
            drop(made.value)
        value = finite_numbers(result.value, 2) if result.ok else None
        if value is None:
            return None
        x_dot, _, theta_dot = K.forward_kinematics(value[0], value[1], r, d)
        if want == "left" and theta_dot < -1e-9:
            return "with the goal 0.3 rad to its left, your controller turns right. " + SIGN_CONVENTION
        if want == "forward" and x_dot <= 1e-9 and abs(theta_dot) > 1e-9:
            return "with the goal straight ahead, your controller turns on the spot instead of driving. " + SIGN_CONVENTION
    return None


def _diagnose(run: LabRun, submission) -> str:
    """A hint for a run that did not reach its goal, from what the trajectory shows."""
    traj = run.trajectory
    goal = run.course.goal
    pos_tol, head_tol = run.course_set.tolerances_for(run.course)
    distance = np.hypot(traj.pose[:, 0] - goal.x, traj.pose[:, 1] - goal.y)
    initial, final, closest = float(distance[0]), float(distance[-1]), float(distance.min())
    heading = _angle_diff(traj.pose[-1, 2], goal.theta) if math.isfinite(goal.theta) else 0.0
    beyond, _ = _limit_excess(run)
    if run.course_set.kind == "three_commands":
        end = play_kinematic(list(run.course.start), run.commands, robot_dict(run.course.robot))[-1]
        if math.hypot(end.x - goal.x, end.y - goal.y) > 1e-3 or _angle_diff(end.theta, goal.theta) > 0.005:
            return "your commands do not end at the goal even without physics: see the three_commands test"
        if beyond > 0:
            return DEFAULT_HINTS["wheel_limit"]
        return ("the commands are right on paper, but motors take time to change speed (max_wheel_accel): each "
                "command starts and ends at rest, so choose speeds the motor reaches well within the command, "
                "e.g. ω ≤ √(max_wheel_accel·Φ) for a wheel travel Φ, or slower commands")
    if final <= pos_tol and heading > head_tol:
        return ("problem 3: the robot got to the position but not the heading — α and η both steer θ̇; near the goal "
                "let η take over (or turn on the spot to the goal heading once the position is reached)")
    if final > initial + 0.05:
        return _probe(submission, run) or ("the robot drove away from the goal: check the signs of α and θ̇ "
                                           "(counter-clockwise is positive, z out of the table)")
    if run.result.collisions and run.result.outcome != "reached":
        return f"the robot hit something ({_collision_text(run)}) and did not recover: " + DEFAULT_HINTS["collisions"]
    if closest < 0.05 and final > pos_tol and traj.path_length > 2.0 * initial + 0.3:
        return ("problem 2: ẋ_R ≫ θ̇ — the robot circles the goal instead of turning towards it; slow down when |α| "
                "is large (ẋ·cos α), or turn on the spot first")
    if beyond > 0:
        return DEFAULT_HINTS["wheel_limit"]
    if run.result.outcome == "timeout" and final < initial:
        return ("the robot approaches but too slowly or stops short: ẋ = p1·ρ becomes tiny near the goal; keep a "
                f"minimum speed until within {pos_tol * 1000:g} mm, then stop")
    probe = _probe(submission, run)
    return probe or "watch the run step by step (sandbox lab run … --step) to see where it goes wrong"


def _evaluate(spec: TestSpec, run: LabRun, submission) -> tuple[bool, str, str | None]:
    """(passed, what happened on this run, a hint when it failed)."""
    label = _run_label(run)
    if spec.check == "odometry":
        error = run.function_errors.get(spec.function)
        if error:
            return False, f"{label}: {error}", _text_hint(error, _signature(spec.function))
        est, true = run.estimates[spec.function], run.trajectory.pose
        position = np.hypot(est[:, 0] - true[:, 0], est[:, 1] - true[:, 1])
        heading = np.abs(np.remainder(est[:, 2] - true[:, 2] + math.pi, TAU) - math.pi)
        k = int(np.argmax(position))
        worst_p, worst_h = float(position.max()), float(heading.max())
        ok = worst_p <= spec.position_tolerance and worst_h <= spec.heading_tolerance
        text = (f"{label}: drift up to {worst_p * 1000:.1f} mm and {worst_h:.3f} rad (allowed "
                f"{spec.position_tolerance * 1000:g} mm, {spec.heading_tolerance:g} rad), worst at t = "
                f"{run.trajectory.t[k]:.2f} s")
        return ok, text, None if ok else (spec.hint or DEFAULT_HINTS["odometry"])
    if run.error is not None:
        return False, f"{label}: {run.error}", _text_hint(run.error, _signature(run.course_set.entry))
    result = run.result
    if spec.check == "reach":
        ok = result.reached
        return ok, f"{label}: {result.message}", None if ok else (spec.hint or _diagnose(run, submission))
    if spec.check == "wheel_limit":
        time, largest = _limit_excess(run)
        ok = time <= spec.max_saturation_time + 1e-9
        limit = run.course.robot.max_wheel_speed
        text = (f"{label}: commanded up to {largest:.2f} rad/s (limit {limit:.2f}); "
                f"{time:.2f} s beyond the limit (allowed {spec.max_saturation_time:g} s)")
        return ok, text, None if ok else (spec.hint or DEFAULT_HINTS["wheel_limit"])
    if spec.check == "collisions":
        count = result.collisions
        ok = count <= spec.max_collisions
        text = f"{label}: {count} collision(s)" + (f", {_collision_text(run)}" if count else "")
        return ok, text, None if ok else (spec.hint or DEFAULT_HINTS["collisions"])
    if spec.check == "path_length":
        planned = run.plan.length if run.plan is not None else float("nan")
        driven = run.trajectory.path_length
        if not result.reached:
            return False, f"{label}: did not reach the goal, so the path does not count ({result.message})", \
                spec.hint or _diagnose(run, submission)
        ratio = driven / planned if planned > 0 else float("inf")
        ok = ratio <= spec.max_ratio
        text = (f"{label}: drove {driven:.2f} m, {ratio:.2f}× the planner's {planned:.2f} m "
                f"(allowed {spec.max_ratio:g}×)")
        return ok, text, None if ok else (spec.hint or DEFAULT_HINTS["path_length"])
    raise LabError(f"unknown check {spec.check!r}")


_SUMMARY = {
    "odometry": "{passed} of {n} drives within the drift tolerance",
    "reach": "{passed} of {n} runs reached the goal",
    "wheel_limit": "{passed} of {n} runs kept every wheel command within the limit",
    "collisions": "{passed} of {n} runs without collisions",
    "path_length": "{passed} of {n} runs reached the goal on a path close to the planner's",
}


def _closed_loop_test(spec: TestSpec, runs: Sequence[LabRun], submission) -> TestResult:
    outcomes = [_evaluate(spec, run, submission) for run in runs]
    n, passed = len(outcomes), sum(ok for ok, _, _ in outcomes)
    lines = [_SUMMARY[spec.check].format(passed=passed, n=n)]
    failures = [(run, text, hint) for run, (ok, text, hint) in zip(runs, outcomes) if not ok]
    # the same failure on several runs (a function that raises, say) is one line
    groups: dict[str, list[str]] = {}
    for run, text, _ in failures:
        label = _run_label(run)
        detail = text[len(label) + 2:] if text.startswith(label + ": ") else text
        groups.setdefault(detail, []).append(label)
    shown = 0
    for detail, labels in groups.items():
        if shown == 3:
            lines.append(f"… and {sum(len(v) for v in list(groups.values())[3:])} more")
            break
        where = labels[0] if len(labels) == 1 else (f"all {n} runs" if len(labels) == n else
                                                    f"{len(labels)} runs ({', '.join(labels[:3])}{', …' if len(labels) > 3 else ''})")
        lines.append(f"{where}: {detail}")
        shown += 1
    hint = failures[0][2] if failures else None
    return TestResult(name=spec.name, check=spec.check, score=round(spec.points * passed / n, 2),
                      max_score=spec.points, passed=passed == n, feedback="\n".join(lines), hint=hint,
                      hidden=spec.hidden, description=spec.description, cases=n, cases_passed=passed,
                      runs=tuple(runs), run_passed=tuple(bool(ok) for ok, _, _ in outcomes))


# --- the entry point ------------------------------------------------------------------------------


def run_checks(lab: Lab | int | str, submission, include_hidden: bool = False,
               hidden_dir: str | Path | None = None) -> LabReport:
    """Run a lab's tests on a submission (a Submission, or a path imported in-process).

    Hidden tests (``hidden = true`` in lab.toml, and every test of ``hidden_dir/<lab>.toml``)
    run only with ``include_hidden``. Never raises for what the student's code does: a file that
    does not load gets a report with every test at zero and the reason.
    """
    lab = load_lab(lab)
    if hidden_dir is not None:
        lab = with_hidden_tests(lab, hidden_dir)
    if isinstance(submission, (str, Path)):
        submission = InProcessSubmission(submission)
    filename = filename_of(submission)
    specs = [s for s in lab.tests if include_hidden or not s.hidden]
    skipped = tuple(s for s in lab.tests if s.hidden and not include_hidden)
    load_error = load_error_of(submission)
    if load_error:
        results = tuple(TestResult(name=s.name, check=s.check, score=0.0, max_score=s.points, passed=False,
                                   feedback=load_error, hint="fix this first: the file must import without errors",
                                   hidden=s.hidden, description=s.description) for s in specs)
        return LabReport(lab, filename, results, load_error, skipped)

    cache: dict[str, list[LabRun]] = {}

    def runs_of(name: str) -> list[LabRun]:
        if name not in cache:
            course_set = lab.course_set(name)
            cache[name] = [run_course(lab, course_set, course, submission, strict=False) for course in course_set.runs]
        return cache[name]

    results = []
    for spec in specs:
        if spec.check == "function":
            results.append(_function_test(spec, submission, filename))
        else:
            results.append(_closed_loop_test(spec, runs_of(spec.courses), submission))
    return LabReport(lab, filename, tuple(results), None, skipped)
