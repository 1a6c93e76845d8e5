"""A student's file: imported in this process, called with plain data, its answers checked.

:func:`load_solution` imports the file with messages a student can act on;
:class:`InProcessSubmission` is the :class:`~sandbox.grading.protocol.Submission` of a file run
here (``sandbox lab check``, notebooks; the isolated one is :mod:`sandbox.grading.isolation`);
:class:`StudentController` wraps a student's controller object (dict in, list out) into the
runner's protocol.
"""

from __future__ import annotations

import builtins
import contextlib
import copy
import importlib.util
import io
import itertools
import math
import signal
import sys
import threading
from pathlib import Path
from types import ModuleType
from typing import Any, Callable, Sequence

from .. import contracts
from ..contracts import NotPlain, to_plain
from ..geometry import Pose
from ..grading.protocol import CallResult, describe_failure, exception_result, filename_of, load_error_of
from ..robots import Robot
from .spec import Lab, LabError

__all__ = ["InProcessSubmission", "StudentController", "call_methods", "check_command", "check_pose", "load_solution",
           "reference_solution", "robot_dict", "submission_for"]

WAYPOINT_PASS_RADIUS = 0.03  # [m] the step view counts a waypoint as passed within this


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
        self._folder = str(self.path.parent.resolve())
        try:
            self.module = load_solution(self.path)
            self.load_error: str | None = None
        except LabError as exc:
            self.module, self.load_error = None, str(exc)

    def has(self, name: str) -> bool:
        return self.module is not None and callable(getattr(self.module, name, None))

    def _run(self, fn: Callable, args: tuple, default_line: int | None, convert: bool = True) -> CallResult:
        args = _copied(args)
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
                stack.enter_context(_NoSandbox(self._folder))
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


_module_counter = itertools.count(1)
_SCALARS = (int, float, bool, str, type(None))


def _copied(value: Any) -> Any:
    """A copy the student's code may change at will: plain data (what the engine sends) copied
    directly, anything else deep-copied."""
    kind = type(value)
    if kind in _SCALARS:
        return value
    if kind is list:
        return [_copied(v) for v in value]
    if kind is tuple:
        return tuple(_copied(v) for v in value)
    if kind is dict:
        return {k: _copied(v) for k, v in value.items()}
    return copy.deepcopy(value)


class _NoSandbox:
    """While the student's code runs here, ``import sandbox`` in it fails as it does in isolation
    (where the package is not there at all), so ``lab check`` and ``grade`` accept and refuse the
    same files with the same words. Only the student's own files (its folder) are refused; this
    process's own imports go through. Not a boundary — the isolation is — just the same answer."""

    def __init__(self, folder: str):
        self.folder = folder  # resolved
        self.previous: Callable | None = None

    def _guarded(self, name, globals=None, locals=None, fromlist=(), level=0):
        if level == 0 and name.partition(".")[0] == "sandbox" and globals is not None:
            where = str(globals.get("__file__") or "")
            if where and Path(where).resolve().is_relative_to(self.folder):
                raise ModuleNotFoundError("No module named 'sandbox'", name="sandbox")
        return self.previous(name, globals, locals, fromlist, level)

    def __enter__(self) -> "_NoSandbox":
        self.previous = builtins.__import__
        builtins.__import__ = self._guarded
        return self

    def __exit__(self, *exc) -> None:
        builtins.__import__ = self.previous


def load_failure(filename: str, exc: BaseException, line: int | None, error: str) -> str:
    """Why a student's file did not load, in the words of the isolated loader
    (:mod:`sandbox.grading.isolation`), so both loaders say the same thing:
    ``solution.py could not be compiled: SyntaxError: invalid syntax (solution.py, line 7)`` or
    ``importing solution.py raised NameError: name 'x' is not defined (solution.py, line 3)``."""
    if isinstance(exc, SyntaxError):  # IndentationError and TabError too; str() names the place
        return f"{filename} could not be compiled: {type(exc).__name__}: {' '.join(str(exc).split())}"
    where = filename if line is None else f"{filename}, line {line}"
    return f"importing {filename} raised {error} ({where})"


def load_solution(path: str | Path) -> ModuleType:
    """Import a student's file in this process. Errors are LabError with one line a student
    can act on, the same as the isolated loader's (:func:`load_failure`)."""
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
        with _NoSandbox(str(path.parent.resolve())):
            spec.loader.exec_module(module)
    except KeyboardInterrupt:
        sys.modules.pop(name, None)
        raise
    except BaseException as exc:  # noqa: BLE001 - anything the student's top level does
        sys.modules.pop(name, None)
        result = exception_result(exc, str(path))
        raise LabError(load_failure(path.name, exc, result.line, result.error)) from None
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
        "ir_bearings": list(robot.ir.angles),  # [rad] robot frame, counter-clockwise from straight ahead
        "ir_range": robot.ir.max_range,  # [m] from the rim; a reading this large means nothing seen
        "lidar_range": robot.lidar_range,  # [m] from the centre
    }


def call_failure(submission, name: str, result) -> LabError:
    """LabError describing a call of ``name`` that did not return a value."""
    return LabError(describe_failure(name, result, filename_of(submission)))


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
                 waypoints: Sequence[Pose] = (), true_pose: Callable[[], Pose] | None = None,
                 watch_gave_up: bool = False):
        self.submission, self.handle, self.class_name = submission, handle, class_name
        self.watch_gave_up = watch_gave_up  # lab 5: read the object's ``gave_up`` after every step
        self.gave_up_at: float | None = None  # [s] when ``gave_up`` became True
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

    @property
    def done(self) -> bool | None:
        """True once the student gave up (the runner then ends the run); None otherwise, so the
        runner ends a run at the goal as for any controller that does not say when it is done."""
        return True if self.gave_up_at is not None else None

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
        return self.accept(obs, [self.submission.call_method(handle, name, *args)
                                 for handle, name, args in self.calls(obs)])

    def calls(self, obs) -> list[tuple[Any, str, tuple]]:
        """The calls into the submission one tick takes: (handle, method, args) — its ``step``,
        and on lab 5 a read of ``gave_up`` after it. :meth:`accept` takes their results."""
        data = obs.as_dict()
        if data["pose"] is None and self.ticks == 0 and self.start is not None:
            data["pose"] = list(self.start)
        if self.waypoints and self._true_pose is not None:
            self._track(self._true_pose())
        calls = [(self.handle, "step", (data,))]
        if self.watch_gave_up and self.gave_up_at is None:
            calls.append((self.handle, "__getattribute__", ("gave_up",)))
        return calls

    def accept(self, obs, results: Sequence) -> tuple[float, float]:
        """The checked wheel command from the results of :meth:`calls`; LabError when it failed."""
        name = f"{self.class_name}.step"
        result = results[0]
        if not result.ok:
            raise call_failure(self.submission, name, result)
        self.last_command = check_command(result.value, name)
        self.ticks += 1
        if len(results) > 1 and self._gave_up(results[1]):
            self.gave_up_at = obs.t + obs.dt
        return self.last_command

    def _gave_up(self, result) -> bool:
        """The object's ``gave_up`` attribute, read through the submission like every other value
        (a method call of ``__getattribute__``: the protocol only calls). True only if it is True."""
        if not result.ok and result.kind not in ("exception", "missing"):
            raise call_failure(self.submission, f"{self.class_name}.gave_up", result)
        return result.ok and result.value is True


def call_methods(submission, calls: Sequence[tuple[Any, str, Sequence]]) -> list:
    """Results of (handle, method, args) calls, in one exchange where the submission can
    (:meth:`~sandbox.grading.isolation.IsolatedSubmission.call_methods`), else one by one."""
    batch = getattr(submission, "call_methods", None)
    if batch is not None:
        return batch(calls)
    return [submission.call_method(handle, name, *args) for handle, name, args in calls]


def missing_message(submission, name: str) -> str:
    """What to say when the student's file does not define ``name``."""
    return describe_failure(name, CallResult(False, None, None, "missing"), filename_of(submission))


def reference_solution(lab: Lab) -> Path:
    """The lab's reference ``solution.py``; LabError saying where it lives when it is not here
    (an installed package leaves the references out: they belong to the repository)."""
    if not lab.solution_path.is_file():
        raise LabError(f"lab {lab.number}: no reference solution here ({lab.solution_path} is not installed with the "
                       f"package; it is labs/{lab.slug}/solution.py in the repository): pass --solution FILE")
    return lab.solution_path


def submission_for(lab: Lab, solution, capture_output: bool = True, strict: bool = False):
    """A Submission for ``solution``: None → the lab's reference; a path → imported in this process;
    anything else is taken to be a Submission already. ``strict``: LabError when it does not load."""
    if solution is None or isinstance(solution, (str, Path)):
        sub = InProcessSubmission(reference_solution(lab) if solution is None else Path(solution),
                                  capture_output=capture_output)
        if strict and sub.load_error:
            raise LabError(sub.load_error)
        return sub
    error = load_error_of(solution)
    if strict and error:
        raise LabError(error)
    return solution
