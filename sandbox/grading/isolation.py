"""Run an untrusted student submission in a separate, confined process.

A submission is untrusted code written under deadline pressure: it may loop forever, crash,
print megabytes or try to raise its own score (or lower a classmate's). The grader therefore
never imports it. :class:`IsolatedSubmission` starts a child process (``_child.py``, stdlib
only) that imports the student's module and answers requests over two dedicated pipes
(:mod:`.wire`). The child never holds the simulator: it receives observations (plain JSON data)
and returns commands, which the grader checks before use (:func:`check_wheel_command`,
:meth:`CallResult.checked`).

Untrusted code runs only inside a kernel-enforced boundary (a *launcher*, :mod:`.launcher`),
the strongest available being used by ``isolation="auto"``:

``"bwrap"``      bubblewrap namespaces (:mod:`.bwrap`);
``"landlock"``   where namespaces are not available: Landlock + seccomp + a dedicated uid +
                 a private scratch tmpfs (:mod:`.fallback`);
``"rlimits"``    no kernel boundary on files: only with ``trusted=True`` (the instructor says
                 the code is trusted). With neither bubblewrap nor Landlock, ``auto`` refuses
                 (:class:`SandboxError`) unless ``trusted=True``.

In every set-up the child also applies rlimits (:class:`Limits`), loads a seccomp filter
(libseccomp: no new processes, exec, sockets, ptrace, or signals and ``prlimit`` to other
processes) and installs an audit hook — a tripwire that gives clear messages, not a boundary.
``audit_hook=False, seccomp=False`` leave only the rest, which the tests use to check each layer
on its own. After a timeout, a crash or any violation the child is killed and later calls fail
fast (or the child is restarted if ``restart=True``).
"""

from __future__ import annotations

import math
import os
import secrets
import subprocess
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Literal, Sequence

from .boundary import ISOLATIONS, SandboxError, boundary_for, choose_launcher
from .bwrap import bwrap_status
from .child_process import ChildProcess
from .limits import WAIT_FACTOR, Limits, Stats, mib, secs
from .protocol import CALL_KINDS, CallResult
from .replies import death_result, reply_result
from .runtime import RuntimeError_, runtime, under
from .staging import Stage, find_main
from .values import check_numbers, check_wheel_command
from .wire import Channel, ChildDied, Output, OutputLimit, ProtocolBroken, encode

__all__ = [
    "KINDS", "CallResult", "IsolatedSubmission", "Limits", "ObjectHandle", "SandboxError", "Stats",
    "boundary_for", "bwrap_status", "check_numbers", "check_wheel_command",
]

KINDS = CALL_KINDS
"""Every value :attr:`CallResult.kind` can take."""

Isolation = Literal["auto", "bwrap", "landlock", "rlimits"]

_PACKAGE_DIR = Path(__file__).resolve().parent.parent  # the grader's own package


@dataclass(frozen=True)
class ObjectHandle:
    """An object created inside the submission's process by :meth:`IsolatedSubmission.create`."""

    id: int | None
    class_name: str
    label: str
    result: CallResult
    """The result of the constructor call; ``value`` is the handle id when it worked."""
    generation: int

    @property
    def ok(self) -> bool:
        return self.result.ok


class IsolatedSubmission(ChildProcess):
    """A student's submission running in its own confined process.

    ``path`` is the submission: a ``.py`` file, or a folder with one main ``.py`` file
    (``solution.py`` if present, else its only ``.py`` file, or the one named by ``main``).
    Use it as a context manager::

        with IsolatedSubmission(folder, Limits(call_wall_s=1.0)) as sub:
            r = sub.call("forward_kinematics", 0.1, 0.2, 2.0, 3.0)
            ctl = sub.create("Controller", {"wheel_radius": 0.05})
            step = sub.call_method(ctl, "step", observation).checked(check_wheel_command)

    No method raises because of what the submission does; every failure is a
    :class:`CallResult` with ``ok=False``, a ``kind`` and a one-line ``error``.
    :class:`SandboxError` is raised only when the sandbox cannot be set up (or no boundary
    is available for untrusted code). Not thread-safe: use one instance from one thread.

    ``forbidden``: folders that must never be readable (reference solutions, hidden courses);
    a submission folder containing one is refused. ``restart=True``: after the child was
    stopped, the next call starts a fresh one (re-import) instead of failing fast.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        limits: Limits | None = None,
        isolation: Isolation = "auto",
        *,
        trusted: bool = False,
        restart: bool = False,
        forbidden: Sequence[str | os.PathLike[str]] = (),
        audit_hook: bool = True,
        seccomp: bool = True,
        python: str | os.PathLike[str] | None = None,
        seed: int = 0,
        main: str | None = None,
        sandbox_uid: int | None = None,
    ) -> None:
        if isolation not in ISOLATIONS:
            raise ValueError(f"isolation must be one of {', '.join(map(repr, ISOLATIONS))}, not {isolation!r}")
        self.limits = limits if limits is not None else Limits()
        self.restart = bool(restart)
        self.audit_hook = bool(audit_hook)
        self.seccomp = bool(seccomp)
        self.seed = int(seed)
        self.trusted = bool(trusted)
        self._forbidden = [os.path.realpath(os.fspath(p)) for p in forbidden]
        try:
            self._rt = runtime(python)
        except RuntimeError_ as e:
            raise SandboxError(str(e)) from None
        src = Path(os.fspath(path))
        if not src.exists():
            raise FileNotFoundError(f"submission not found: {src}")
        self._single_file = src.is_file()
        self._src_dir, self._main, self._setup_error = find_main(src, main)
        for fb in self._forbidden if not self._single_file else ():
            if under(fb, str(self._src_dir.resolve())):
                raise SandboxError(f"the submission folder {self._src_dir} contains the forbidden path {fb}")
        self._isolation_asked = isolation
        self._python = python
        self._uid_asked = sandbox_uid
        self._hidden = [str(_PACKAGE_DIR)] + self._forbidden
        self._launcher = choose_launcher(isolation, self._rt, self.limits, self._hidden, trusted=self.trusted,
                                         python=python, uid=sandbox_uid, seccomp=self.seccomp)

        self._tag = "sbx-" + secrets.token_hex(8)
        self._stage: Stage | None = None
        self._proc: subprocess.Popen[bytes] | None = None
        self._chan: Channel | None = None
        self._output = Output()
        self._seq = 0
        self._generation = 0
        self._started = self._closed = False
        self._stopped: CallResult | None = None
        self._import_result: CallResult | None = None
        self._names: dict[str, str] = {}
        self._dropped: set[tuple[int, int]] = set()
        self._wall_used = 0.0
        self._calls = self._restarts = 0
        self._cpu_done = self._cpu_live = self._cpu_reported = 0.0
        self._startup_s = 0.0
        self._child_uid: int | None = None
        self._child_notes: list[str] = []

    # ------------------------------------------------------------------ facts

    @property
    def mode(self) -> str:
        """The boundary in use: ``"bwrap"``, ``"landlock"`` or ``"rlimits"``."""
        return self._launcher.name

    @property
    def sandbox_uid(self) -> int | None:
        """The unprivileged uid the child runs as (None: the grader's own)."""
        return self._launcher.uid

    @property
    def module_file(self) -> str:
        return self._main

    @property
    def filename(self) -> str:
        """The name of the submission's main file, for messages (e.g. ``"solution.py"``)."""
        return self._main

    @property
    def import_result(self) -> CallResult:
        """The result of importing the submission (starts it if needed)."""
        self.start()
        assert self._import_result is not None
        return self._import_result

    @property
    def names(self) -> dict[str, str]:
        """Public names the module defines: name -> "function" | "class" | "module" | "other"."""
        self.start()
        return dict(self._names)

    def has(self, name: str) -> bool:
        """Whether the submission's module defines a function or class called ``name``."""
        self.start()
        return self._names.get(name) in ("function", "class")

    @property
    def load_error(self) -> str | None:
        """One line saying why the submission could not be imported, or None."""
        r = self.start()
        return None if r.ok else r.error

    @property
    def isolation_used(self) -> str:
        """How the submission was confined, for the grading report (starts with the boundary)."""
        L = self.limits
        rl = (f"rlimits: CPU {secs(L.cpu_s)}, address space {mib(L.memory_bytes)}, "
              f"{L.open_files} open files, "
              + (f"{L.processes} processes, " if self._launcher.uid is not None or self.mode == "bwrap" else "")
              + f"files up to {mib(L.file_bytes)}, no core dumps")
        failed = [n for n in self._child_notes if "seccomp" in n or "Landlock" in n]
        if not self.seccomp:
            filt = "no seccomp filter"
        elif any("seccomp" in n for n in failed):
            filt = next(n for n in failed if "seccomp" in n)
        else:
            filt = ("seccomp filter (libseccomp) denying new processes, exec, sockets, ptrace, and "
                    "signals and prlimit to other processes")
        hook = ("audit hook as a tripwire (file access outside the submission and scratch folders, "
                "network, new processes, ctypes)" if self.audit_hook else "no audit hook")
        common = (f"{secs(L.call_wall_s)} per call, {secs(L.total_wall_s)} in total, "
                  f"output up to {mib(L.output_bytes)}, replies up to {mib(L.message_bytes)}")
        return self._launcher.describe(f"{filt} + {rl} + {hook}; {common}", failed)

    @property
    def stats(self) -> Stats:
        self._sample_cpu()
        return Stats(calls=self._calls, cpu_s=round(self._cpu_done + self._cpu_live, 4),
                     wall_s=round(self._wall_used, 6), restarts=self._restarts,
                     output_bytes=self._output.total, startup_s=round(self._startup_s, 6))

    @property
    def output_tail(self) -> str:
        """The last ~4 KB the submission printed (all calls)."""
        return self._output.text()

    @property
    def process_tag(self) -> str:
        """A marker on the child's command line, to find its processes from outside."""
        return self._tag

    @property
    def staging_folder(self) -> Path | None:
        """The submission's private staging folder while it exists."""
        return self._stage.path if self._stage is not None else None

    @property
    def alive(self) -> bool:
        return self._proc is not None

    def __repr__(self) -> str:
        state = "closed" if self._closed else ("running" if self._proc else "stopped")
        return f"<IsolatedSubmission {self._main} {self.mode} {state}>"

    # ------------------------------------------------------------------ life cycle

    def __enter__(self) -> "IsolatedSubmission":
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:
            pass

    def start(self) -> CallResult:
        """Start the child and import the submission (done on first use otherwise)."""
        if self._closed:
            raise SandboxError("this IsolatedSubmission was closed")
        if not self._started:
            self._started = True
            try:
                self._import_result = self._launch()
            except BaseException:
                self.close()
                raise
        assert self._import_result is not None
        return self._import_result

    def close(self) -> None:
        """Stop the child (and everything it started) and remove its files."""
        if self._closed:
            return
        self._closed = True
        self._terminate()
        if self._stage is not None:
            self._stage.remove()
            self._stage = None

    # ------------------------------------------------------------------ requests

    def call(self, function_name: str, *args: Any, timeout: float | None = None) -> CallResult:
        """Call a module-level function of the submission with JSON-serialisable arguments."""
        return self._request({"op": "call", "name": str(function_name), "args": _plain_args(args)},
                             label=str(function_name), timeout=timeout, missing_name=function_name)

    def create(self, class_name: str, *args: Any, timeout: float | None = None,
               label: str | None = None) -> ObjectHandle:
        """Instantiate ``class_name(*args)`` inside the submission; returns a handle.

        A failed constructor gives a handle with ``ok == False`` whose ``result`` says why;
        calling a method on it fails with that reason.
        """
        label = label or str(class_name)
        r = self._request({"op": "create", "name": str(class_name), "args": _plain_args(args)},
                          label=f"{class_name}()", timeout=timeout, missing_name=class_name)
        hid = r.value if r.ok and isinstance(r.value, int) and not isinstance(r.value, bool) else None
        if r.ok and hid is None:
            r = replace(r, ok=False, kind="bad_output", value=None,
                        error=f"{class_name}() did not give an object handle")
        return ObjectHandle(id=hid, class_name=str(class_name), label=label, result=r,
                            generation=self._generation)

    def call_method(self, handle: ObjectHandle, method_name: str, *args: Any,
                    timeout: float | None = None) -> CallResult:
        """Call ``method_name(*args)`` on an object made by :meth:`create`."""
        label = f"{handle.label}.{method_name}"
        refused = self._refused_method(handle, label)
        if refused is not None:
            return refused
        return self._request({"op": "method", "handle": handle.id, "name": str(method_name),
                              "args": _plain_args(args)}, label=label, timeout=timeout,
                             missing_name=method_name, handle=handle)

    def drop(self, handle: ObjectHandle) -> None:
        """Forget an object made by :meth:`create`.

        Nothing runs in the submission: its object stays alive until the process ends (which
        runs no finalizer), so a ``__del__`` of the student's can never block the grader.
        """
        if handle.ok and handle.id is not None:
            self._dropped.add((handle.generation, handle.id))

    def relaunch(self) -> CallResult:
        """Start a fresh process (and import the submission again) after it was stopped; the
        objects made before are gone. The import's result; not ok when there is nothing to restart."""
        if self._closed or self._proc is not None or self._import_result is None or not self._import_result.ok:
            return CallResult(False, None, "the submission cannot be restarted", "crashed", None, "", "restart")
        self._restarts += 1
        self._generation += 1
        self._stopped = None
        return self._relaunch()

    def call_methods(self, calls: Sequence[tuple[ObjectHandle, str, Sequence[Any]]]) -> list[CallResult]:
        """Several method calls in one round trip: ``calls`` are (handle, method name, args).

        What closed-loop runs in lockstep use: one exchange per control tick for every run. Each
        call is held to ``limits.call_wall_s`` of *CPU time* (so a busy machine cannot fail it);
        one that waits instead is stopped when the whole request has taken WAIT_FACTOR times its
        calls' limits. A call that stops the submission (over its limit, a crash, an exit) stops
        it for the calls after it too, which are answered with why.
        """
        results: list[CallResult | None] = [None] * len(calls)
        wire_calls, index = [], []
        for k, (handle, name, args) in enumerate(calls):
            label = f"{handle.label}.{name}"
            early = self._refused_method(handle, label)
            if early is not None:
                results[k] = early
                continue
            wire_calls.append([handle.id, str(name), list(args)])  # plain data: encode() writes it as it is
            index.append(k)
        if wire_calls:
            handle, name, _ = calls[index[0]]
            label = f"{handle.label}.{name}"
            limit = self.limits.call_wall_s
            req = {"op": "methods", "calls": wire_calls, "cpu_limit": limit}
            reply, failed, tail = self._exchange(req, label=label, timeout=WAIT_FACTOR * limit * len(wire_calls),
                                                 missing_name=name, count_as=len(wire_calls))
            replies = reply.get("replies") if reply is not None else None
            if failed is None and not (isinstance(replies, list) and len(replies) <= len(wire_calls)):
                failed = CallResult(False, None, f"{label}: the submission sent an unexpected reply", "bad_output",
                                    None, tail, label)
                self._stop(failed)
            for j, k in enumerate(index):
                handle, name, _ = calls[k]
                label = f"{handle.label}.{name}"
                if failed is not None:
                    results[k] = replace(failed, label=label) if j == 0 else self._after_stop(label, failed)
                    continue
                if j >= len(replies):  # fewer answers than calls, and none of them stopped it
                    failed = results[k] = CallResult(False, None, f"{label}: the submission sent an unexpected reply",
                                                     "bad_output", None, tail, label)
                    self._stop(failed)
                    continue
                sub = replies[j] if isinstance(replies[j], dict) else {}
                r, stop = reply_result(sub, label, tail if j == 0 else "", name, False, handle.class_name, self._main,
                                       self.limits)
                results[k] = r
                if stop:
                    failed = r
                    self._stop(r)
            full = self._scratch_overfull() if failed is None else None
            if full is not None:
                self._stop(CallResult(False, None, f"{label}: {full}; the submission was stopped", "output_limit",
                                      None, tail, label))
        return [r for r in results if r is not None]

    def _refused_method(self, handle: ObjectHandle, label: str) -> CallResult | None:
        """Why ``handle`` cannot be called any more (None: it can)."""
        if not handle.ok:
            r = handle.result
            return CallResult(False, None, f"cannot call {label}: {r.error}", r.kind, r.line, "", label)
        if handle.generation != self._generation and self._proc is not None:
            return CallResult(False, None, f"cannot call {label}: the {handle.class_name} object was "
                              "lost when the submission was restarted", "crashed", None, "", label)
        if (handle.generation, handle.id) in self._dropped:
            return CallResult(False, None, f"cannot call {label}: the {handle.class_name} object no "
                              "longer exists", "missing", None, "", label)
        return None

    @staticmethod
    def _after_stop(label: str, cause: CallResult) -> CallResult:
        return CallResult(False, None, f"{label} was not called: the submission was stopped ({cause.error})",
                          cause.kind, None, "", label)

    def _request(self, req: dict, *, label: str, timeout: float | None, missing_name: str,
                 count: bool = True, is_import: bool = False,
                 handle: ObjectHandle | None = None) -> CallResult:
        reply, failed, tail = self._exchange(req, label=label, timeout=timeout, missing_name=missing_name,
                                             count_as=1 if count else 0, is_import=is_import, handle=handle)
        if failed is not None:
            return failed
        assert reply is not None
        r, stop = reply_result(reply, label, tail, missing_name, is_import,
                               handle.class_name if handle is not None else None, self._main, self.limits)
        if not stop:
            full = self._scratch_overfull()
            if full is None:
                return r
            r = CallResult(False, None, f"{label}: {full}; the submission was stopped",
                           "output_limit", None, tail, label)
        self._stop(r)
        return r

    def _exchange(self, req: dict, *, label: str, timeout: float | None, missing_name: str, count_as: int = 1,
                  is_import: bool = False, handle: ObjectHandle | None = None
                  ) -> tuple[dict | None, CallResult | None, str]:
        """Send ``req`` and wait for its reply: (reply, None, output) or (None, why it failed, output).
        A failure once the request was sent (and a spent time budget) stops the child."""
        if self._closed:
            return None, CallResult(False, None, "the submission was already closed", "crashed", None, "", label), ""
        if not is_import:
            imp = self.start()
            if not imp.ok:
                return None, CallResult(False, None, f"{self._main} could not be imported: {imp.error}",
                                        imp.kind, None, "", label), ""
        if self._proc is None:
            assert self._stopped is not None
            if not (self.restart and self._import_result is not None and self._import_result.ok):
                s = self._stopped
                return None, CallResult(False, None, f"the submission was stopped earlier: {s.error}",
                                        s.kind, None, "", label), ""
            r = self.relaunch()
            if not r.ok:
                return None, replace(r, label=label, error=f"restarting the submission failed: {r.error}"), ""
            if handle is not None:
                return None, CallResult(False, None, f"cannot call {label}: the {handle.class_name} "
                                        "object was lost when the submission was restarted",
                                        "crashed", None, "", label), ""
        remaining = self.limits.total_wall_s - self._wall_used
        t = self.limits.call_wall_s if timeout is None else float(timeout)
        if remaining <= 0:
            r = CallResult(False, None, f"{label} was not called: the submission used up its total "
                           f"time budget of {secs(self.limits.total_wall_s)}", "timeout", None, "", label)
            self._stop(r)
            return None, r, ""
        budget_cut = remaining < t
        t = min(t, remaining)
        self._calls += count_as
        self._seq += 1
        req["id"] = self._seq
        try:
            data = encode(req)
        except (TypeError, ValueError) as e:
            raise TypeError(f"arguments for {label} are not JSON-serialisable: {e}") from None
        out_start = self._output.total
        t0 = time.monotonic()
        assert self._chan is not None
        try:
            reply, failure = self._chan.roundtrip(data, self._seq, t0 + t), None
        except ChildDied:
            reply, failure = None, "death"
        except ProtocolBroken as p:
            reply, failure = None, f"{label}: {p}"
        except OutputLimit:
            reply, failure = None, "output"
        finally:
            self._wall_used += time.monotonic() - t0
        tail = self._output.since(out_start)
        if failure is None and reply is not None:
            cpu = reply.get("cpu")
            if isinstance(cpu, (int, float)) and math.isfinite(cpu):
                self._cpu_reported = float(cpu)
            return reply, None, tail
        if failure is None:
            if budget_cut:
                msg = (f"{label} did not return: the submission used up its total time budget of "
                       f"{secs(self.limits.total_wall_s)}")
            elif is_import:
                msg = f"{label[len('importing '):]} did not finish importing within {secs(t)}"
            else:
                msg = f"{label} did not return within {secs(t)}"
            r = CallResult(False, None, msg, "timeout", None, tail, label)
        elif failure == "output":
            r = CallResult(False, None, f"{label} printed more than {mib(self.limits.output_bytes)} "
                           "of output; the submission was stopped", "output_limit", None, tail, label)
        elif failure == "death":
            rc = self._proc.poll() if self._proc is not None else None
            r = death_result(rc, self._launcher.exit_signal, label, tail, is_import, self.limits)
        else:
            r = CallResult(False, None, failure, "bad_output", None, tail, label)
        self._stop(r)
        return None, r, tail

    def _scratch_overfull(self) -> str | None:
        """Where no tmpfs limits the scratch folder, its files are counted after each call."""
        if self._stage is None or self._stage.tmpfs or self.mode == "bwrap":
            return None
        files, size = self._stage.scratch_usage()
        L = self.limits
        if files > L.scratch_files or size > L.scratch_bytes:
            return (f"the submission filled its scratch folder (more than {L.scratch_files} files or "
                    f"{mib(L.scratch_bytes)})")
        return None


def _plain_args(args: Sequence[Any]) -> list[Any]:
    """Arguments as JSON data: tuples become lists, numpy values numbers/lists."""

    def conv(v: Any) -> Any:
        if v is None or isinstance(v, (bool, int, float, str)):
            return v
        if isinstance(v, (list, tuple)):
            return [conv(x) for x in v]
        if isinstance(v, dict):
            return {str(k): conv(x) for k, x in v.items()}
        if hasattr(v, "tolist") and getattr(type(v), "__module__", "").startswith("numpy"):
            return conv(v.tolist())
        raise TypeError(f"cannot send {type(v).__name__} to a submission; use numbers, lists and dicts")

    return [conv(a) for a in args]
