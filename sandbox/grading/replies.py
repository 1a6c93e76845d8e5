"""What a submission's reply, or its process's end, means for the student: one CallResult.

Every string here that comes from the submission (an exception's type and message, a file or
function name, what it returned) is cut to one short line; the report sanitises it again for
each output format.
"""

from __future__ import annotations

import signal
from typing import Callable

from ..contracts import one_line
from .limits import Limits, mib, secs
from .proctable import signal_name
from .protocol import CallResult

__all__ = ["reply_result", "death_result", "article", "BOOTSTRAP_BROKEN", "CPU_OVER"]

BOOTSTRAP_BROKEN = 70  # the child's exit status when its bootstrap failed (see _child.py)
CPU_OVER = 71  # the child's exit status when a call of a batch ran over its CPU time (see _child.py)



def article(word: str) -> str:
    return ("an " if word[:1].lower() in "aeiou" else "a ") + word


def reply_result(reply: dict, label: str, tail: str, missing_name: str, is_import: bool,
                 class_name: str | None, filename: str, limits: Limits) -> tuple[CallResult, bool]:
    """The CallResult a reply stands for, and whether the child must be stopped after it."""
    status = reply.get("status")
    if status == "ok":
        return CallResult(True, reply.get("value"), None, "ok", None, tail, label), False
    line = reply.get("line") if isinstance(reply.get("line"), int) else None
    func = one_line(reply["function"], 80) if isinstance(reply.get("function"), str) else None
    fname = one_line(reply.get("file") or filename, 80)
    where = f" ({fname}, line {line})" if line is not None else ""
    if status == "exit":
        code = reply.get("code")
        shown = "" if code is None else one_line(repr(code) if isinstance(code, str) else code, 60)
        r = CallResult(False, None, f"{label} called sys.exit({shown}){where}; a submission must "
                       "return a value, not exit", "crashed", line, tail, label, func)
        return r, True
    if status != "error":
        r = CallResult(False, None, f"{label}: the submission sent an unexpected reply", "bad_output",
                       None, tail, label)
        return r, True
    kind = reply.get("kind")
    if kind == "cpu_over":
        return CallResult(False, None, f"{label} did not return within {secs(limits.call_wall_s)} of CPU time",
                          "timeout", None, tail, label), True
    if kind == "missing":
        what = reply.get("what")
        if what == "method" and class_name is not None:
            msg = f"{label} is missing: the {class_name} object has no method {missing_name}"
        elif what == "handle" and class_name is not None:
            msg = f"cannot call {label}: the {class_name} object no longer exists"
        elif what == "not_callable":
            t = one_line(reply.get("type", "value"), 60)
            if class_name is not None:
                msg = f"{label} is not a method (it is {article(t)})"
            else:
                msg = f"{missing_name} in {filename} is {article(t)}, not a function or class"
        else:
            msg = f"{missing_name} is missing from {filename}"
        return CallResult(False, None, msg, "missing", None, tail, label), False
    if kind == "exception":
        etype = one_line(reply.get("type", "Exception"), 80)
        emsg = one_line(reply.get("message", ""), 300)
        text = f"{etype}: {emsg}" if emsg else etype
        if is_import and etype in ("SyntaxError", "IndentationError", "TabError"):
            if where and text.endswith(where.strip()):  # str(SyntaxError) names the place already
                where = ""
            msg = f"{filename} could not be compiled: {text}{where}"
        else:
            msg = f"{label} raised {text}{where}"
        return CallResult(False, None, msg, "exception", line, tail, label, func), False
    if kind == "memory":
        r = CallResult(False, None, f"{label} ran out of memory (the limit is "
                       f"{mib(limits.memory_bytes)}){where}", "memory", line, tail, label,
                       func)
        return r, True
    if kind == "bad_output":
        desc = one_line(reply.get("returned", "a value"), 120)
        why = reply.get("why")
        if why == "size":
            extra = f"; the grader accepts at most {limits.max_items} values"
        elif why == "bytes":
            extra = f"; a reply may be at most {mib(limits.message_bytes)}"
        elif why == "depth":
            extra = "; return flat lists or dicts"
        elif why == "protocol":
            r = CallResult(False, None, f"{label}: the submission's process misbehaved", "bad_output",
                           None, tail, label)
            return r, True
        else:
            extra = ("; the grader accepts numbers, strings, None, lists, tuples, dicts and "
                     "numpy arrays")
        return CallResult(False, None, f"{label} returned {desc}{extra}", "bad_output", None,
                          tail, label), False
    r = CallResult(False, None, f"{label}: the submission sent an unexpected reply", "bad_output",
                   None, tail, label)
    return r, True


def death_result(rc: int | None, signal_of: Callable[[int], int | None], label: str, tail: str,
                 is_import: bool, limits: Limits) -> CallResult:
    """What to tell the student when their process ended (``rc``: its exit status, or None)."""
    during = f"while {label}" if is_import else f"during {label}"
    if rc is None:
        return CallResult(False, None, f"the submission's process closed its connection to the grader "
                          f"{during}", "crashed", None, tail, label)
    sig = signal_of(rc)
    if sig == signal.SIGXCPU:
        return CallResult(False, None, f"the submission used up its CPU-time limit of "
                          f"{secs(limits.cpu_s)} {during}", "timeout", None, tail, label)
    if sig is not None:
        extra = " (a segmentation fault)" if sig == signal.SIGSEGV else ""
        if sig == signal.SIGXFSZ:
            extra = f" (it wrote a file larger than {mib(limits.file_bytes)})"
        desc = f"killed by {signal_name(sig)}{extra}"
    elif rc == CPU_OVER:
        if is_import:
            text = (f"{label[len('importing '):]} did not finish importing within {secs(limits.import_timeout_s)} "
                    "of CPU time")
        else:
            text = f"{label} did not return within {secs(limits.call_wall_s)} of CPU time"
        return CallResult(False, None, text, "timeout", None, tail, label)
    elif rc == BOOTSTRAP_BROKEN:
        desc = (f"exit status {rc}: the grader's bootstrap in the submission's process failed, "
                "most likely because the submission changed the Python runtime it shares")
    else:
        desc = f"exit status {rc}: it called sys.exit or os._exit"
    return CallResult(False, None, f"the submission's process ended {during} ({desc})", "crashed",
                      None, tail, label)
