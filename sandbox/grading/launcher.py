"""How a submission's process is started and confined: one interface, one object per boundary.

* :class:`~.bwrap.BubblewrapLauncher` — namespaces (the strongest; used first).
* :class:`~.fallback.FallbackLauncher` with Landlock — where namespaces cannot be created (many
  containers): Landlock for files, TCP and signals, a complete seccomp filter, a dedicated uid
  and a private scratch tmpfs. The child sees the staged runtime and numpy only.
* :class:`~.fallback.FallbackLauncher` without Landlock (``"rlimits"``) — no kernel boundary on
  files: only for code the instructor says is trusted.

:func:`choose` picks the strongest available. ``SANDBOX_ISOLATION_OFF`` (a comma-separated list
of ``bwrap``, ``landlock``) switches boundaries off, as a machine without them would be: the
tests reach every set-up this way.
"""

from __future__ import annotations

import ctypes
import os
import subprocess
from typing import Any, Callable

from .limits import Limits
from .runtime import Runtime

__all__ = ["Launcher", "LaunchError", "landlock_abi", "libseccomp_loadable", "boundaries_off",
           "next_sandbox_uid", "child_env"]

_UID_BASE = 1_610_000_000  # dedicated sandbox uids: _UID_BASE + 64 * (pid % 2**20) + n
_uid_counter = 0


class LaunchError(Exception):
    """A boundary cannot be used here (the message says why, in a few words)."""


def boundaries_off() -> set[str]:
    """The boundaries the ``SANDBOX_ISOLATION_OFF`` setting switches off."""
    return {w.strip() for w in os.environ.get("SANDBOX_ISOLATION_OFF", "").split(",") if w.strip()}


def landlock_abi() -> int | None:
    """The kernel's Landlock ABI version (None: not available or switched off)."""
    if "landlock" in boundaries_off():
        return None
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        # landlock_create_ruleset(NULL, 0, LANDLOCK_CREATE_RULESET_VERSION) (same number on
        # x86_64 and aarch64: the generic syscall table)
        abi = libc.syscall(444, None, ctypes.c_size_t(0), ctypes.c_uint32(1))
    except (OSError, AttributeError):
        return None
    return abi if abi > 0 else None


def libseccomp_loadable() -> bool:
    try:
        ctypes.CDLL("libseccomp.so.2")
        return True
    except OSError:
        return False


def _id_ranges(path: str) -> list[tuple[int, int]]:
    """[start, end) ranges of ids usable in this user namespace (from /proc/self/*id_map)."""
    out = []
    try:
        with open(path) as f:
            for line in f:
                inside, _, count = (int(x) for x in line.split())
                out.append((inside, inside + count))
    except (OSError, ValueError):
        return [(0, 1 << 32)]
    return out


def next_sandbox_uid() -> int:
    """A uid (used as gid too) that no one else uses, one per submission.

    With the full id range (the usual case) it is taken from a block far above any real
    account; in a user namespace with a smaller mapping (rootless containers) from the top of
    the largest range mapped for both uids and gids.
    """
    global _uid_counter
    _uid_counter = (_uid_counter + 1) % 64
    both = []
    for a0, a1 in _id_ranges("/proc/self/uid_map"):
        for b0, b1 in _id_ranges("/proc/self/gid_map"):
            lo, hi = max(a0, b0), min(a1, b1)
            if hi > lo:
                both.append((lo, hi))
    if any(lo <= _UID_BASE and hi >= _UID_BASE + (64 << 20) for lo, hi in both):
        return _UID_BASE + 64 * (os.getpid() % (1 << 20)) + _uid_counter
    lo, hi = max(both, key=lambda r: r[1] - r[0], default=(0, 65536))
    uid = hi - 3 - _uid_counter  # never 65534 (nobody) or 65535
    if uid <= max(lo, 1000):
        raise LaunchError("no unprivileged uid is available in this user namespace")
    return uid


def child_env(home: str) -> dict[str, str]:
    return {
        "PATH": "/usr/bin:/bin", "HOME": home, "TMPDIR": home, "LANG": "C.UTF-8", "LC_ALL": "C.UTF-8",
        "TZ": "UTC", "PYTHONHASHSEED": "0", "PYTHONIOENCODING": "utf-8", "OPENBLAS_NUM_THREADS": "1",
        "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "NUMEXPR_NUM_THREADS": "1", "MPLBACKEND": "Agg",
        "MPLCONFIGDIR": home,
    }


class Launcher:
    """Starts the child inside one kind of boundary and stops it; says what held.

    Subclasses set :attr:`name` and implement the hooks below. A launcher is made for one
    submission (it may pick that submission's uid).
    """

    name = "?"
    scratch_tmpfs = False
    """Whether the staging step should mount a private tmpfs on the scratch folder."""

    def __init__(self, rt: Runtime, limits: Limits, hidden: list[str]) -> None:
        self.rt = rt
        self.limits = limits
        self.hidden = hidden
        self.as_root = os.geteuid() == 0
        self.uid: int | None = None
        """The unprivileged uid the child runs as (None: the grader's own)."""
        self.detail = ""

    @property
    def stage_owner(self) -> int | None:
        return self.uid

    def paths(self, stage: Any) -> tuple[str, str, str]:
        """(bootstrap file, submission folder, scratch folder) as the child sees them."""
        raise NotImplementedError

    def spawn(self, stage: Any, python_args: list[str], child_fds: list[int], out_w: int,
              popen: Callable[..., subprocess.Popen[bytes]]) -> subprocess.Popen[bytes]:
        raise NotImplementedError

    def config(self, stage: Any) -> dict[str, Any]:
        """The launcher's part of the child's configuration (paths, uid, Landlock rules)."""
        raise NotImplementedError

    def after_start(self) -> None:
        """Called once the child said it started."""

    def kill(self, proc: subprocess.Popen[bytes], tag: bytes) -> None:
        raise NotImplementedError

    def describe(self, hook: str, notes: list[str]) -> str:
        """The report's sentence on what confined the submission."""
        raise NotImplementedError

    def exit_signal(self, rc: int) -> int | None:
        """The signal that ended the child, from its exit status."""
        return -rc if rc < 0 else None
