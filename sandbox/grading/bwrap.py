"""The bubblewrap boundary: new mount/pid/net/ipc/uts namespaces around the submission.

The child sees a read-only root holding only ``/usr``, the Python runtime, its site-packages
(the grader's package and the forbidden folders hidden under empty tmpfs mounts), the
submission (a private copy, read-only) and the bootstrap; ``/tmp`` is a small tmpfs scratch
folder and the working directory. When the grader runs as root the child switches to a
dedicated unprivileged uid after start-up (capability bounding set emptied, ``no_new_privs``):
a user namespace alone would leave it host root, for which ``RLIMIT_NPROC`` is not enforced.
The PID namespace with ``--die-with-parent`` means that killing the sandbox kills every process
in it, a grandchild that called ``setsid()`` included.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import tempfile
import time
from pathlib import Path
from typing import Any, Iterable

from ..contracts import one_line
from .launcher import Launcher, LaunchError, boundaries_off, next_sandbox_uid
from .limits import Limits, mib
from .proctable import wait_until_gone
from .runtime import Runtime, runtime, under

__all__ = ["BubblewrapLauncher", "bwrap_status", "bwrap_argv"]

_STATUS: dict[str, tuple[bool, str]] = {}


def _version(bwrap: str) -> str:
    try:
        out = subprocess.run([bwrap, "--version"], capture_output=True, text=True, timeout=10).stdout
        return out.strip().split()[-1] if out.strip() else "?"
    except (OSError, subprocess.SubprocessError):
        return "?"


def bwrap_status(python: str | os.PathLike[str] | None = None) -> tuple[bool, str]:
    """``(usable, detail)``: whether bubblewrap can run the child's interpreter here.

    The answer comes from actually running ``python -S -c pass`` inside a sandbox built like
    the real one, and is cached per interpreter and ``bwrap`` found on PATH.
    """
    if "bwrap" in boundaries_off():
        return False, "bubblewrap switched off (SANDBOX_ISOLATION_OFF)"
    rt = runtime(python)
    bwrap = shutil.which("bwrap")
    key = f"{rt.executable}|{bwrap}"
    if key in _STATUS:
        return _STATUS[key]
    if bwrap is None:
        res = (False, "bubblewrap not installed")
    else:
        stage = Path(tempfile.mkdtemp(prefix="sandbox-probe-"))
        try:
            (stage / "submission").mkdir()
            (stage / "_child.py").write_text("")
            argv = bwrap_argv(bwrap, rt, stage, scratch_bytes=1 << 20, hidden=(), info_fd=None,
                              as_root=os.geteuid() == 0)
            argv += [rt.executable, "-S", "-c", "pass"]
            r = subprocess.run(argv, capture_output=True, text=True, timeout=30,
                               env={"PATH": "/usr/bin:/bin"}, stdin=subprocess.DEVNULL)
            if r.returncode == 0:
                res = (True, f"bubblewrap {_version(bwrap)}")
            else:
                res = (False, f"bubblewrap failed here ({one_line(r.stderr or r.stdout, 200) or r.returncode})")
        except (OSError, subprocess.SubprocessError) as e:
            res = (False, f"bubblewrap failed here ({e})")
        finally:
            shutil.rmtree(stage, ignore_errors=True)
    _STATUS[key] = res
    return res


def _bind_roots(rt: Runtime) -> list[str]:
    """Host folders to bind read-only: /usr, the Python prefix, its site-packages."""
    wanted = ["/usr", rt.base_prefix, os.path.dirname(rt.executable)]
    for p in rt.stdlib:
        wanted.append(p if os.path.isdir(p) else os.path.dirname(p))
    wanted.extend(rt.site_packages)
    roots: list[str] = []
    for p in sorted({os.path.realpath(w) for w in wanted if w}, key=len):
        if p in ("/", "") or any(under(p, r) for r in roots):
            continue
        if os.path.isdir(p):
            roots.append(p)
    return roots


def bwrap_argv(bwrap: str, rt: Runtime, stage: Path, *, scratch_bytes: int,
               hidden: Iterable[str], info_fd: int | None, as_root: bool) -> list[str]:
    a = [bwrap, "--die-with-parent", "--new-session", "--unshare-pid", "--unshare-net",
         "--unshare-ipc", "--unshare-uts", "--unshare-cgroup-try", "--hostname", "sandbox"]
    if as_root:
        # No user namespace: it would keep the child host root (RLIMIT_NPROC not enforced).
        # The bootstrap switches to the sandbox uid itself, with these three capabilities,
        # and then has none.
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
    # bwrap would create the mount points' parents 0700, unreadable once the child is no
    # longer root: create them 0755 first.
    parents: set[str] = set()
    for r in [*roots, "/submission", "/bootstrap/_child.py"]:
        p = os.path.dirname(r)
        while p not in ("/", ""):
            parents.add(p)
            p = os.path.dirname(p)
    for p in sorted(parents, key=lambda q: (q.count("/"), q)):
        if not any(under(p, r) for r in roots):
            a += ["--perms", "0755", "--dir", p]
    for r in roots:
        if r != "/usr":
            a += ["--ro-bind", r, r]
    for h in hidden:
        if any(under(h, r) for r in roots) and os.path.isdir(h):
            a += ["--tmpfs", h, "--remount-ro", h]
    a += ["--ro-bind", str(stage / "submission"), "/submission",
          "--ro-bind", str(stage / "_child.py"), "/bootstrap/_child.py",
          "--chdir", "/tmp", "--remount-ro", "/"]
    if info_fd is not None:
        a += ["--info-fd", str(info_fd)]
    a += ["--"]
    return a


class BubblewrapLauncher(Launcher):
    name = "bwrap"

    def __init__(self, rt: Runtime, limits: Limits, hidden: list[str], python: Any = None,
                 uid: int | None = None) -> None:
        super().__init__(rt, limits, hidden)
        usable, detail = bwrap_status(python)
        if not usable:
            raise LaunchError(detail)
        self.bwrap = shutil.which("bwrap") or "bwrap"
        self.detail = detail
        if self.as_root:
            self.uid = uid if uid is not None else next_sandbox_uid()
        self._info: int | None = None
        self.inner_pid: int | None = None

    @property
    def stage_owner(self) -> int | None:
        return None  # bwrap (root) reads the stage; the child sees only its bind mounts

    def paths(self, stage: Any) -> tuple[str, str, str]:
        return "/bootstrap/_child.py", "/submission", "/tmp"

    def spawn(self, stage, python_args, child_fds, out_w, popen):
        info_r, info_w = os.pipe()
        self._info = info_r
        self.inner_pid = None
        argv = bwrap_argv(self.bwrap, self.rt, stage.path, scratch_bytes=self.limits.scratch_bytes,
                          hidden=self.hidden, info_fd=info_w, as_root=self.as_root)
        try:
            return popen(argv + python_args, pass_fds=child_fds + [info_w], cwd="/")
        except BaseException:
            os.close(info_r)
            self._info = None
            raise
        finally:
            os.close(info_w)

    def config(self, stage: Any) -> dict[str, Any]:
        return {"uid": self.uid, "gid": self.uid, "pdeathsig": False, "parent_pid": None,
                "landlock": None}

    def after_start(self) -> None:
        fd, self._info = self._info, None
        if fd is None:
            return
        os.set_blocking(fd, False)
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
            self.inner_pid = int(json.loads(data.decode())["child-pid"])
        except (ValueError, KeyError, TypeError):
            self.inner_pid = None
        os.close(fd)

    def kill(self, proc: subprocess.Popen[bytes], tag: bytes) -> None:
        if self._info is not None:
            os.close(self._info)
            self._info = None
        inner = self.inner_pid
        killed_inner = False
        if inner is not None:
            # The sandbox's pid 1: when it dies the kernel kills every process of the PID
            # namespace, and bwrap exits once pid 1 has been reaped.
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
            wait_until_gone(tag, 5.0)

    def exit_signal(self, rc: int) -> int | None:
        if rc < 0:
            return -rc
        return rc - 128 if 128 < rc < 128 + 65 else None  # bwrap passes the child's signal on so

    def describe(self, hook: str, notes: list[str]) -> str:
        L = self.limits
        if self.as_root:
            # the uid is left out: it differs at every grading, and the report must not
            who = ("runs as unprivileged uid (a dedicated one) with all capabilities dropped "
                   "(empty bounding set, no_new_privs)")
        else:
            who = "runs in a user namespace as the grader's uid with no capabilities"
        return (f"{self.detail} (new mount/pid/net/ipc/uts namespaces, read-only root holding only "
                f"/usr, the Python runtime, its site-packages and the submission, scratch tmpfs of "
                f"{mib(L.scratch_bytes)} at /tmp, {who}, die-with-parent) + {hook}")

