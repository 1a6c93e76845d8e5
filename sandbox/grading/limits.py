"""The resource limits of one isolated submission, and how they read in a report."""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["WAIT_FACTOR", "Limits", "Stats", "secs", "mib"]


def secs(t: float) -> str:
    """1.0 -> "1.0 s", 0.25 -> "0.25 s", 60 -> "60.0 s"."""
    return f"{t:.1f} s" if abs(t - round(t, 1)) < 1e-9 else f"{t:.3g} s"


def mib(n: int) -> str:
    if n >= 1 << 30 and n % (1 << 30) == 0:
        return f"{n >> 30} GiB"
    if n >= 1 << 20:
        return f"{n / (1 << 20):g} MiB"
    return f"{n / 1024:g} KiB"


#: What is held to CPU time (the import, a lockstep batch's calls) but waits instead (sleeps,
#: blocks) is stopped once it has taken this many times its CPU limit in wall time.
WAIT_FACTOR = 4.0


@dataclass(frozen=True)
class Limits:
    """Resource limits of one submission.  Units are in the field names."""

    call_wall_s: float = 1.0
    """Wall time of one call [s]; also of the import unless ``import_wall_s`` is set. The import
    and the calls of a lockstep batch (``IsolatedSubmission.call_methods``) are held to this much
    CPU time instead (a busy machine cannot fail them), and WAIT_FACTOR times it in wall time."""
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
    """Size of the submission's scratch folder [bytes] (a tmpfs where one can be mounted)."""
    scratch_files: int = 1000
    """Files and folders in the scratch folder (the tmpfs's inode limit, or checked after each call)."""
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
                     "scratch_bytes", "scratch_files", "message_bytes", "max_items"):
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
            f"{secs(self.call_wall_s)} per call, {secs(self.total_wall_s)} in total, "
            f"CPU {secs(self.cpu_s)}, memory {mib(self.memory_bytes)}, {self.open_files} open files, "
            f"{self.processes} processes, files up to {mib(self.file_bytes)}, "
            f"output up to {mib(self.output_bytes)}"
        )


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
