"""The Python runtime a submission runs on, and its staged copy for the kernel fallback.

Without namespaces the child cannot be shown a private file tree, so the runtime it may read
is *staged*: a folder holding the interpreter, its standard library (tests, IDLE and Tk left
out) and the packages a student may import (:data:`STUDENT_PACKAGES`), each file hard-linked
(copied when a link is not possible). Landlock then allows reading that folder only, and the
dedicated uid can read it even when the original lives under a home folder of mode 0700 (as
pyenv's does). The grader's own package, the labs' references and the hidden courses are never
in it. The staged copy is built once per interpreter and reused (it is read-only to everyone
but its owner).
"""

from __future__ import annotations

import contextlib
import fcntl
import glob
import hashlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

__all__ = ["Runtime", "StagedRuntime", "runtime", "stage_runtime", "under", "STUDENT_PACKAGES"]

STUDENT_PACKAGES = ("numpy",)
"""Packages from site-packages a submission may import (with their bundled libraries)."""

_SKIP_STDLIB = {"site-packages", "dist-packages", "test", "tests", "idlelib", "tkinter", "turtledemo",
                "ensurepip", "lib2to3", "__phello__"}
_FORMAT = 1  # bump when the layout of a staged runtime changes


def under(path: str, root: str) -> bool:
    path = os.path.normpath(path)
    root = os.path.normpath(root)
    return path == root or path.startswith(root.rstrip(os.sep) + os.sep)


@dataclass(frozen=True)
class Runtime:
    executable: str
    stdlib: tuple[str, ...]
    site_packages: tuple[str, ...]
    base_prefix: str
    version: tuple[int, int]


_RUNTIMES: dict[str, Runtime] = {}


class RuntimeError_(Exception):
    """The interpreter could not be inspected or staged (the caller turns it into a SandboxError)."""


def runtime(python: str | os.PathLike[str] | None) -> Runtime:
    """The interpreter the child runs on, its stdlib folders and site-packages."""
    if python is None:
        exe = os.path.realpath(sys.executable)
        if sys.prefix != sys.base_prefix and under(exe, sys.prefix):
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
        raise RuntimeError_(f"cannot run the Python interpreter {exe}: {e}") from e
    here = os.path.dirname(os.path.realpath(__file__))
    stdlib = tuple(p for p in bare["path"] if p and os.path.realpath(p) != here and os.path.exists(p))
    rt = Runtime(
        executable=exe,
        stdlib=stdlib,
        site_packages=tuple(os.path.realpath(p) for p in site_dirs if os.path.isdir(p)),
        base_prefix=os.path.realpath(bare["base_prefix"]),
        version=(int(bare["version"][0]), int(bare["version"][1])),
    )
    _RUNTIMES[key] = rt
    return rt


@dataclass(frozen=True)
class StagedRuntime:
    """A runtime copied where a dedicated uid (and Landlock) may read it."""

    root: str
    executable: str
    site: str
    library_path: str
    """For LD_LIBRARY_PATH: an interpreter linked to libpython by an absolute RUNPATH finds the
    staged copy first."""


_STAGED: dict[str, StagedRuntime] = {}


def stage_runtime(rt: Runtime) -> StagedRuntime:
    """The staged copy of ``rt`` (built on first use, then reused across processes)."""
    ver = "%d.%d" % rt.version
    stdlib_main = next((p for p in rt.stdlib if os.path.isfile(os.path.join(p, "os.py"))), None)
    if stdlib_main is None:
        raise RuntimeError_(f"cannot find the standard library of {rt.executable}")
    packages = [os.path.join(site, name) for site in rt.site_packages for name in sorted(os.listdir(site))
                if name.split(".")[0] in STUDENT_PACKAGES and not name.endswith((".dist-info", ".egg-info"))]
    identity = [_FORMAT, rt.executable, os.stat(rt.executable).st_mtime_ns, stdlib_main,
                os.stat(stdlib_main).st_mtime_ns] + [[p, os.stat(p).st_mtime_ns] for p in packages]
    key = hashlib.sha256(json.dumps(identity).encode()).hexdigest()[:16]
    if key in _STAGED:
        return _STAGED[key]
    root = os.path.join(tempfile.gettempdir(), f"sandbox-runtime-{os.geteuid()}-{key}")
    staged = StagedRuntime(root=root, executable=os.path.join(root, "bin", f"python{ver}"),
                           site=os.path.join(root, "site"), library_path=os.path.join(root, "lib"))
    if not _usable(root):
        with _build_lock(root):  # graders starting side by side: one builds, the others wait and reuse
            if not _usable(root):
                _build_runtime(rt, root, key, ver, stdlib_main, packages)
    _STAGED[key] = staged
    return staged


@contextlib.contextmanager
def _build_lock(root: str):
    """An exclusive lock beside ``root`` while it is checked and built: without it a second grader
    could remove a copy the first one's submissions already run from."""
    fd = os.open(root + ".lock", os.O_CREAT | os.O_RDWR | os.O_NOFOLLOW, 0o600)
    try:
        if os.fstat(fd).st_uid != os.geteuid():
            raise RuntimeError_(f"cannot stage the Python runtime: {root}.lock belongs to another user")
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)


def _build_runtime(rt: Runtime, root: str, key: str, ver: str, stdlib_main: str, packages: list[str]) -> None:
    """Build the staged copy in a private folder and move it into place whole."""
    build = tempfile.mkdtemp(prefix=f".sandbox-runtime-{key}-", dir=tempfile.gettempdir())
    try:
        os.chmod(build, 0o755)
        _link_tree_file(rt.executable, os.path.join(build, "bin", f"python{ver}"))
        for lib in glob.glob(os.path.join(rt.base_prefix, "lib", f"libpython{ver}*.so*")):
            _link_tree_file(lib, os.path.join(build, "lib", os.path.basename(lib)))
        _link_tree(stdlib_main, os.path.join(build, "lib", f"python{ver}"), top_skip=_SKIP_STDLIB)
        os.makedirs(os.path.join(build, "site"), mode=0o755, exist_ok=True)
        for p in packages:
            dest = os.path.join(build, "site", os.path.basename(p))
            if os.path.isdir(p):
                _link_tree(p, dest, top_skip=set())
            else:
                _link_tree_file(p, dest)
        Path(build, "COMPLETE").write_text("staged by the sandbox grader\n")
        if os.path.isdir(root):  # a stale or foreign copy: replace it
            shutil.rmtree(root, ignore_errors=True)
        try:
            os.rename(build, root)
        except OSError:
            if not _usable(root):  # another grader won the race and made it: use theirs
                raise
    except OSError as e:
        raise RuntimeError_(f"cannot stage the Python runtime in {root}: {e}") from e
    finally:
        shutil.rmtree(build, ignore_errors=True)


def _usable(root: str) -> bool:
    """A complete staged copy that only this user could have written."""
    try:
        st = os.lstat(root)
        return (os.path.isdir(root) and not os.path.islink(root) and st.st_uid == os.geteuid()
                and not st.st_mode & 0o022 and os.path.isfile(os.path.join(root, "COMPLETE")))
    except OSError:
        return False


def _link_tree_file(src: str, dest: str) -> None:
    os.makedirs(os.path.dirname(dest), mode=0o755, exist_ok=True)
    st = os.stat(src)
    if st.st_mode & 0o004:  # others may read the original: a hard link shares it as it is
        try:
            os.link(src, dest, follow_symlinks=True)
            return
        except OSError:
            pass
    shutil.copy2(src, dest)
    os.chmod(dest, 0o755 if st.st_mode & 0o111 else 0o644)


def _link_tree(src: str, dest: str, top_skip: set[str]) -> None:
    for dirpath, dirnames, filenames in os.walk(src):
        rel = os.path.relpath(dirpath, src)
        if rel == ".":
            dirnames[:] = [d for d in dirnames if d not in top_skip]
        dirnames[:] = [d for d in dirnames if not os.path.islink(os.path.join(dirpath, d))]
        target = os.path.normpath(os.path.join(dest, rel))
        os.makedirs(target, mode=0o755, exist_ok=True)
        os.chmod(target, 0o755)
        for fn in filenames:
            sp = os.path.join(dirpath, fn)
            if os.path.islink(sp) or not os.path.isfile(sp):
                continue
            _link_tree_file(sp, os.path.join(target, fn))
