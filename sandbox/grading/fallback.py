"""The boundary where namespaces are not available: Landlock, seccomp, a dedicated uid.

The child runs the *staged* runtime (:func:`.runtime.stage_runtime`: the interpreter, its
stdlib and numpy, nothing of the grader) in a new session, as a dedicated unprivileged uid when
the grader is root (a grader that is not root cannot change uid: Landlock and seccomp then hold
alone), in a staging folder of mode 0700 that only that uid may enter, with a private scratch
tmpfs where one can be mounted (otherwise ``RLIMIT_FSIZE`` and a file count checked after each
call). Before any student code runs, the bootstrap restricts itself with Landlock (read: the
staged runtime, the submission, ``/usr/lib``; write: its scratch folder; no TCP, no abstract
unix sockets, no signals outside itself) and loads the seccomp filter (libseccomp).

``landlock=False`` is the ``"rlimits"`` set-up: the same, without Landlock, so the files are
guarded only by the uid and the audit hook — not a boundary; the grader uses it only when the
instructor says the code is trusted.
"""

from __future__ import annotations

import os
import subprocess
from typing import Any

from .launcher import Launcher, LaunchError, boundaries_off, landlock_abi, libseccomp_loadable, next_sandbox_uid
from .limits import Limits, mib
from .proctable import kill_tree
from .runtime import Runtime, RuntimeError_, stage_runtime

__all__ = ["FallbackLauncher"]

# What a submission may read besides the staged runtime and its own files: the system's shared
# libraries (numpy's bundled ones find libc & co. there) and the loader's cache.
_SYSTEM_READ_DIRS = ("/usr/lib", "/usr/lib64", "/usr/lib32", "/lib", "/lib64", "/lib32")
_SYSTEM_READ_FILES = ("/etc/ld.so.cache", "/dev/urandom", "/dev/zero")
_SYSTEM_RW_FILES = ("/dev/null",)


class FallbackLauncher(Launcher):
    scratch_tmpfs = True

    def __init__(self, rt: Runtime, limits: Limits, hidden: list[str], *, landlock: bool,
                 uid: int | None = None, seccomp: bool = True) -> None:
        super().__init__(rt, limits, hidden)
        self.landlock = landlock
        self.name = "landlock" if landlock else "rlimits"
        self.abi: int | None = None
        if landlock:
            self.abi = landlock_abi()
            if self.abi is None:
                raise LaunchError("Landlock switched off (SANDBOX_ISOLATION_OFF)" if "landlock" in boundaries_off()
                                  else "Landlock is not available in this kernel")
            if seccomp and not libseccomp_loadable():
                raise LaunchError("libseccomp (Debian: libseccomp2) is not installed")
        try:
            self.staged = stage_runtime(rt)
        except RuntimeError_ as e:
            raise LaunchError(str(e)) from None
        if self.as_root:
            self.uid = uid if uid is not None else next_sandbox_uid()
        self.scratch_mounted = False

    def paths(self, stage: Any) -> tuple[str, str, str]:
        return str(stage.child_file), str(stage.submission), str(stage.scratch)

    def spawn(self, stage, python_args, child_fds, out_w, popen):
        self.scratch_mounted = stage.tmpfs
        args = [self.staged.executable, *python_args[1:]]
        extra: dict[str, Any] = {}
        if self.uid is not None:
            extra = {"user": self.uid, "group": self.uid, "extra_groups": []}
        return popen(args, pass_fds=child_fds, cwd=str(stage.scratch),
                     env_extra={"LD_LIBRARY_PATH": self.staged.library_path}, **extra)

    def config(self, stage: Any) -> dict[str, Any]:
        rules = None
        if self.landlock:
            rules = {
                "abi": self.abi,
                "read_dirs": [self.staged.root, str(stage.submission),
                              *(d for d in _SYSTEM_READ_DIRS if os.path.isdir(d))],
                "read_files": [str(stage.child_file), *(f for f in _SYSTEM_READ_FILES if os.path.exists(f))],
                "rw_files": [f for f in _SYSTEM_RW_FILES if os.path.exists(f)],
                "write_dirs": [str(stage.scratch)],
            }
        return {"uid": None, "gid": None, "pdeathsig": True, "parent_pid": os.getpid(), "landlock": rules,
                "sys_path": [self.staged.site]}

    def kill(self, proc: subprocess.Popen[bytes], tag: bytes) -> None:
        kill_tree(proc.pid, tag)
        if self.uid is not None and self.as_root:
            # Every process of the dedicated uid, wherever it went (double fork, setsid); only
            # reachable when seccomp was switched off, since the filter refuses new processes.
            try:
                subprocess.run([self.staged.executable, "-S", "-s", "-c",
                                "import os\ntry:\n    os.kill(-1, 9)\nexcept OSError:\n    pass\n"],
                               user=self.uid, group=self.uid, extra_groups=[],
                               env={"LD_LIBRARY_PATH": self.staged.library_path},
                               stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                               stderr=subprocess.DEVNULL, timeout=10, cwd="/")
            except (OSError, subprocess.SubprocessError):
                pass

    def describe(self, hook: str, notes: list[str]) -> str:
        L = self.limits
        if self.scratch_mounted:
            scratch = f"a private scratch tmpfs of {mib(L.scratch_bytes)} and {L.scratch_files} files"
        else:
            scratch = (f"a private scratch folder (files up to {mib(L.file_bytes)} each, "
                       f"{L.scratch_files} files and {mib(L.scratch_bytes)} in all, checked after each call)")
        if self.uid is not None:
            who = "runs as unprivileged uid (a dedicated one) in a staging folder only it may enter"
        else:
            who = (f"runs as the grader's own uid {os.getuid()} (a grader that is not root cannot change "
                   "uid: Landlock and seccomp hold alone)")
        if not self.landlock:
            return (f"rlimits only (trusted code: no kernel boundary on files; {self._why_rlimits}): "
                    f"staged Python runtime with numpy, new session, {who}, {scratch} + {hook}. "
                    "Files are guarded only by the uid and the audit hook, which is not a security "
                    "boundary")
        abi = self.abi or 0
        extra = []
        if abi >= 4:
            extra.append("no TCP")
        if abi >= 6:
            extra.append("no abstract unix sockets or signals outside the sandbox")
        return (f"Landlock ABI {abi} (no namespaces here: {self._why_fallback}; kernel-enforced: reads "
                f"only the staged Python runtime with numpy, the submission and the system's libraries, "
                f"writes only its scratch folder" + (f"; {', '.join(extra)}" if extra else "")
                + f"), new session, {who}, {scratch} + {hook}")

    _why_fallback = "bubblewrap not used"
    _why_rlimits = "asked for"

    def because(self, reason: str) -> "FallbackLauncher":
        if reason:
            if self.landlock:
                self._why_fallback = reason
            else:
                self._why_rlimits = reason
        return self
