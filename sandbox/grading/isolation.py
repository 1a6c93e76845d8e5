"""Run an untrusted student submission in a separate, limited process.

A submission is untrusted code written under deadline pressure: it may loop
forever, crash, print megabytes or try to raise its own score.  The grader
therefore never imports it.  :class:`IsolatedSubmission` starts a child
process (``_child.py``, stdlib only) that imports the student's module and
answers requests over two dedicated pipes with length-prefixed JSON messages.
The child never holds the simulator: it receives observations (plain JSON
data) and returns commands, which the grader checks before use
(:func:`check_wheel_command`, :meth:`CallResult.checked`).

Two isolation modes, the strongest available being used by ``isolation="auto"``:

``"bwrap"``
    bubblewrap: new mount/pid/net/ipc/uts namespaces, a read-only root that
    holds only ``/usr``, the Python runtime, its site-packages, the submission
    (a private copy, read-only) and the bootstrap file; ``/tmp`` is a small
    tmpfs scratch folder and the working directory.  When the grader runs as
    root the child switches to a dedicated unprivileged uid after start-up
    (capability bounding set emptied, ``no_new_privs``): a user namespace alone
    would leave it host root, for which ``RLIMIT_NPROC`` is not enforced.
    The PID namespace with ``--die-with-parent`` means that killing the sandbox
    kills every process in it, including a grandchild that called ``setsid()``.

``"rlimits"``
    the fallback when bubblewrap is missing or unusable (e.g. unprivileged
    containers): the same rlimits and pipe boundary, a new session, a
    dedicated unprivileged uid when the grader is root *and* the interpreter
    is readable by other users (otherwise uid 0 without capabilities), a
    scratch working directory, a scrubbed environment, an isolated ``sys.path``
    and an audit hook (``sys.addaudithook``) that denies opening files outside
    the submission and scratch folders, the network, new processes and ctypes.
    An audit hook is not a security boundary: this mode is weaker, and
    :attr:`IsolatedSubmission.isolation_used` says so in the report.

Limits (:class:`Limits`): wall time per call (the import included) and in
total, CPU time, address space, open files, processes, output size, file size
and reply size.  After a timeout, a crash or any violation the child is killed
and later calls fail fast (or the child is restarted if ``restart=True``).

In both modes, by default, the child also loads a seccomp filter (kernel-level,
whatever its uid: no new processes, no exec, no sockets other than AF_UNIX, no
ptrace or signals to other processes) and installs the audit hook, so that
well-behaved and misbehaving code get the same result whichever isolation the
machine offers.  ``audit_hook=False, seccomp=False`` leaves only the
namespaces, rlimits and uid, which the tests use to check those on their own.
"""

from __future__ import annotations

import json
import math
import os
import secrets
import select
import shutil
import signal
import stat
import struct
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Callable, Iterable, Literal, Sequence

from .protocol import CALL_KINDS, CallResult

__all__ = [
    "KINDS",
    "CallResult",
    "IsolatedSubmission",
    "Limits",
    "ObjectHandle",
    "SandboxError",
    "Stats",
    "bwrap_status",
    "check_numbers",
    "check_wheel_command",
]

KINDS = CALL_KINDS
"""Every value :attr:`CallResult.kind` can take."""

Isolation = Literal["auto", "bwrap", "rlimits"]

_HEADER = struct.Struct(">I")
_CHILD_FILE = Path(__file__).with_name("_child.py")
_PACKAGE_DIR = Path(__file__).resolve().parent.parent  # the grader's own package
_PACKAGE_NAME = __name__.split(".")[0]
_TAIL_BYTES = 4096
_BOOTSTRAP_BROKEN = 70  # the child's exit status when its bootstrap failed (see _child.py)
_CALL_TAIL_BYTES = 2048
_UID_BASE = 1_610_000_000  # dedicated sandbox uids: _UID_BASE + 64 * (pid % 2**20) + n


class SandboxError(RuntimeError):
    """The sandbox itself could not be set up (never caused by the submission)."""


# --------------------------------------------------------------------------- data


@dataclass(frozen=True)
class Limits:
    """Resource limits of one submission.  Units are in the field names."""

    call_wall_s: float = 1.0
    """Wall time of one call [s]; also of the import unless ``import_wall_s`` is set."""
    import_wall_s: float | None = None
    """Wall time of the module import [s]; ``None``: the same as ``call_wall_s``."""
    total_wall_s: float = 60.0
    """Wall time spent waiting for the submission, import and all calls together [s]."""
    cpu_s: float = 60.0
    """CPU time of the child process (RLIMIT_CPU) [s]."""
    memory_bytes: int = 1 << 30
    """Address space of the child (RLIMIT_AS) [bytes]; 1 GiB leaves room for numpy."""
    open_files: int = 64
    """Open file descriptors (RLIMIT_NOFILE)."""
    processes: int = 32
    """Processes and threads of the sandbox uid (RLIMIT_NPROC)."""
    output_bytes: int = 4 << 20
    """Everything the submission prints (stdout and stderr together) [bytes]."""
    file_bytes: int = 16 << 20
    """Size of any file the submission writes (RLIMIT_FSIZE) [bytes]."""
    scratch_bytes: int = 64 << 20
    """Size of the scratch tmpfs under bubblewrap [bytes]."""
    message_bytes: int = 1 << 20
    """Size of one encoded reply [bytes]; larger ones are refused (``bad_output``)."""
    max_items: int = 100_000
    """Values in one reply (list items, dict entries, array elements)."""
    startup_wall_s: float = 20.0
    """Wall time for the interpreter and bootstrap to start [s] (not charged to the student)."""

    def __post_init__(self) -> None:
        for name in ("call_wall_s", "total_wall_s", "cpu_s", "startup_wall_s"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"Limits.{name} must be a positive number of seconds, got {v!r}")
        if self.import_wall_s is not None and not (
            math.isfinite(self.import_wall_s) and self.import_wall_s > 0
        ):
            raise ValueError(f"Limits.import_wall_s must be positive or None, got {self.import_wall_s!r}")
        for name in ("memory_bytes", "open_files", "processes", "output_bytes", "file_bytes",
                     "scratch_bytes", "message_bytes", "max_items"):
            v = getattr(self, name)
            if not (isinstance(v, int) and v > 0):
                raise ValueError(f"Limits.{name} must be a positive integer, got {v!r}")
        if self.open_files < 16:
            raise ValueError("Limits.open_files must be at least 16 (Python needs a few)")

    @property
    def import_timeout_s(self) -> float:
        return self.call_wall_s if self.import_wall_s is None else self.import_wall_s

    def describe(self) -> str:
        return (
            f"{_secs(self.call_wall_s)} per call, {_secs(self.total_wall_s)} in total, "
            f"CPU {_secs(self.cpu_s)}, memory {_mib(self.memory_bytes)}, {self.open_files} open files, "
            f"{self.processes} processes, files up to {_mib(self.file_bytes)}, "
            f"output up to {_mib(self.output_bytes)}"
        )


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


@dataclass(frozen=True)
class Stats:
    calls: int
    """Requests made to the submission (calls, method calls, creations), import excluded."""
    cpu_s: float
    """CPU time used by the submission's processes [s], over all restarts."""
    wall_s: float
    """Wall time spent waiting for the submission (import included) [s]."""
    restarts: int
    output_bytes: int
    """Bytes the submission printed."""
    startup_s: float
    """Wall time of the last start-up (interpreter + bootstrap + import) [s]."""


# --------------------------------------------------------------------------- value checks

_WHEEL_EXPECTED = "expected two wheel speeds [φ̇_L, φ̇_R] in rad/s"


def _short_repr(v: Any, limit: int = 40) -> str:
    try:
        r = repr(v)
    except Exception:
        r = f"<{type(v).__name__}>"
    return r if len(r) <= limit else r[: limit - 1] + "…"


def _type_phrase(v: Any) -> str:
    name = type(v).__name__
    return ("an " if name[:1].lower() in "aeiou" else "a ") + name


def _is_real_number(x: Any) -> bool:
    if isinstance(x, bool):
        return False
    if isinstance(x, (int, float)):
        return True
    t = type(x)
    if getattr(t, "__module__", "") == "numpy" and hasattr(x, "dtype") and getattr(x, "ndim", 1) == 0:
        return getattr(x.dtype, "kind", "") in "iuf"
    return False


def check_numbers(
    value: Any,
    length: int,
    what: str,
    expected: str,
    names: Sequence[str] | None = None,
) -> tuple[bool, tuple[float, ...] | str]:
    """Check that ``value`` is a sequence of ``length`` finite real numbers.

    Returns ``(True, tuple_of_floats)`` or ``(False, message)`` where the
    message reads e.g. ``"controller.step returned None; expected ..."``.
    Lists, tuples and 1-D numpy arrays are accepted; bools, strings, None,
    NaN, infinities and numbers too large for a float are refused.
    """
    if value is None:
        return False, f"{what} returned None; {expected}"
    if isinstance(value, (str, bytes)):
        return False, f"{what} returned the string {_short_repr(value)}; {expected}"
    if isinstance(value, bool) or _is_real_number(value):
        return False, f"{what} returned a single number ({_short_repr(value)}); {expected}"
    if isinstance(value, dict):
        return False, f"{what} returned a dict; {expected}"
    if getattr(type(value), "__module__", "") == "numpy" and hasattr(value, "tolist"):
        if getattr(value, "ndim", 1) != 1:
            return False, f"{what} returned a numpy array of shape {getattr(value, 'shape', '?')}; {expected}"
        value = value.tolist()
    if not isinstance(value, (list, tuple)):
        return False, f"{what} returned {_type_phrase(value)}; {expected}"
    n = len(value)
    if n != length:
        kind = type(value).__name__
        return False, f"{what} returned a {kind} of {n} value{'s' if n != 1 else ''}; {expected}"
    out = []
    for i, x in enumerate(value):
        where = names[i] if names and i < len(names) else f"position {i}"
        if not _is_real_number(x):
            return False, f"{what} returned {_short_repr(x)} ({_type_phrase(x)}) for {where}; {expected}"
        try:
            f = float(x)
        except (OverflowError, ValueError):
            return False, f"{what} returned a number too large for {where}; {expected}"
        if not math.isfinite(f):
            return False, f"{what} returned {f!r} for {where}, not a finite number; {expected}"
        out.append(f)
    return True, tuple(out)


def check_wheel_command(value: Any, what: str = "controller.step") -> tuple[bool, tuple[float, float] | str]:
    """Check a controller's wheel command: two finite wheel speeds [φ̇_L, φ̇_R] in rad/s.

    ``(True, (phi_dot_l, phi_dot_r))`` or ``(False, message)``, e.g.
    ``"controller.step returned None; expected two wheel speeds [φ̇_L, φ̇_R] in rad/s"``.
    """
    return check_numbers(value, 2, what, _WHEEL_EXPECTED, names=("φ̇_L", "φ̇_R"))  # type: ignore[return-value]


# --------------------------------------------------------------------------- helpers


def _secs(t: float) -> str:
    """1.0 -> "1.0 s", 0.25 -> "0.25 s", 60 -> "60.0 s"."""
    return f"{t:.1f} s" if abs(t - round(t, 1)) < 1e-9 else f"{t:.3g} s"


def _mib(n: int) -> str:
    if n >= 1 << 30 and n % (1 << 30) == 0:
        return f"{n >> 30} GiB"
    if n >= 1 << 20:
        return f"{n / (1 << 20):g} MiB"
    return f"{n / 1024:g} KiB"


def _one_line(text: Any, limit: int = 300) -> str:
    s = " ".join(str(text).split())
    return s if len(s) <= limit else s[: limit - 1] + "…"


def _under(path: str, root: str) -> bool:
    path = os.path.normpath(path)
    root = os.path.normpath(root)
    return path == root or path.startswith(root.rstrip(os.sep) + os.sep)


def _others_can_use(path: str, execute: bool = False) -> bool:
    """Whether a uid that is neither owner nor group member could read ``path``."""
    try:
        real = os.path.realpath(path)
        parts = Path(real).parts
        cur = Path(parts[0])
        for part in parts[1:]:
            if not os.stat(cur).st_mode & stat.S_IXOTH:
                return False
            cur = cur / part
        mode = os.stat(cur).st_mode
    except OSError:
        return False
    if stat.S_ISDIR(mode):
        return bool(mode & stat.S_IROTH and mode & stat.S_IXOTH)
    return bool(mode & stat.S_IROTH and (not execute or mode & stat.S_IXOTH))


def _others_can_traverse(path: str) -> bool:
    """Whether a uid that is neither owner nor group member could enter folder ``path``."""
    try:
        cur = Path(os.path.realpath(path))
        for p in [cur, *cur.parents]:
            if not os.stat(p).st_mode & stat.S_IXOTH:
                return False
    except OSError:
        return False
    return True


_SIGNAL_NAMES = {int(s): s.name for s in signal.Signals}


def _signal_name(n: int) -> str:
    return _SIGNAL_NAMES.get(n, f"signal {n}")


@dataclass(frozen=True)
class _Runtime:
    executable: str
    stdlib: tuple[str, ...]
    site_packages: tuple[str, ...]
    base_prefix: str
    version: tuple[int, int]


_RUNTIMES: dict[str, _Runtime] = {}


def _runtime(python: str | os.PathLike[str] | None) -> _Runtime:
    """The interpreter the child runs on, its stdlib folders and site-packages."""
    if python is None:
        exe = os.path.realpath(sys.executable)
        if sys.prefix != sys.base_prefix and _under(exe, sys.prefix):
            # a venv with copied binaries: use the base interpreter instead
            cand = os.path.join(sys.base_prefix, "bin", f"python{sys.version_info[0]}.{sys.version_info[1]}")
            if os.path.exists(cand):
                exe = os.path.realpath(cand)
        site_dirs = [p for p in sys.path if p and os.path.isdir(p)
                     and os.path.basename(p) in ("site-packages", "dist-packages")]
    else:
        exe = os.path.realpath(os.fspath(python))
        site_dirs = None
    key = f"{exe}|{site_dirs}"
    if key in _RUNTIMES:
        return _RUNTIMES[key]
    code = (
        "import sys, json\n"
        "out = {'path': sys.path, 'base_prefix': sys.base_prefix, 'version': list(sys.version_info[:2])}\n"
        "if '--site' in sys.argv:\n"
        "    import site\n"
        "    out['site'] = [p for p in sys.path if p.endswith(('site-packages', 'dist-packages'))]\n"
        "print(json.dumps(out))\n"
    )
    try:
        bare = json.loads(subprocess.run([exe, "-S", "-s", "-c", code], capture_output=True, text=True,
                                         timeout=30, check=True, env={"PATH": "/usr/bin:/bin"}).stdout)
        if site_dirs is None:
            site_dirs = json.loads(subprocess.run(
                [exe, "-s", "-c", code, "--site"], capture_output=True, text=True, timeout=30,
                check=True, env={"PATH": "/usr/bin:/bin"}).stdout)["site"]
    except (OSError, subprocess.SubprocessError, ValueError, KeyError) as e:
        raise SandboxError(f"cannot run the Python interpreter {exe}: {e}") from e
    here = os.path.dirname(os.path.realpath(__file__))
    stdlib = tuple(p for p in bare["path"] if p and os.path.realpath(p) != here and os.path.exists(p))
    rt = _Runtime(
        executable=exe,
        stdlib=stdlib,
        site_packages=tuple(os.path.realpath(p) for p in site_dirs if os.path.isdir(p)),
        base_prefix=os.path.realpath(bare["base_prefix"]),
        version=(int(bare["version"][0]), int(bare["version"][1])),
    )
    _RUNTIMES[key] = rt
    return rt


# --------------------------------------------------------------------------- bubblewrap

_BWRAP_STATUS: dict[str, tuple[bool, str]] = {}


def _bwrap_version(bwrap: str) -> str:
    try:
        out = subprocess.run([bwrap, "--version"], capture_output=True, text=True, timeout=10).stdout
        return out.strip().split()[-1] if out.strip() else "?"
    except (OSError, subprocess.SubprocessError):
        return "?"


def bwrap_status(python: str | os.PathLike[str] | None = None) -> tuple[bool, str]:
    """``(usable, detail)``: whether bubblewrap can run the child's interpreter here.

    The answer comes from actually running ``python -S -c pass`` inside a
    sandbox built like the real one, and is cached per interpreter.
    """
    rt = _runtime(python)
    if rt.executable in _BWRAP_STATUS:
        return _BWRAP_STATUS[rt.executable]
    bwrap = shutil.which("bwrap")
    if bwrap is None:
        res = (False, "bubblewrap not installed")
    else:
        stage = Path(tempfile.mkdtemp(prefix="sandbox-probe-"))
        try:
            (stage / "submission").mkdir()
            (stage / "_child.py").write_text("")
            argv = _bwrap_argv(bwrap, rt, stage, scratch_bytes=1 << 20, hidden=(), info_fd=None,
                               as_root=os.geteuid() == 0)
            argv += [rt.executable, "-S", "-c", "pass"]
            r = subprocess.run(argv, capture_output=True, text=True, timeout=30,
                               env={"PATH": "/usr/bin:/bin"}, stdin=subprocess.DEVNULL)
            if r.returncode == 0:
                res = (True, f"bubblewrap {_bwrap_version(bwrap)}")
            else:
                res = (False, f"bubblewrap failed here ({_one_line(r.stderr or r.stdout, 200) or r.returncode})")
        except (OSError, subprocess.SubprocessError) as e:
            res = (False, f"bubblewrap failed here ({e})")
        finally:
            shutil.rmtree(stage, ignore_errors=True)
    _BWRAP_STATUS[rt.executable] = res
    return res


def _bind_roots(rt: _Runtime) -> list[str]:
    """Host folders to bind read-only: /usr, the Python prefix, its site-packages."""
    wanted = ["/usr", rt.base_prefix, os.path.dirname(rt.executable)]
    for p in rt.stdlib:
        wanted.append(p if os.path.isdir(p) else os.path.dirname(p))
    wanted.extend(rt.site_packages)
    roots: list[str] = []
    for p in sorted({os.path.realpath(w) for w in wanted if w}, key=len):
        if p in ("/", "") or any(_under(p, r) for r in roots):
            continue
        if os.path.isdir(p):
            roots.append(p)
    return roots


def _bwrap_argv(bwrap: str, rt: _Runtime, stage: Path, *, scratch_bytes: int,
                hidden: Iterable[str], info_fd: int | None, as_root: bool) -> list[str]:
    a = [bwrap, "--die-with-parent", "--new-session", "--unshare-pid", "--unshare-net",
         "--unshare-ipc", "--unshare-uts", "--unshare-cgroup-try", "--hostname", "sandbox"]
    if as_root:
        # No user namespace: it would keep the child host root (RLIMIT_NPROC
        # not enforced).  The bootstrap switches to the sandbox uid itself,
        # with these three capabilities, and then has none.
        a += ["--cap-drop", "ALL", "--cap-add", "CAP_SETUID", "--cap-add", "CAP_SETGID",
              "--cap-add", "CAP_SETPCAP"]
    else:
        a += ["--unshare-user"]
    # /tmp first, so that a folder to bind that lies under /tmp stays visible
    a += ["--proc", "/proc", "--dev", "/dev",
          "--perms", "1777", "--size", str(int(scratch_bytes)), "--tmpfs", "/tmp"]
    a += ["--ro-bind", "/usr", "/usr"]
    for d in ("/bin", "/sbin", "/lib", "/lib32", "/lib64", "/libx32"):
        if os.path.islink(d):
            a += ["--symlink", os.readlink(d), d]
        elif os.path.isdir(d):
            a += ["--ro-bind", d, d]
    for f in ("/etc/ld.so.cache", "/etc/ld.so.conf", "/etc/ld.so.conf.d"):
        a += ["--ro-bind-try", f, f]
    roots = _bind_roots(rt)
    # bwrap would create the mount points' parents 0700, unreadable once the
    # child is no longer root: create them 0755 first.
    parents: set[str] = set()
    for r in [*roots, "/submission", "/bootstrap/_child.py"]:
        p = os.path.dirname(r)
        while p not in ("/", ""):
            parents.add(p)
            p = os.path.dirname(p)
    for p in sorted(parents, key=lambda q: (q.count("/"), q)):
        if not any(_under(p, r) for r in roots):
            a += ["--perms", "0755", "--dir", p]
    for r in roots:
        if r != "/usr":
            a += ["--ro-bind", r, r]
    for h in hidden:
        if any(_under(h, r) for r in roots) and os.path.isdir(h):
            a += ["--tmpfs", h, "--remount-ro", h]
    a += ["--ro-bind", str(stage / "submission"), "/submission",
          "--ro-bind", str(stage / "_child.py"), "/bootstrap/_child.py",
          "--chdir", "/tmp", "--remount-ro", "/"]
    if info_fd is not None:
        a += ["--info-fd", str(info_fd)]
    a += ["--"]
    return a


# --------------------------------------------------------------------------- /proc helpers


def _proc_table() -> dict[int, tuple[int, int, int, float, bytes]]:
    """pid -> (ppid, pgrp, session, cpu seconds, state) for every visible process."""
    tick = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100
    table = {}
    try:
        names = os.listdir("/proc")
    except OSError:
        return table
    for name in names:
        if not name.isdigit():
            continue
        try:
            with open(f"/proc/{name}/stat", "rb") as f:
                data = f.read()
        except OSError:
            continue
        rest = data[data.rfind(b")") + 2:].split()
        try:
            table[int(name)] = (int(rest[1]), int(rest[2]), int(rest[3]),
                                (int(rest[11]) + int(rest[12])) / tick, rest[0])
        except (IndexError, ValueError):
            continue
    return table


def _descendants(table: dict[int, tuple[int, int, int, float, bytes]], root: int) -> set[int]:
    children: dict[int, list[int]] = {}
    for pid, (ppid, *_) in table.items():
        children.setdefault(ppid, []).append(pid)
    out: set[int] = set()
    todo = [root]
    while todo:
        p = todo.pop()
        for c in children.get(p, ()):
            if c not in out:
                out.add(c)
                todo.append(c)
    return out


def _cmdline_has(pid: int, tag: bytes) -> bool:
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as f:
            return tag in f.read()
    except OSError:
        return False


# --------------------------------------------------------------------------- the submission


class _Death(Exception):
    pass


class _Protocol(Exception):
    pass


_uid_counter = 0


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


def _next_sandbox_uid() -> int:
    """A uid (used as gid too) that no one else uses, one per instance.

    With the full id range (the usual case) it is taken from a block far above
    any real account; in a user namespace with a smaller mapping (rootless
    containers) from the top of the largest range mapped for both uids and gids.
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
        raise SandboxError("no unprivileged uid is available in this user namespace")
    return uid


class IsolatedSubmission:
    """A student's submission running in its own limited process.

    ``path`` is the submission: a ``.py`` file, or a folder with one main
    ``.py`` file (``solution.py`` if present, else its only ``.py`` file, or
    the one named by ``main``).  Use it as a context manager::

        with IsolatedSubmission(folder, Limits(call_wall_s=1.0)) as sub:
            r = sub.call("forward_kinematics", 0.1, 0.2, 2.0, 3.0)
            ctl = sub.create("Controller", {"wheel_radius": 0.05})
            step = sub.call_method(ctl, "step", observation).checked(check_wheel_command)

    No method raises because of what the submission does; every failure is a
    :class:`CallResult` with ``ok=False``, a ``kind`` and a one-line ``error``.
    :class:`SandboxError` is raised only when the sandbox cannot be set up.
    Not thread-safe: use one instance from one thread.

    ``forbidden``: folders that must never be readable (reference solutions,
    hidden courses).  They are never mounted under bubblewrap (hidden with an
    empty tmpfs if they lie inside a mounted folder), denied by the audit hook,
    and a submission folder containing one is refused.  ``audit_hook=False``
    and ``seccomp=False`` leave only the namespaces/rlimits/uid (to test them).  ``restart=True``:
    after the child was stopped, the next call starts a fresh one (re-import)
    instead of failing fast.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        limits: Limits | None = None,
        isolation: Isolation = "auto",
        *,
        restart: bool = False,
        forbidden: Sequence[str | os.PathLike[str]] = (),
        audit_hook: bool = True,
        seccomp: bool = True,
        python: str | os.PathLike[str] | None = None,
        seed: int = 0,
        main: str | None = None,
        sandbox_uid: int | None = None,
    ) -> None:
        if isolation not in ("auto", "bwrap", "rlimits"):
            raise ValueError(f"isolation must be 'auto', 'bwrap' or 'rlimits', not {isolation!r}")
        self.limits = limits if limits is not None else Limits()
        self.restart = bool(restart)
        self.audit_hook = bool(audit_hook)
        self.seccomp = bool(seccomp)
        self.seed = int(seed)
        self._forbidden = [os.path.realpath(os.fspath(p)) for p in forbidden]
        self._rt = _runtime(python)
        src = Path(os.fspath(path))
        if not src.exists():
            raise FileNotFoundError(f"submission not found: {src}")
        self._single_file = src.is_file()
        self._src_dir, self._main, self._setup_error = self._find_main(src, main)
        for fb in self._forbidden if not self._single_file else ():
            if _under(fb, str(self._src_dir.resolve())):
                raise SandboxError(
                    f"the submission folder {self._src_dir} contains the forbidden path {fb}")

        # isolation mode
        self._bwrap = None
        reason = ""
        if isolation in ("auto", "bwrap"):
            usable, detail = bwrap_status(python)
            if usable:
                self._bwrap = shutil.which("bwrap")
                self._bwrap_detail = detail
            elif isolation == "bwrap":
                raise SandboxError(f"isolation='bwrap' was asked for but {detail}")
            else:
                reason = detail
        self.mode: str = "bwrap" if self._bwrap else "rlimits"
        self._fallback_reason = reason or ("asked for" if isolation == "rlimits" else "")
        self._isolation_asked = isolation
        self._as_root = os.geteuid() == 0
        self._sandbox_uid_asked = sandbox_uid
        self._plan_uid()

        self._tag = "sbx-" + secrets.token_hex(8)
        self._stage: Path | None = None
        self._proc: subprocess.Popen[bytes] | None = None
        self._fds: dict[str, int] = {}
        self._poll: Any = None
        self._rbuf = bytearray()
        self._seq = 0
        self._inner_pid: int | None = None
        self._generation = 0
        self._started = False
        self._closed = False
        self._stopped: CallResult | None = None
        self._import_result: CallResult | None = None
        self._names: dict[str, str] = {}
        self._wall_used = 0.0
        self._calls = 0
        self._restarts = 0
        self._out_total = 0
        self._out_tail = bytearray()
        self._cpu_done = 0.0
        self._cpu_live = 0.0
        self._cpu_reported = 0.0
        self._startup_s = 0.0
        self._child_uid: int | None = None
        self._child_notes: list[str] = []

    # ------------------------------------------------------------------ set-up

    @staticmethod
    def _find_main(src: Path, main: str | None) -> tuple[Path, str, str | None]:
        if src.is_file():
            if src.suffix != ".py":
                return src.parent, src.name, f"the submission {src.name} is not a Python (.py) file"
            return src.parent, src.name, None
        if main is not None:
            if not (src / main).is_file():
                return src, main, f"{main} is missing from the submission"
            return src, main, None
        if (src / "solution.py").is_file():
            return src, "solution.py", None
        pys = sorted(p.name for p in src.iterdir() if p.suffix == ".py" and p.is_file())
        if len(pys) == 1:
            return src, pys[0], None
        if not pys:
            return src, "solution.py", "the submission has no Python (.py) file"
        return src, "solution.py", (
            f"the submission has several Python files ({', '.join(pys[:5])}) and no solution.py; "
            "the grader does not know which one to run")

    def _plan_uid(self) -> None:
        """Which uid the child switches to (None: it keeps the grader's)."""
        self._uid: int | None = None
        self._uid_note = ""
        if not self._as_root:
            return
        blocker = None if self.mode == "bwrap" else self._runtime_blocker()
        if blocker is None:
            asked = self._sandbox_uid_asked
            self._uid = asked if asked is not None else _next_sandbox_uid()
        else:
            self._uid_note = blocker

    def _runtime_blocker(self) -> str | None:
        """Why the fallback cannot switch to an unprivileged uid (None: it can)."""
        rt = self._rt
        tmp = tempfile.gettempdir()
        if not _others_can_traverse(tmp):
            return f"the temporary folder {tmp} cannot be entered by other users"
        if not _others_can_use(rt.executable, execute=True):
            return f"the Python interpreter {rt.executable} is not readable by other users"
        for p in rt.stdlib + rt.site_packages:
            if not _others_can_use(p):
                return f"{p} is not readable by other users"
        return None

    @property
    def module_file(self) -> str:
        return self._main

    def _label_import(self) -> str:
        return f"importing {self._main}"

    def _stage_submission(self) -> Path:
        stage = Path(tempfile.mkdtemp(prefix="sandbox-grading-"))
        os.chmod(stage, 0o711)
        dest = stage / "submission"
        dest.mkdir(mode=0o755)
        os.chmod(dest, 0o755)
        n_files, n_bytes = 0, 0
        src_root = self._src_dir
        only = {self._main} if self._single_file else None
        for dirpath, dirnames, filenames in os.walk(src_root, followlinks=False):
            rel = Path(dirpath).relative_to(src_root)
            if only is not None:
                dirnames[:] = []
            dirnames[:] = [d for d in dirnames if d not in ("__pycache__", ".git")
                           and not os.path.islink(os.path.join(dirpath, d))]
            for d in dirnames:
                (dest / rel / d).mkdir(mode=0o755)
                os.chmod(dest / rel / d, 0o755)
            for fn in filenames:
                if only is not None and fn not in only:
                    continue
                sp = Path(dirpath) / fn
                if sp.is_symlink() or not sp.is_file() or fn.endswith((".pyc", ".pyo")):
                    continue
                n_files += 1
                n_bytes += sp.stat().st_size
                if n_files > 2000 or n_bytes > 50 * (1 << 20):
                    shutil.rmtree(stage, ignore_errors=True)
                    self._setup_error = "the submission folder is too large (more than 2000 files or 50 MiB)"
                    return Path()
                shutil.copyfile(sp, dest / rel / fn, follow_symlinks=False)
                os.chmod(dest / rel / fn, 0o644)
        shutil.copyfile(_CHILD_FILE, stage / "_child.py")
        os.chmod(stage / "_child.py", 0o644)
        scratch = stage / "scratch"
        scratch.mkdir(mode=0o700)
        if self._uid is not None and self.mode == "rlimits":
            os.chown(scratch, self._uid, self._uid)
        return stage

    # ------------------------------------------------------------------ public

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

    def __repr__(self) -> str:
        state = "closed" if self._closed else ("running" if self._proc else "stopped")
        return f"<IsolatedSubmission {self._main} {self.mode} {state}>"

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
    def filename(self) -> str:
        """The name of the submission's main file, for messages (e.g. ``"solution.py"``)."""
        return self._main

    @property
    def load_error(self) -> str | None:
        """One line saying why the submission could not be imported, or None."""
        r = self.start()
        return None if r.ok else r.error

    @property
    def isolation_used(self) -> str:
        """How the submission was isolated, for the grading report."""
        L = self.limits
        nproc = f"{L.processes} processes, " if (self.mode == "bwrap" or self._as_root) else ""
        rl = (f"rlimits: CPU {_secs(L.cpu_s)}, address space {_mib(L.memory_bytes)}, "
              f"{L.open_files} open files, {nproc}files up to {_mib(L.file_bytes)}, "
              f"no core dumps")
        common = (f"; {_secs(L.call_wall_s)} per call, {_secs(L.total_wall_s)} in total, "
                  f"output up to {_mib(L.output_bytes)}, replies up to {_mib(L.message_bytes)}")
        hook = ("audit hook denying file access outside the submission and scratch folders, "
                "network, new processes and ctypes" if self.audit_hook else "no audit hook")
        failed = [n for n in self._child_notes if "seccomp" in n]
        if not self.seccomp:
            hook += ", no seccomp filter"
        elif failed:
            hook += f", {failed[0]}"
        else:
            hook += (", seccomp filter denying new processes, exec, sockets other than AF_UNIX, "
                     "ptrace and signals to other processes")
        if self.mode == "bwrap":
            if self._as_root:
                # the uid is left out: it differs at every grading, and the report must not
                who = ("runs as unprivileged uid (a dedicated one) with all capabilities dropped "
                       "(empty bounding set, no_new_privs)")
            else:
                who = "runs in a user namespace as the grader's uid with no capabilities"
            return (f"{self._bwrap_detail} (new mount/pid/net/ipc/uts namespaces, read-only root holding "
                    f"only /usr, the Python runtime, its site-packages and the submission, scratch tmpfs "
                    f"of {_mib(L.scratch_bytes)} at /tmp, {who}, die-with-parent) + {rl} + {hook}{common}")
        why = self._fallback_reason or "bubblewrap not used"
        if self._uid is not None:
            who = "runs as unprivileged uid (a dedicated one), so RLIMIT_NPROC and file permissions apply"
        elif self._as_root:
            who = (f"runs as uid 0 with all capabilities dropped because {self._uid_note}: "
                   "RLIMIT_NPROC is not enforced for uid 0 and file permissions do not stop it")
        else:
            who = (f"runs as the grader's own uid {os.getuid()} (RLIMIT_NPROC not set: it would count "
                   "the grader's processes; file permissions are the grader's)")
        perms = " and file permissions" if self._uid is not None else ""
        if self.seccomp and not failed:
            weak = (f"the rest of the file system is only guarded by the audit hook{perms}, which is "
                    "not a security boundary (the network and new processes are denied by seccomp)")
        else:
            weak = (f"the rest of the file system, the network and new processes are only guarded by "
                    f"the audit hook{perms}, which is not a security boundary")
        return (f"rlimits only ({why}): {rl}; new session, {who}; working directory in a scratch "
                f"folder, scrubbed environment, isolated interpreter (-P -s -S, no .pth files, the "
                f"grader's package unimportable); {hook}{common}. Weaker than namespaces: {weak}")

    @property
    def stats(self) -> Stats:
        self._sample_cpu()
        return Stats(calls=self._calls, cpu_s=round(self._cpu_done + self._cpu_live, 4),
                     wall_s=round(self._wall_used, 6), restarts=self._restarts,
                     output_bytes=self._out_total, startup_s=round(self._startup_s, 6))

    @property
    def output_tail(self) -> str:
        """The last ~4 KB the submission printed (all calls)."""
        return self._out_tail.decode("utf-8", "replace")

    @property
    def process_tag(self) -> str:
        """A marker on the child's command line, to find its processes from outside."""
        return self._tag

    @property
    def alive(self) -> bool:
        return self._proc is not None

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
            shutil.rmtree(self._stage, ignore_errors=True)
            self._stage = None

    def call(self, function_name: str, *args: Any, timeout: float | None = None) -> CallResult:
        """Call a module-level function of the submission with JSON-serialisable arguments."""
        return self._request({"op": "call", "name": str(function_name), "args": _plain_args(args)},
                             label=str(function_name), timeout=timeout, missing_name=function_name)

    def create(self, class_name: str, *args: Any, timeout: float | None = None,
               label: str | None = None) -> ObjectHandle:
        """Instantiate ``class_name(*args)`` inside the submission; returns a handle.

        A failed constructor gives a handle with ``ok == False`` whose
        ``result`` says why; calling a method on it fails with that reason.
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
        return self._request({"op": "method", "handle": handle.id, "name": str(method_name),
                              "args": _plain_args(args)}, label=label, timeout=timeout,
                             missing_name=method_name, handle=handle)

    def drop(self, handle: ObjectHandle) -> None:
        """Forget an object inside the submission (optional; closing forgets everything)."""
        if handle.ok and handle.generation == self._generation and self._proc is not None:
            self._request({"op": "drop", "handle": handle.id}, label="drop", timeout=None,
                          missing_name="", count=False)

    # ------------------------------------------------------------------ launching

    def _launch(self) -> CallResult:
        t0 = time.monotonic()
        label = self._label_import()
        if self._setup_error is not None:
            return CallResult(False, None, self._setup_error, "missing", None, "", label)
        if self._stage is None:
            self._stage = self._stage_submission()
            if self._setup_error is not None:
                self._stage = None
                return CallResult(False, None, self._setup_error, "missing", None, "", label)
        self._spawn()
        started = self._startup()
        if isinstance(started, CallResult) and self.mode == "bwrap" and self._isolation_asked == "auto":
            # bubblewrap passed the probe but could not run the real child:
            # fall back rather than fail the grading.
            tail = _one_line(self.output_tail.strip()[-200:], 200)
            self._terminate()
            self.mode = "rlimits"
            self._fallback_reason = (f"bubblewrap could not start the submission ({started.error}"
                                     + (f": {tail}" if tail else "") + ")")
            self._plan_uid()
            if self._uid is not None:
                os.chown(self._stage / "scratch", self._uid, self._uid)
            self._out_tail = bytearray()
            self._spawn()
            started = self._startup()
        if isinstance(started, CallResult):  # an infrastructure failure
            tail = self.output_tail.strip()
            self._terminate()
            raise SandboxError(f"the sandbox did not start ({started.error})"
                               + (f": {_one_line(tail[-500:], 500)}" if tail else ""))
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

    def _child_env(self, home: str) -> dict[str, str]:
        return {
            "PATH": "/usr/bin:/bin",
            "HOME": home,
            "TMPDIR": home,
            "LANG": "C.UTF-8",
            "LC_ALL": "C.UTF-8",
            "TZ": "UTC",
            "PYTHONHASHSEED": "0",
            "PYTHONIOENCODING": "utf-8",
            "OPENBLAS_NUM_THREADS": "1",
            "OMP_NUM_THREADS": "1",
            "MKL_NUM_THREADS": "1",
            "NUMEXPR_NUM_THREADS": "1",
            "MPLBACKEND": "Agg",
            "MPLCONFIGDIR": home,
        }

    def _spawn(self) -> None:
        assert self._stage is not None
        L = self.limits
        rt = self._rt
        req_r, req_w = os.pipe()
        rep_r, rep_w = os.pipe()
        out_r, out_w = os.pipe()
        child_side = [req_r, rep_w, out_w]
        info_r = info_w = None
        if self.mode == "bwrap":
            info_r, info_w = os.pipe()
            child_side.append(info_w)
            child_path = "/bootstrap/_child.py"
            sub_dir, scratch = "/submission", "/tmp"
        else:
            child_path = str(self._stage / "_child.py")
            sub_dir, scratch = str(self._stage / "submission"), str(self._stage / "scratch")
        flags = ["-P"] if rt.version >= (3, 11) else []
        py = [rt.executable, *flags, "-s", "-S", "-B", "-u", child_path, str(req_r), str(rep_w), self._tag]
        hidden = [str(_PACKAGE_DIR)] + self._forbidden
        if self.mode == "bwrap":
            assert self._bwrap is not None and info_w is not None
            argv = _bwrap_argv(self._bwrap, rt, self._stage, scratch_bytes=L.scratch_bytes,
                               hidden=hidden, info_fd=info_w, as_root=self._as_root) + py
            cwd = "/"
        else:
            argv = py
            cwd = scratch
        env = self._child_env(scratch)
        try:
            self._proc = subprocess.Popen(
                argv, stdin=subprocess.DEVNULL, stdout=out_w, stderr=out_w, pass_fds=child_side,
                env=env, cwd=cwd, start_new_session=True, close_fds=True)
        except OSError as e:
            for fd in child_side + [req_w, rep_r, out_r] + ([info_r] if info_r is not None else []):
                os.close(fd)
            raise SandboxError(f"cannot start the submission's process: {e}") from e
        finally:
            for fd in child_side:
                try:
                    os.close(fd)
                except OSError:
                    pass
        for fd in (req_w, rep_r, out_r) + ((info_r,) if info_r is not None else ()):
            os.set_blocking(fd, False)
        self._fds = {"req": req_w, "rep": rep_r, "out": out_r}
        if info_r is not None:
            self._fds["info"] = info_r
        self._poll = select.poll()
        self._poll.register(rep_r, select.POLLIN)
        self._poll.register(out_r, select.POLLIN)
        self._rbuf = bytearray()
        self._inner_pid = None
        self._cpu_live = 0.0
        self._cpu_reported = 0.0

        rlimits = {
            "RLIMIT_CPU": [int(math.ceil(L.cpu_s)), int(math.ceil(L.cpu_s)) + 1],
            "RLIMIT_AS": [L.memory_bytes, L.memory_bytes],
            "RLIMIT_NOFILE": [L.open_files, L.open_files],
            "RLIMIT_FSIZE": [L.file_bytes, L.file_bytes],
            "RLIMIT_CORE": [0, 0],
        }
        if self.mode == "bwrap" or self._as_root:
            rlimits["RLIMIT_NPROC"] = [L.processes, L.processes]
        read_roots = [sub_dir] + list(rt.site_packages)
        self._config = {
            "v": 1,
            "rlimits": rlimits,
            "uid": self._uid,
            "gid": self._uid,
            "no_new_privs": True,
            "seccomp": self.seccomp,
            "pdeathsig": self.mode == "rlimits",
            "parent_pid": os.getpid() if self.mode == "rlimits" else None,
            "sys_path": list(rt.site_packages),
            "submission_dir": sub_dir,
            "module_file": os.path.join(sub_dir, self._main),
            "module_name": self._module_name(),
            "cwd": scratch,
            "seed": self.seed,
            "max_message": L.message_bytes,
            "max_items": L.max_items,
            "blocked_modules": [_PACKAGE_NAME],
            "audit": {
                "enabled": self.audit_hook,
                "read": read_roots,
                "read_files": [child_path],
                "write": [scratch],
                "deny": hidden,
            },
        }

    def _module_name(self) -> str:
        stem = Path(self._main).stem
        if not stem.isidentifier() or stem in sys.stdlib_module_names or stem in (
                _PACKAGE_NAME, "numpy", "json", "random", "math") or stem.startswith("_"):
            return "submission_" + "".join(c if c.isalnum() else "_" for c in stem)
        return stem

    def _startup(self) -> dict | CallResult:
        self._seq += 1
        body = json.dumps(self._config, separators=(",", ":")).encode()
        try:
            reply = self._roundtrip(_HEADER.pack(len(body)) + body, None,
                                    time.monotonic() + self.limits.startup_wall_s)
        except _Death as d:
            return CallResult(False, None, str(d), "crashed")
        except _Protocol as p:
            return CallResult(False, None, str(p), "bad_output")
        if reply is None:
            return CallResult(False, None, f"no answer within {_secs(self.limits.startup_wall_s)}",
                              "timeout")
        if reply.get("status") != "started":
            return CallResult(False, None, f"unexpected first message {str(reply)[:100]}", "bad_output")
        self._child_uid = reply.get("uid") if isinstance(reply.get("uid"), int) else None
        self._child_notes = [str(n) for n in reply.get("notes", [])][:5] if isinstance(
            reply.get("notes"), list) else []
        if self._uid is not None and self._child_uid != self._uid:
            return CallResult(False, None, f"the child did not switch to uid {self._uid}", "crashed")
        if "info" in self._fds:
            self._read_info()
        return reply

    def _read_info(self) -> None:
        fd = self._fds.get("info")
        if fd is None:
            return
        data = b""
        deadline = time.monotonic() + 1.0
        while time.monotonic() < deadline:
            try:
                chunk = os.read(fd, 65536)
            except BlockingIOError:
                if b"}" in data:
                    break
                time.sleep(0.001)
                continue
            except OSError:
                break
            if not chunk:
                break
            data += chunk
        try:
            self._inner_pid = int(json.loads(data.decode())["child-pid"])
        except (ValueError, KeyError, TypeError):
            self._inner_pid = None
        os.close(fd)
        del self._fds["info"]

    # ------------------------------------------------------------------ requests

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
            if self.restart and self._import_result is not None and self._import_result.ok:
                self._restarts += 1
                self._generation += 1
                self._stopped = None
                r = self._relaunch()
                if not r.ok:
                    return replace(r, label=label,
                                   error=f"restarting the submission failed: {r.error}")
                if handle is not None:
                    return CallResult(False, None, f"cannot call {label}: the {handle.class_name} "
                                      "object was lost when the submission was restarted",
                                      "crashed", None, "", label)
            else:
                s = self._stopped
                return CallResult(False, None, f"the submission was stopped earlier: {s.error}",
                                  s.kind, None, "", label)
        remaining = self.limits.total_wall_s - self._wall_used
        t = self.limits.call_wall_s if timeout is None else float(timeout)
        if remaining <= 0:
            r = CallResult(False, None, f"{label} was not called: the submission used up its total "
                           f"time budget of {_secs(self.limits.total_wall_s)}", "timeout", None, "", label)
            self._stop(r)
            return r
        budget_cut = remaining < t
        t = min(t, remaining)
        if count:
            self._calls += 1
        self._seq += 1
        req["id"] = self._seq
        try:
            body = json.dumps(req, separators=(",", ":"), allow_nan=True).encode()
        except (TypeError, ValueError) as e:
            raise TypeError(f"arguments for {label} are not JSON-serialisable: {e}") from None
        out_start = self._out_total
        t0 = time.monotonic()
        try:
            reply = self._roundtrip(_HEADER.pack(len(body)) + body, self._seq, t0 + t)
            failure = None
        except _Death as d:
            reply, failure = None, ("death", str(d))
        except _Protocol as p:
            reply, failure = None, ("protocol", str(p))
        except _OutputLimit:
            reply, failure = None, ("output", "")
        finally:
            self._wall_used += time.monotonic() - t0
        tail = self._tail_since(out_start)
        if failure is None and reply is None:
            if budget_cut:
                msg = (f"{label} did not return: the submission used up its total time budget of "
                       f"{_secs(self.limits.total_wall_s)}")
            elif is_import:
                msg = f"{label[len('importing '):]} did not finish importing within {_secs(t)}"
            else:
                msg = f"{label} did not return within {_secs(t)}"
            r = CallResult(False, None, msg, "timeout", None, tail, label)
            self._stop(r)
            return r
        if failure is not None:
            what, detail = failure
            if what == "output":
                r = CallResult(False, None, f"{label} printed more than {_mib(self.limits.output_bytes)} "
                               "of output; the submission was stopped", "output_limit", None, tail, label)
            elif what == "protocol":
                r = CallResult(False, None, f"{label}: {detail}", "bad_output", None, tail, label)
            else:
                r = self._death_result(label, tail, is_import)
            self._stop(r)
            return r
        assert reply is not None
        return self._from_reply(reply, label, tail, missing_name, is_import, handle)

    def _relaunch(self) -> CallResult:
        self._spawn()
        started = self._startup()
        if isinstance(started, CallResult):
            self._terminate()
            raise SandboxError(f"the sandbox did not restart ({started.error})")
        r = self._request({"op": "import"}, label=self._label_import(),
                          timeout=self.limits.import_timeout_s, missing_name="", count=False,
                          is_import=True)
        if not r.ok and self._proc is not None:
            self._stop(r)
        return r

    def _from_reply(self, reply: dict, label: str, tail: str, missing_name: str, is_import: bool,
                    handle: ObjectHandle | None) -> CallResult:
        cpu = reply.get("cpu")
        if isinstance(cpu, (int, float)) and math.isfinite(cpu):
            self._cpu_reported = float(cpu)
        status = reply.get("status")
        if status == "ok":
            return CallResult(True, reply.get("value"), None, "ok", None, tail, label)
        line = reply.get("line") if isinstance(reply.get("line"), int) else None
        func = _one_line(reply["function"], 80) if isinstance(reply.get("function"), str) else None
        fname = _one_line(reply.get("file") or self._main, 80)
        where = f" ({fname}, line {line})" if line is not None else ""
        if status == "exit":
            code = reply.get("code")
            shown = "" if code is None else _one_line(repr(code) if isinstance(code, str) else code, 60)
            r = CallResult(False, None, f"{label} called sys.exit({shown}){where}; a submission must "
                           "return a value, not exit", "crashed", line, tail, label, func)
            self._stop(r)
            return r
        if status != "error":
            r = CallResult(False, None, f"{label}: the submission sent an unexpected reply", "bad_output",
                           None, tail, label)
            self._stop(r)
            return r
        kind = reply.get("kind")
        if kind == "missing":
            what = reply.get("what")
            if what == "method" and handle is not None:
                msg = f"{label} is missing: the {handle.class_name} object has no method {missing_name}"
            elif what == "handle" and handle is not None:
                msg = f"cannot call {label}: the {handle.class_name} object no longer exists"
            elif what == "not_callable":
                t = _one_line(reply.get("type", "value"), 60)
                if handle is not None:
                    msg = f"{label} is not a method (it is {_article(t)})"
                else:
                    msg = f"{missing_name} in {self._main} is {_article(t)}, not a function or class"
            else:
                msg = f"{missing_name} is missing from {self._main}"
            return CallResult(False, None, msg, "missing", None, tail, label)
        if kind == "exception":
            etype = _one_line(reply.get("type", "Exception"), 80)
            emsg = _one_line(reply.get("message", ""), 300)
            text = f"{etype}: {emsg}" if emsg else etype
            if is_import and etype in ("SyntaxError", "IndentationError", "TabError"):
                if where and text.endswith(where.strip()):  # str(SyntaxError) names the place already
                    where = ""
                msg = f"{self._main} could not be compiled: {text}{where}"
            else:
                msg = f"{label} raised {text}{where}"
            return CallResult(False, None, msg, "exception", line, tail, label, func)
        if kind == "memory":
            r = CallResult(False, None, f"{label} ran out of memory (the limit is "
                           f"{_mib(self.limits.memory_bytes)}){where}", "memory", line, tail, label,
                           func)
            self._stop(r)
            return r
        if kind == "bad_output":
            desc = _one_line(reply.get("returned", "a value"), 120)
            why = reply.get("why")
            if why == "size":
                extra = f"; the grader accepts at most {self.limits.max_items} values"
            elif why == "bytes":
                extra = f"; a reply may be at most {_mib(self.limits.message_bytes)}"
            elif why == "depth":
                extra = "; return flat lists or dicts"
            elif why == "protocol":
                r = CallResult(False, None, f"{label}: the submission's process misbehaved", "bad_output",
                               None, tail, label)
                self._stop(r)
                return r
            else:
                extra = ("; the grader accepts numbers, strings, None, lists, tuples, dicts and "
                         "numpy arrays")
            return CallResult(False, None, f"{label} returned {desc}{extra}", "bad_output", None,
                              tail, label)
        r = CallResult(False, None, f"{label}: the submission sent an unexpected reply", "bad_output",
                       None, tail, label)
        self._stop(r)
        return r

    # ------------------------------------------------------------------ the pipe loop

    def _roundtrip(self, data: bytes, seq: int | None, deadline: float) -> dict | None:
        """Send ``data`` and wait for the reply to ``seq`` (None: the start-up message).

        Returns the reply, None on timeout; raises _Death, _Protocol or _OutputLimit.
        """
        fds = self._fds
        req_fd, rep_fd, out_fd = fds["req"], fds["rep"], fds["out"]
        pending = memoryview(data)
        poll = self._poll
        registered_out = False
        try:
            k = os.write(req_fd, pending)
            pending = pending[k:]
        except BlockingIOError:
            pass
        except (BrokenPipeError, OSError):
            pending = pending[:0]
            raise _Death(self._wait_dead())
        if pending:
            poll.register(req_fd, select.POLLOUT)
            registered_out = True
        try:
            while True:
                msg = self._parse_reply(seq)
                if msg is not None:
                    return msg
                left = deadline - time.monotonic()
                if left <= 0:
                    return None
                events = poll.poll(min(left, 0.25) * 1000.0)
                if not events:
                    if self._proc is not None and self._proc.poll() is not None:
                        self._drain_reply()
                        msg = self._parse_reply(seq)
                        if msg is not None:
                            return msg
                        raise _Death(self._wait_dead())
                    continue
                for fd, ev in events:
                    if fd == out_fd:
                        self._drain_output()
                    elif fd == rep_fd:
                        if not self._drain_reply():
                            msg = self._parse_reply(seq)
                            if msg is not None:
                                return msg
                            raise _Death(self._wait_dead())
                    elif fd == req_fd:
                        if ev & (select.POLLERR | select.POLLHUP):
                            raise _Death(self._wait_dead())
                        try:
                            k = os.write(req_fd, pending)
                            pending = pending[k:]
                        except BlockingIOError:
                            pass
                        except OSError:
                            raise _Death(self._wait_dead())
                        if not pending:
                            poll.unregister(req_fd)
                            registered_out = False
        finally:
            if registered_out:
                try:
                    poll.unregister(req_fd)
                except (KeyError, ValueError):
                    pass

    def _drain_reply(self) -> bool:
        """Read what the reply pipe holds; False at end of file."""
        fd = self._fds["rep"]
        cap = self.limits.message_bytes + _HEADER.size
        while True:
            try:
                chunk = os.read(fd, 1 << 20)
            except BlockingIOError:
                return True
            except OSError:
                return False
            if not chunk:
                return False
            self._rbuf += chunk
            if len(self._rbuf) >= _HEADER.size:
                (n,) = _HEADER.unpack_from(self._rbuf)
                if n > self.limits.message_bytes:
                    raise _Protocol(f"the submission's process sent a message of {n} bytes, over the "
                                    f"{_mib(self.limits.message_bytes)} limit")
            if len(self._rbuf) > 2 * cap:
                raise _Protocol("the submission's process flooded the reply pipe")

    def _parse_reply(self, seq: int | None) -> dict | None:
        buf = self._rbuf
        if len(buf) < _HEADER.size:
            return None
        (n,) = _HEADER.unpack_from(buf)
        if n > self.limits.message_bytes:
            raise _Protocol(f"the submission's process sent a message of {n} bytes, over the "
                            f"{_mib(self.limits.message_bytes)} limit")
        if len(buf) < _HEADER.size + n:
            return None
        body = bytes(buf[_HEADER.size:_HEADER.size + n])
        del buf[:_HEADER.size + n]
        try:
            msg = json.loads(body.decode("utf-8"))
        except (ValueError, RecursionError, UnicodeDecodeError):
            raise _Protocol("the submission's process sent a malformed message") from None
        if not isinstance(msg, dict):
            raise _Protocol("the submission's process sent a malformed message")
        if seq is not None and msg.get("id") != seq:
            raise _Protocol("the submission's process sent a reply that does not belong to this call "
                            "(the protocol pipe was tampered with)")
        if buf:
            raise _Protocol("the submission's process sent more than one reply")
        return msg

    def _drain_output(self, limit_bytes: int = 4 << 20) -> None:
        fd = self._fds.get("out")
        if fd is None:
            return
        got = 0
        while got < limit_bytes:
            try:
                chunk = os.read(fd, 1 << 16)
            except BlockingIOError:
                break
            except OSError:
                break
            if not chunk:
                try:
                    self._poll.unregister(fd)
                except (KeyError, ValueError):
                    pass
                break
            got += len(chunk)
            self._out_total += len(chunk)
            self._out_tail += chunk
            if len(self._out_tail) > _TAIL_BYTES:
                del self._out_tail[:-_TAIL_BYTES]
            if self._out_total > self.limits.output_bytes:
                raise _OutputLimit()

    def _tail_since(self, start: int) -> str:
        n = min(self._out_total - start, len(self._out_tail), _CALL_TAIL_BYTES)
        if n <= 0:
            return ""
        return bytes(self._out_tail[-n:]).decode("utf-8", "replace")

    def _wait_dead(self) -> str:
        """The process closed its pipe or exited: collect its exit status (description)."""
        proc = self._proc
        if proc is None:
            return "gone"
        try:
            proc.wait(timeout=1.0)
        except subprocess.TimeoutExpired:
            return "closed its connection to the grader"
        try:
            self._drain_output()
        except _OutputLimit:
            pass
        return "exited"

    def _death_result(self, label: str, tail: str, is_import: bool) -> CallResult:
        proc = self._proc
        rc = proc.poll() if proc is not None else None
        during = f"while {label}" if is_import else f"during {label}"
        if rc is None:
            return CallResult(False, None, f"the submission's process closed its connection to the grader "
                              f"{during}", "crashed", None, tail, label)
        sig = None
        if rc < 0:
            sig = -rc
        elif self.mode == "bwrap" and 128 < rc < 128 + 65:
            sig = rc - 128
        if sig == signal.SIGXCPU:
            return CallResult(False, None, f"the submission used up its CPU-time limit of "
                              f"{_secs(self.limits.cpu_s)} {during}", "timeout", None, tail, label)
        if sig is not None:
            extra = " (a segmentation fault)" if sig == signal.SIGSEGV else ""
            if sig == signal.SIGXFSZ:
                extra = f" (it wrote a file larger than {_mib(self.limits.file_bytes)})"
            desc = f"killed by {_signal_name(sig)}{extra}"
        elif rc == _BOOTSTRAP_BROKEN:
            desc = (f"exit status {rc}: the grader's bootstrap in the submission's process failed, "
                    "most likely because the submission changed the Python runtime it shares")
        else:
            desc = f"exit status {rc}: it called sys.exit or os._exit"
        return CallResult(False, None, f"the submission's process ended {during} ({desc})", "crashed",
                          None, tail, label)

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
        table = _proc_table()
        pids = _descendants(table, proc.pid) | {proc.pid}
        total = sum(table[p][3] for p in pids if p in table)
        self._cpu_live = max(total, self._cpu_reported)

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
            if self.mode == "bwrap":
                self._kill_bwrap(proc)
            else:
                self._kill_fallback(proc)
        finally:
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:  # pragma: no cover - should not happen
                try:
                    proc.kill()
                    proc.wait(timeout=10)
                except (OSError, subprocess.TimeoutExpired):
                    pass
            try:
                self._drain_output()
            except (_OutputLimit, OSError, KeyError):
                pass
            for fd in self._fds.values():
                try:
                    os.close(fd)
                except OSError:
                    pass
            self._fds = {}
            self._poll = None
            self._proc = None

    def _kill_bwrap(self, proc: subprocess.Popen[bytes]) -> None:
        inner = self._inner_pid
        killed_inner = False
        if inner is not None:
            # The sandbox's pid 1: when it dies the kernel kills every process
            # of the PID namespace, and bwrap exits once pid 1 has been reaped.
            try:
                with open(f"/proc/{inner}/stat", "rb") as f:
                    data = f.read()
                ppid = int(data[data.rfind(b")") + 2:].split()[1])
                if ppid == proc.pid:
                    os.kill(inner, signal.SIGKILL)
                    killed_inner = True
            except (OSError, ValueError, IndexError):
                pass
        if killed_inner:
            try:
                proc.wait(timeout=5)
                return
            except subprocess.TimeoutExpired:
                pass
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except OSError:
            pass
        if not killed_inner:
            try:
                proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                pass
            _wait_until_gone(self._tag.encode(), 5.0)

    def _kill_fallback(self, proc: subprocess.Popen[bytes]) -> None:
        """Kill the child and everything it started, as far as /proc can tell.

        Without a PID namespace a process that called setsid() escapes killpg,
        and one whose parent died is re-parented to init: so, until a scan finds
        nothing alive, kill the child's descendants, its session and process
        group, and every process whose command line carries the child's tag
        (forked copies of the child keep it).
        """
        try:
            os.killpg(proc.pid, signal.SIGSTOP)
        except OSError:
            pass
        protect = {os.getpid(), os.getppid(), 1}
        tag = self._tag.encode()
        for attempt in range(200):
            table = _proc_table()
            victims = _descendants(table, proc.pid) | {proc.pid}
            for pid, (_, pgrp, sess, _, _) in table.items():
                if sess == proc.pid or pgrp == proc.pid:
                    victims.add(pid)
            for pid in table:
                if pid not in victims and pid not in protect and _cmdline_has(pid, tag):
                    victims.add(pid)
            alive = {p for p in victims - protect if p in table and table[p][4] not in (b"Z", b"X")}
            if not alive:
                break
            for pid in alive:
                try:
                    os.kill(pid, signal.SIGKILL)
                except OSError:
                    pass
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except OSError:
                pass
            time.sleep(0.002 if attempt < 20 else 0.02)
        if self._uid is not None and self._as_root:
            # Every process of the dedicated uid, wherever it went (double fork, setsid).
            try:
                subprocess.run([self._rt.executable, "-S", "-s", "-c",
                                "import os\ntry:\n    os.kill(-1, 9)\nexcept OSError:\n    pass\n"],
                               user=self._uid, group=self._uid, extra_groups=[], env={},
                               stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                               stderr=subprocess.DEVNULL, timeout=10, cwd="/")
            except (OSError, subprocess.SubprocessError):
                pass


class _OutputLimit(Exception):
    pass


def _wait_until_gone(tag: bytes, timeout: float) -> None:
    """Wait until no process has ``tag`` in its command line."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if not any(_cmdline_has(pid, tag) for pid in _proc_table()):
            return
        time.sleep(0.005)


def _article(word: str) -> str:
    return ("an " if word[:1].lower() in "aeiou" else "a ") + word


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
