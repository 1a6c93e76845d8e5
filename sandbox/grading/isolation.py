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
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Literal, Sequence

from .bwrap import BubblewrapLauncher, bwrap_status
from .fallback import FallbackLauncher
from .launcher import Launcher, LaunchError, child_env
from .limits import Limits, Stats, mib, secs
from .proctable import descendants, proc_table
from .protocol import CALL_KINDS, CallResult
from .replies import death_result, one_line, reply_result
from .runtime import RuntimeError_, runtime, under
from .staging import Stage, find_main
from .values import check_numbers, check_wheel_command
from .wire import Channel, ChildDied, OutputLimit, Output, ProtocolBroken, encode

__all__ = [
    "KINDS", "CallResult", "IsolatedSubmission", "Limits", "ObjectHandle", "SandboxError", "Stats",
    "boundary_for", "bwrap_status", "check_numbers", "check_wheel_command",
]

KINDS = CALL_KINDS
"""Every value :attr:`CallResult.kind` can take."""

Isolation = Literal["auto", "bwrap", "landlock", "rlimits"]
ISOLATIONS = ("auto", "bwrap", "landlock", "rlimits")

_PACKAGE_DIR = Path(__file__).resolve().parent.parent  # the grader's own package
_PACKAGE_NAME = __name__.split(".")[0]


class SandboxError(RuntimeError):
    """The sandbox itself could not be set up (never caused by the submission)."""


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


def choose_launcher(isolation: str, rt: Any, limits: Limits, hidden: list[str], *, trusted: bool,
                    python: Any = None, uid: int | None = None, seccomp: bool = True,
                    after: str = "") -> Launcher:
    """The strongest boundary ``isolation`` allows here; SandboxError when none may be used."""
    reasons = [after] if after else []
    if isolation in ("auto", "bwrap") and not after:
        try:
            return BubblewrapLauncher(rt, limits, hidden, python, uid)
        except LaunchError as e:
            if isolation == "bwrap":
                raise SandboxError(f"isolation='bwrap' was asked for but {e}") from None
            reasons.append(str(e))
    if isolation in ("auto", "landlock"):
        try:
            return FallbackLauncher(rt, limits, hidden, landlock=True, uid=uid,
                                    seccomp=seccomp).because("; ".join(reasons))
        except LaunchError as e:
            if isolation == "landlock":
                raise SandboxError(f"isolation='landlock' was asked for but {e}") from None
            reasons.append(str(e))
    if not trusted:
        why = "; ".join(reasons) if reasons else "isolation='rlimits' has no kernel boundary"
        raise SandboxError(f"refusing to run untrusted code without a kernel boundary ({why}); "
                           "only for code you trust: --trusted-code")
    try:
        return FallbackLauncher(rt, limits, hidden, landlock=False, uid=uid, seccomp=seccomp).because(
            "; ".join(reasons) if reasons else "asked for")
    except LaunchError as e:
        raise SandboxError(str(e)) from None


def boundary_for(isolation: str = "auto", *, trusted: bool = False,
                 python: str | os.PathLike[str] | None = None) -> str:
    """The boundary a grading with these settings would use here (``"bwrap"``, ``"landlock"`` or
    ``"rlimits"``); SandboxError (one line) when there is none for untrusted code."""
    if isolation not in ISOLATIONS:
        raise SandboxError(f"expected one of {', '.join(ISOLATIONS)}, got {isolation!r}")
    try:
        rt = runtime(python)
    except RuntimeError_ as e:
        raise SandboxError(str(e)) from None
    return choose_launcher(isolation, rt, Limits(), [], trusted=trusted, python=python).name


class IsolatedSubmission:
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
        if not handle.ok:
            r = handle.result
            return CallResult(False, None, f"cannot call {label}: {r.error}", r.kind, r.line, "", label)
        if handle.generation != self._generation and self._proc is not None:
            return CallResult(False, None, f"cannot call {label}: the {handle.class_name} object was "
                              "lost when the submission was restarted", "crashed", None, "", label)
        if (handle.generation, handle.id) in self._dropped:
            return CallResult(False, None, f"cannot call {label}: the {handle.class_name} object no "
                              "longer exists", "missing", None, "", label)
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

    def _request(self, req: dict, *, label: str, timeout: float | None, missing_name: str,
                 count: bool = True, is_import: bool = False,
                 handle: ObjectHandle | None = None) -> CallResult:
        if self._closed:
            return CallResult(False, None, "the submission was already closed", "crashed", None, "", label)
        if not is_import:
            imp = self.start()
            if not imp.ok:
                return CallResult(False, None, f"{self._main} could not be imported: {imp.error}",
                                  imp.kind, None, "", label)
        if self._proc is None:
            assert self._stopped is not None
            if not (self.restart and self._import_result is not None and self._import_result.ok):
                s = self._stopped
                return CallResult(False, None, f"the submission was stopped earlier: {s.error}",
                                  s.kind, None, "", label)
            self._restarts += 1
            self._generation += 1
            self._stopped = None
            r = self._relaunch()
            if not r.ok:
                return replace(r, label=label, error=f"restarting the submission failed: {r.error}")
            if handle is not None:
                return CallResult(False, None, f"cannot call {label}: the {handle.class_name} "
                                  "object was lost when the submission was restarted",
                                  "crashed", None, "", label)
        remaining = self.limits.total_wall_s - self._wall_used
        t = self.limits.call_wall_s if timeout is None else float(timeout)
        if remaining <= 0:
            r = CallResult(False, None, f"{label} was not called: the submission used up its total "
                           f"time budget of {secs(self.limits.total_wall_s)}", "timeout", None, "", label)
            self._stop(r)
            return r
        budget_cut = remaining < t
        t = min(t, remaining)
        if count:
            self._calls += 1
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
        if failure is None and reply is None:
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
        elif failure is not None:
            r = CallResult(False, None, failure, "bad_output", None, tail, label)
        else:
            assert reply is not None
            cpu = reply.get("cpu")
            if isinstance(cpu, (int, float)) and math.isfinite(cpu):
                self._cpu_reported = float(cpu)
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

    # ------------------------------------------------------------------ launching

    def _launch(self) -> CallResult:
        t0 = time.monotonic()
        label = f"importing {self._main}"
        if self._setup_error is not None:
            return CallResult(False, None, self._setup_error, "missing", None, "", label)
        why = self._make_stage()
        if why is not None:
            self._setup_error = why
            return CallResult(False, None, why, "missing", None, "", label)
        self._spawn()
        started = self._startup()
        if isinstance(started, CallResult) and self.mode == "bwrap" and self._isolation_asked == "auto":
            # bubblewrap passed the probe but could not run the real child: fall back rather
            # than fail the grading.
            tail = one_line(self.output_tail.strip()[-200:], 200)
            self._terminate()
            self._launcher = choose_launcher(
                "auto", self._rt, self.limits, self._hidden, trusted=self.trusted, python=self._python,
                uid=self._uid_asked, seccomp=self.seccomp,
                after=f"bubblewrap could not start the submission ({started.error}"
                      + (f": {tail}" if tail else "") + ")")
            self._stage.remove()  # type: ignore[union-attr]
            self._stage = None
            self._make_stage()
            self._output = Output()
            self._spawn()
            started = self._startup()
        if isinstance(started, CallResult):  # an infrastructure failure
            tail = self.output_tail.strip()
            self._terminate()
            raise SandboxError(f"the sandbox did not start ({started.error})"
                               + (f": {one_line(tail[-500:], 500)}" if tail else ""))
        r = self._request({"op": "import"}, label=label, timeout=self.limits.import_timeout_s,
                          missing_name="", count=False, is_import=True)
        self._startup_s = time.monotonic() - t0
        if r.ok:
            names = r.value if isinstance(r.value, dict) else {}
            self._names = {str(k): str(v) for k, v in names.items()}
            return replace(r, value=None)
        # An import that failed is final: there is nothing left to call.
        self._names = {}
        self._stop(r)
        return r

    def _make_stage(self) -> str | None:
        if self._stage is not None:
            return None
        L = self.limits
        try:
            made = Stage.create(self._src_dir, self._main, self._single_file, self._launcher.stage_owner,
                                scratch_bytes=L.scratch_bytes, scratch_files=L.scratch_files,
                                tmpfs=self._launcher.scratch_tmpfs)
        except OSError as e:
            raise SandboxError(f"cannot stage the submission: {e}") from None
        if isinstance(made, str):
            return made
        self._stage = made
        return None

    def _spawn(self) -> None:
        assert self._stage is not None
        L = self.limits
        req_r, req_w = os.pipe()
        rep_r, rep_w = os.pipe()
        out_r, out_w = os.pipe()
        child_side = [req_r, rep_w, out_w]
        child_path, sub_dir, scratch = self._launcher.paths(self._stage)
        flags = ["-P"] if self._rt.version >= (3, 11) else []
        py = [self._rt.executable, *flags, "-s", "-S", "-B", "-u", child_path, str(req_r), str(rep_w), self._tag]

        def popen(argv: list[str], *, pass_fds: list[int], cwd: str, env_extra: dict | None = None,
                  **kw: Any) -> subprocess.Popen[bytes]:
            env = child_env(scratch) | (env_extra or {})
            return subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=out_w, stderr=out_w,
                                    pass_fds=pass_fds, env=env, cwd=cwd, start_new_session=True,
                                    close_fds=True, **kw)

        try:
            self._proc = self._launcher.spawn(self._stage, py, [req_r, rep_w], out_w, popen)
        except OSError as e:
            for fd in (req_w, rep_r, out_r):
                os.close(fd)
            raise SandboxError(f"cannot start the submission's process: {e}") from e
        finally:
            for fd in child_side:
                os.close(fd)
        self._chan = Channel(self._proc, req_w, rep_r, out_r, L.message_bytes, L.output_bytes, self._output)
        self._cpu_live = self._cpu_reported = 0.0
        rlimits = {
            "RLIMIT_CPU": [int(math.ceil(L.cpu_s)), int(math.ceil(L.cpu_s)) + 1],
            "RLIMIT_AS": [L.memory_bytes, L.memory_bytes],
            "RLIMIT_NOFILE": [L.open_files, L.open_files],
            "RLIMIT_FSIZE": [L.file_bytes, L.file_bytes],
            "RLIMIT_CORE": [0, 0],
        }
        if self.mode == "bwrap" or self._launcher.uid is not None:
            rlimits["RLIMIT_NPROC"] = [L.processes, L.processes]
        launch = self._launcher.config(self._stage)
        sys_path = launch.pop("sys_path", list(self._rt.site_packages))
        self._config = {
            "v": 2, "rlimits": rlimits, "no_new_privs": True, "seccomp": self.seccomp,
            "sys_path": sys_path, "submission_dir": sub_dir,
            "module_file": os.path.join(sub_dir, self._main), "module_name": self._module_name(),
            "cwd": scratch, "seed": self.seed, "max_message": L.message_bytes, "max_items": L.max_items,
            "blocked_modules": [_PACKAGE_NAME],
            "audit": {"enabled": self.audit_hook, "read": [sub_dir, *sys_path], "read_files": [child_path],
                      "write": [scratch], "deny": self._hidden},
            **launch,
        }

    def _module_name(self) -> str:
        stem = Path(self._main).stem
        if not stem.isidentifier() or stem in sys.stdlib_module_names or stem in (
                _PACKAGE_NAME, "numpy", "json", "random", "math") or stem.startswith("_"):
            return "submission_" + "".join(c if c.isalnum() else "_" for c in stem)
        return stem

    def _startup(self) -> dict | CallResult:
        self._seq += 1
        assert self._chan is not None
        try:
            reply = self._chan.roundtrip(encode(self._config), None,
                                         time.monotonic() + self.limits.startup_wall_s)
        except ChildDied as d:
            return CallResult(False, None, str(d), "crashed")
        except (ProtocolBroken, OutputLimit) as p:
            return CallResult(False, None, str(p) or "printed too much", "bad_output")
        if reply is None:
            return CallResult(False, None, f"no answer within {secs(self.limits.startup_wall_s)}", "timeout")
        if reply.get("status") != "started":
            return CallResult(False, None, f"unexpected first message {str(reply)[:100]}", "bad_output")
        self._child_uid = reply.get("uid") if isinstance(reply.get("uid"), int) else None
        notes = reply.get("notes")
        self._child_notes = [str(n) for n in notes][:5] if isinstance(notes, list) else []
        uid = self._launcher.uid
        if uid is not None and self._child_uid != uid:
            return CallResult(False, None, f"the child did not switch to uid {uid}", "crashed")
        if self._launcher.name == "landlock" and any("Landlock" in n for n in self._child_notes):
            return CallResult(False, None, self._child_notes[0], "crashed")
        self._launcher.after_start()
        return reply

    def _relaunch(self) -> CallResult:
        self._spawn()
        started = self._startup()
        if isinstance(started, CallResult):
            self._terminate()
            raise SandboxError(f"the sandbox did not restart ({started.error})")
        r = self._request({"op": "import"}, label=f"importing {self._main}",
                          timeout=self.limits.import_timeout_s, missing_name="", count=False, is_import=True)
        if not r.ok and self._proc is not None:
            self._stop(r)
        return r

    # ------------------------------------------------------------------ stopping

    def _stop(self, reason: CallResult) -> None:
        """Kill the child after a timeout, crash or violation; remember why."""
        if self._stopped is None:
            self._stopped = reason
        self._terminate()

    def _sample_cpu(self) -> None:
        proc = self._proc
        if proc is None or proc.poll() is not None:
            return
        table = proc_table()
        pids = descendants(table, proc.pid) | {proc.pid}
        self._cpu_live = max(sum(table[p][3] for p in pids if p in table), self._cpu_reported)

    def _terminate(self) -> None:
        proc = self._proc
        if proc is None:
            return
        try:
            self._sample_cpu()
        except Exception:
            pass
        self._cpu_done += self._cpu_live
        self._cpu_live = 0.0
        try:
            self._launcher.kill(proc, self._tag.encode())
        finally:
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:  # pragma: no cover - should not happen
                try:
                    proc.kill()
                    proc.wait(timeout=10)
                except (OSError, subprocess.TimeoutExpired):
                    pass
            if self._chan is not None:
                self._chan.close()
            self._chan = None
            self._proc = None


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
