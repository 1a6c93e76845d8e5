"""The life of one submission's child process: stage, spawn, start-up, import, stop.

:class:`ChildProcess` is the half of :class:`~.isolation.IsolatedSubmission` that owns the
process — its staging folder, its launcher (the boundary), its pipes and its CPU account; the
other half turns requests into calls and replies into results. A bubblewrap that passed its
probe but cannot start the real child makes ``auto`` fall back to the next boundary.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

from .boundary import SandboxError, choose_launcher
from .launcher import Launcher, child_env
from .limits import WAIT_FACTOR, Limits, secs
from .proctable import descendants, proc_table
from .protocol import CallResult
from .replies import one_line
from .runtime import Runtime
from .staging import Stage
from .wire import Channel, ChildDied, Output, OutputLimit, ProtocolBroken, encode

__all__ = ["ChildProcess"]

_PACKAGE_NAME = __name__.split(".")[0]


class ChildProcess:
    """Owns one submission's child process (the attributes are set by IsolatedSubmission)."""

    limits: Limits
    _launcher: Launcher
    _rt: Runtime
    _stage: Stage | None
    _proc: subprocess.Popen[bytes] | None
    _chan: Channel | None
    _output: Output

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
        r = self._request(self._import_request(), label=label, timeout=WAIT_FACTOR * self.limits.import_timeout_s,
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
        r = self._request(self._import_request(), label=f"importing {self._main}",
                          timeout=WAIT_FACTOR * self.limits.import_timeout_s, missing_name="", count=False, is_import=True)
        if not r.ok and self._proc is not None:
            self._stop(r)
        return r

    # ------------------------------------------------------------------ stopping

    def _import_request(self) -> dict:
        """The import, held to ``limits.import_timeout_s`` of CPU time (a busy machine cannot fail
        it); one that waits instead is stopped after WAIT_FACTOR times that in wall time."""
        return {"op": "import", "cpu_limit": self.limits.import_timeout_s}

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
