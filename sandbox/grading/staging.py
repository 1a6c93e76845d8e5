"""Each submission's private staging folder, and their removal even when the grader is killed.

A staging folder holds a copy of the submission (read-only to it), the child's bootstrap and a
scratch folder. It is mode 0700 and belongs to the submission's own uid when the grader can
give it one, so that no other submission (another uid) can enter it. Under the kernel
fallback the scratch folder is a tmpfs of its own when the grader may mount one (size and
file count limited, so filling it cannot starve anyone else).

All staging folders of one grader process live in one folder, ``sandbox-grading-<euid>/<pid>-
<start time>-<random>``, watched by a small *reaper* process in its own session: when the grader
exits, however it dies, the reaper's pipe reaches end of file and it unmounts and removes that
folder. A folder whose grader and reaper are both gone (killed together) is removed by the
next grader that starts (:func:`clean_stale`).
"""

from __future__ import annotations

import ctypes
import os
import secrets
import shutil
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

from .proctable import start_time

__all__ = ["Stage", "find_main", "clean_stale", "grader_folder", "unmount_under"]

_CHILD_FILE = Path(__file__).with_name("_child.py")
_MAX_FILES, _MAX_BYTES = 2000, 50 << 20

_REAPER = r"""
import os, sys, shutil, ctypes
folder = sys.argv[1]
try:
    while os.read(0, 4096):
        pass
except OSError:
    pass
try:
    libc = ctypes.CDLL(None, use_errno=True)
    with open("/proc/self/mountinfo") as f:
        points = [l.split()[4].replace("\\040", " ") for l in f]
    for p in sorted(points, key=len, reverse=True):
        if p == folder or p.startswith(folder + "/"):
            libc.umount2(p.encode(), 2)
except Exception:
    pass
shutil.rmtree(folder, ignore_errors=True)
"""

_grader_dir: str | None = None
_grader_pid: int | None = None  # a forked copy of this process makes a folder (and reaper) of its own
_reaper_fd: int | None = None


def _base() -> str:
    return os.path.join(tempfile.gettempdir(), f"sandbox-grading-{os.geteuid()}")


def grader_folder() -> str:
    """This process's folder of staging folders (made, with its reaper, on first use)."""
    global _grader_dir, _grader_pid, _reaper_fd
    if _grader_dir is not None and _grader_pid == os.getpid() and os.path.isdir(_grader_dir):
        return _grader_dir
    base = _base()
    os.makedirs(base, mode=0o711, exist_ok=True)
    st = os.lstat(base)
    if st.st_uid != os.geteuid() or st.st_mode & 0o022 or not os.path.isdir(base) or os.path.islink(base):
        raise OSError(f"{base} is not a folder that only this user can change")
    os.chmod(base, 0o711)
    clean_stale()
    folder = os.path.join(base, f"{os.getpid()}-{start_time(os.getpid())}-{secrets.token_hex(4)}")
    os.mkdir(folder, 0o711)
    os.chmod(folder, 0o711)  # the submissions' uids must pass through to their own 0700 folders
    r, w = os.pipe()
    try:
        os.posix_spawn(sys.executable, [sys.executable, "-S", "-s", "-c", _REAPER, folder],
                       {"PATH": "/usr/bin:/bin"}, file_actions=[(os.POSIX_SPAWN_DUP2, r, 0)],
                       setsid=True)
    finally:
        os.close(r)
    _grader_dir, _grader_pid, _reaper_fd = folder, os.getpid(), w  # w stays open (close-on-exec) as long as this process lives
    return folder


def clean_stale() -> None:
    """Remove the staging folders of graders that are gone (and their reapers with them)."""
    base = _base()
    try:
        names = os.listdir(base)
    except OSError:
        return
    for name in names:
        pid_s, _, rest = name.partition("-")
        started = rest.partition("-")[0]
        if not pid_s.isdigit() or (str(start_time(int(pid_s))) == started):
            continue  # a grader that is still running
        folder = os.path.join(base, name)
        unmount_under(folder)
        shutil.rmtree(folder, ignore_errors=True)


def unmount_under(folder: str) -> None:
    """Detach every mount at or below ``folder`` (a scratch tmpfs), deepest first."""
    try:
        with open("/proc/self/mountinfo") as f:
            points = [line.split()[4].replace("\\040", " ") for line in f]
    except OSError:
        return
    folder = os.path.realpath(folder)
    mine = [p for p in points if p == folder or p.startswith(folder + "/")]
    if not mine:
        return
    libc = ctypes.CDLL(None, use_errno=True)
    for p in sorted(mine, key=len, reverse=True):
        libc.umount2(os.fsencode(p), 2)  # MNT_DETACH


def find_main(src: Path, main: str | None) -> tuple[Path, str, str | None]:
    """(folder, main file name, why it cannot be run or None) for a file or folder submission."""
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


@dataclass
class Stage:
    """One submission's staging folder: ``submission/``, ``scratch/``, ``_child.py``."""

    path: Path
    owner: int | None
    tmpfs: bool = False

    @property
    def submission(self) -> Path:
        return self.path / "submission"

    @property
    def scratch(self) -> Path:
        return self.path / "scratch"

    @property
    def child_file(self) -> Path:
        return self.path / "_child.py"

    @classmethod
    def create(cls, src_dir: Path, main: str, single_file: bool, owner: int | None, *,
               scratch_bytes: int, scratch_files: int, tmpfs: bool) -> "Stage | str":
        """Copy the submission into a new staging folder; a string says why it cannot be."""
        path = Path(tempfile.mkdtemp(prefix="s-", dir=grader_folder()))
        stage = cls(path, owner)
        try:
            why = stage._copy(src_dir, main, single_file)
            if why is not None:
                stage.remove()
                return why
            shutil.copyfile(_CHILD_FILE, stage.child_file)
            os.chmod(stage.child_file, 0o644)
            stage.scratch.mkdir(mode=0o700)
            if tmpfs:
                stage.tmpfs = _mount_tmpfs(stage.scratch, scratch_bytes, scratch_files, owner)
            if owner is not None:
                os.chown(stage.scratch, owner, owner)
                os.chown(path, owner, owner)
            os.chmod(path, 0o700)
        except BaseException:
            stage.remove()
            raise
        return stage

    def _copy(self, src_root: Path, main: str, single_file: bool) -> str | None:
        dest = self.submission
        dest.mkdir(mode=0o755)
        n_files = n_bytes = 0
        for dirpath, dirnames, filenames in os.walk(src_root, followlinks=False):
            rel = Path(dirpath).relative_to(src_root)
            if single_file:
                dirnames[:] = []
            dirnames[:] = [d for d in dirnames if d not in ("__pycache__", ".git")
                           and not os.path.islink(os.path.join(dirpath, d))]
            for d in dirnames:
                (dest / rel / d).mkdir(mode=0o755)
                os.chmod(dest / rel / d, 0o755)
            for fn in filenames:
                if single_file and fn != main:
                    continue
                sp = Path(dirpath) / fn
                if sp.is_symlink() or not sp.is_file() or fn.endswith((".pyc", ".pyo")):
                    continue
                n_files += 1
                n_bytes += sp.stat().st_size
                if n_files > _MAX_FILES or n_bytes > _MAX_BYTES:
                    return (f"the submission folder is too large (more than {_MAX_FILES} files or "
                            f"{_MAX_BYTES >> 20} MiB)")
                try:
                    shutil.copyfile(sp, dest / rel / fn, follow_symlinks=False)
                except OSError as e:
                    return f"the submission's file {os.fsencode(fn)!r} cannot be read ({e.strerror})"
                os.chmod(dest / rel / fn, 0o644)
        return None

    def scratch_usage(self) -> tuple[int, int]:
        """(files and folders, bytes) in the scratch folder."""
        n = size = 0
        for dirpath, dirnames, filenames in os.walk(self.scratch):
            n += len(dirnames) + len(filenames)
            for fn in filenames:
                try:
                    size += os.lstat(os.path.join(dirpath, fn)).st_size
                except OSError:
                    pass
        return n, size

    def remove(self) -> None:
        if self.tmpfs:
            unmount_under(str(self.scratch))
            self.tmpfs = False
        shutil.rmtree(self.path, ignore_errors=True)


def _mount_tmpfs(where: Path, size: int, files: int, owner: int | None) -> bool:
    """Mount a private tmpfs on ``where`` (needs CAP_SYS_ADMIN); False when that is not allowed."""
    if os.geteuid() != 0:
        return False
    opts = f"size={int(size)},nr_inodes={int(files) + 1},mode=0700"
    if owner is not None:
        opts += f",uid={owner},gid={owner}"
    libc = ctypes.CDLL(None, use_errno=True)
    MS_NOSUID, MS_NODEV, MS_NOEXEC = 2, 4, 8
    return libc.mount(b"tmpfs", os.fsencode(where), b"tmpfs", MS_NOSUID | MS_NODEV | MS_NOEXEC,
                      opts.encode()) == 0
