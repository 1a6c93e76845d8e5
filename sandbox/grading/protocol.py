"""The submission interface the checks are written against: in-process now, isolated later.

A *submission* is a student's file. The check engine never touches the student's objects
directly; it asks the submission to call a function, create an object or call a method, with
plain data (numbers, lists, dicts, None) in and plain data out, and gets a :class:`CallResult`
back. :class:`sandbox.grading.checks.InProcessSubmission` imports the file in this process;
``sandbox.grading.isolation.IsolatedSubmission`` runs it in a separate, locked-down process.
Both implement :class:`Submission` and both return :class:`CallResult`.

Conventions every implementation follows (the checks and their feedback rely on them):

* ``kind`` is one of :data:`CALL_KINDS`. ``ok`` is True exactly when ``kind == "ok"``.
* ``kind == "exception"``: ``error`` is ``"<ExceptionType>: <message>"`` (one line) and ``line``
  is the line of the deepest traceback frame inside the student's file (None if no frame is),
  ``function`` the name of the function that frame is in.
* ``kind == "missing"``: the function, class or method does not exist (or is not callable).
* ``kind == "bad_output"``: the value could not be turned into plain data; ``error`` says what it was.
* Return values are plain data: tuples arrive as lists, numpy scalars and arrays as floats and
  lists (exactly what a JSON round trip would give).
* ``create`` returns a CallResult whose ``value`` is an opaque handle for ``call_method`` (an
  object with ``ok`` and ``result``, like ``IsolatedSubmission``'s ObjectHandle, is accepted too:
  see :func:`created`).
* ``error`` may instead be a whole sentence that names what was called (as the isolated runner
  writes them: ``"update_odometry raised ZeroDivisionError: … (solution.py, line 12)"``);
  :func:`describe_failure` passes such sentences through.

Optional attributes a submission may have (read with ``getattr`` and a default):
``filename`` (the file's name, for messages; default "your solution") and ``load_error``
(a one-line message when the file could not be imported at all; default None).
"""

from __future__ import annotations

import os
import re
import traceback
from dataclasses import dataclass, replace
from types import TracebackType
from typing import Any, Callable, Protocol, runtime_checkable

#: Every value of :attr:`CallResult.kind`.
CALL_KINDS: tuple[str, ...] = ("ok", "missing", "exception", "timeout", "crashed", "bad_output", "memory",
                               "output_limit")
#: The kinds of a failed call after which the submission's process was stopped (its objects are gone).
STOPPING_KINDS: tuple[str, ...] = ("timeout", "crashed", "memory", "output_limit")


@dataclass(frozen=True)
class CallResult:
    """The outcome of one call into a submission (in-process or isolated)."""

    ok: bool  # the call returned a value (which may still be a wrong one: check it)
    value: Any = None  # the returned value as plain data (numbers, strings, lists, dicts, None)
    error: str | None = None  # one line a student can act on; None when ok
    kind: str = "ok"  # one of CALL_KINDS
    line: int | None = None  # line in the student's file (deepest frame there)
    stdout_tail: str = ""  # the last characters the call printed
    label: str = ""  # what was called, e.g. "forward_kinematics" or "Controller.step"
    function: str | None = None  # the student function the failing line is in

    def checked(self, checker: Callable[..., tuple[bool, Any]]) -> "CallResult":
        """Run ``checker(value, what=label)`` on an ``ok`` result; ``checker`` returns
        ``(True, clean_value)`` or ``(False, message)``, and a refused value becomes ``bad_output``."""
        if not self.ok:
            return self
        good, out = checker(self.value, what=self.label or "the submission")
        if good:
            return replace(self, value=out)
        return replace(self, ok=False, kind="bad_output", error=str(out))

    @property
    def exception_type(self) -> str | None:
        """The exception's class name for ``kind == "exception"`` (from ``error``)."""
        if self.kind != "exception" or not self.error:
            return None
        head = self.error.split(":", 1)[0].strip()
        return head if head.isidentifier() else None

    @property
    def not_implemented(self) -> bool:
        """The student's code raised NotImplementedError (the templates do)."""
        return is_not_implemented(self)


@runtime_checkable
class Submission(Protocol):
    """What the check engine needs from a student's file."""

    def has(self, name: str) -> bool:
        """True when the file defines a callable (function or class) of this name."""
        ...

    def call(self, function_name: str, *args: Any) -> CallResult:
        """Call a module-level function with plain-data arguments."""
        ...

    def create(self, class_name: str, *args: Any) -> CallResult:
        """Instantiate a class; on success ``value`` is a handle for :meth:`call_method`."""
        ...

    def call_method(self, handle: Any, method_name: str, *args: Any) -> CallResult:
        """Call a method of an object made by :meth:`create`."""
        ...


# --- helpers shared by the implementations and the checks ----------------------------------------


def _same_file(a: str, b: str) -> bool:
    try:
        return os.path.realpath(a) == os.path.realpath(b)
    except (OSError, ValueError):
        return False


def student_frame(tb: TracebackType | None, path: str) -> tuple[int | None, str | None]:
    """(line, function name) of the deepest traceback frame whose file is ``path``."""
    line = function = None
    for frame, lineno in traceback.walk_tb(tb):
        if _same_file(frame.f_code.co_filename, path):
            line, function = lineno, frame.f_code.co_name
    return line, function


def one_line(text: object, limit: int = 240) -> str:
    """Collapse whitespace and shorten, so a message always fits one line."""
    flat = " ".join(str(text).split())
    return flat if len(flat) <= limit else flat[: limit - 1] + "…"


def exception_result(exc: BaseException, path: str, stdout_tail: str = "",
                     default_line: int | None = None) -> CallResult:
    """A CallResult describing an exception raised while running the student's file."""
    line, function = student_frame(exc.__traceback__, path)
    if isinstance(exc, SyntaxError) and exc.filename and _same_file(exc.filename, path):
        line, function = exc.lineno, None
    if line is None:
        line = default_line
    if isinstance(exc, MemoryError):
        return CallResult(False, None, "MemoryError: ran out of memory", "memory", line, stdout_tail, function=function)
    if isinstance(exc, SystemExit):
        return CallResult(False, None, f"SystemExit: the code called exit({exc.code!r})", "crashed", line,
                          stdout_tail, function=function)
    message = one_line(exc) if str(exc) else ""
    text = f"{type(exc).__name__}: {message}" if message else type(exc).__name__
    return CallResult(False, None, text, "exception", line, stdout_tail, function=function)


def is_not_implemented(result: Any) -> bool:
    """The call raised NotImplementedError (what the templates do). Works on any CallResult flavour."""
    return getattr(result, "kind", None) == "exception" and "NotImplementedError" in (getattr(result, "error", None) or "")


def created(value: Any) -> Any:
    """Normalise what ``create`` returned into a CallResult-like object whose ``value`` is the
    handle to pass to ``call_method``: a CallResult is kept; an object handle with ``ok`` and
    ``result`` (as ``IsolatedSubmission.create`` returns) is unwrapped; anything else is a handle."""
    if hasattr(value, "kind") and hasattr(value, "ok") and hasattr(value, "value"):
        return value
    if hasattr(value, "ok") and hasattr(value, "result"):
        r = value.result
        return CallResult(bool(value.ok), value if value.ok else None, getattr(r, "error", None),
                          getattr(r, "kind", "ok" if value.ok else "crashed"), getattr(r, "line", None),
                          getattr(r, "stdout_tail", ""))
    return CallResult(True, value)


_WHERE = re.compile(r"\(([^()]*, line \d+[^()]*)\)\s*$")


def _is_sentence(error: str, name: str) -> bool:
    """An implementation that already wrote the whole message (naming what was called)."""
    base = name.split("(")[0]
    return (error.startswith(base + " ") or error.startswith(base + "()") or error.startswith(base + ":")
            or error.startswith("cannot call ") or " could not be imported" in error
            or error.startswith("the submission") or error.startswith("restarting the submission"))


def describe_failure(name: str, result: Any, filename: str = "your solution") -> str:
    """One line naming the student's function, what went wrong and where.

    >>> describe_failure("update_odometry", CallResult(False, None, "ZeroDivisionError: float division by zero",
    ...                  "exception", 12), "solution.py")
    'update_odometry raised ZeroDivisionError: float division by zero (solution.py, line 12)'
    """
    error = getattr(result, "error", None) or ""
    line = getattr(result, "line", None)
    function = getattr(result, "function", None)
    where = filename if line is None else f"{filename}, line {line}"
    if function and function not in name.split(".")[-1:] and function != "<module>":
        where += f", in {function}"
    kind = getattr(result, "kind", "crashed")
    if is_not_implemented(result):
        found = _WHERE.search(error) if _is_sentence(error, name) else None
        return f"{name} is not implemented yet: it raises NotImplementedError ({found.group(1) if found else where})"
    if error and _is_sentence(error, name):
        return error
    if kind == "missing":
        return f"{name} is missing from {filename}" + (f" ({error})" if error else "")
    if kind == "exception":
        return f"{name} raised {error} ({where})"
    if kind == "timeout":
        return f"{name} did not return in time ({error or 'an endless loop?'})"
    if kind == "memory":
        return f"{name} ran out of memory ({where})"
    if kind == "output_limit":
        return f"{name} printed too much output ({error or 'over the limit'})"
    if kind == "bad_output":
        return f"{name} returned {error or 'a value that is not plain data'}"
    if kind == "crashed":
        return f"{name} crashed: {error or 'the process ended'} ({where})"
    return f"{name} failed: {error}"


def load_error_of(submission: Any) -> str | None:
    """Why the submission's file could not be imported, or None: its ``load_error``, or the
    ``import_result`` of an implementation that has one."""
    error = getattr(submission, "load_error", None)
    if error:
        return error
    result = getattr(submission, "import_result", None)
    if result is not None and not getattr(result, "ok", True):
        return getattr(result, "error", None) or "the file could not be imported"
    return None


def filename_of(submission: Any) -> str:
    """The student's file name for messages."""
    return getattr(submission, "filename", None) or "your solution"
