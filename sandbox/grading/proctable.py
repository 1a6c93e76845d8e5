"""The host's process table, read from /proc: to find and kill everything a submission started."""

from __future__ import annotations

import os
import signal
import time

__all__ = ["ProcEntry", "proc_table", "descendants", "cmdline_has", "wait_until_gone", "kill_tree",
           "signal_name", "start_time"]

ProcEntry = tuple[int, int, int, float, bytes]
"""(ppid, process group, session, CPU seconds, state letter) of one process."""

_SIGNAL_NAMES = {int(s): s.name for s in signal.Signals}


def signal_name(n: int) -> str:
    return _SIGNAL_NAMES.get(n, f"signal {n}")


def _stat_fields(pid: int | str) -> list[bytes] | None:
    try:
        with open(f"/proc/{pid}/stat", "rb") as f:
            data = f.read()
    except OSError:
        return None
    return data[data.rfind(b")") + 2:].split()


def start_time(pid: int) -> int | None:
    """The process's start time in clock ticks since boot (tells a reused pid from the original)."""
    rest = _stat_fields(pid)
    try:
        return int(rest[19]) if rest else None
    except (IndexError, ValueError):
        return None


def proc_table() -> dict[int, ProcEntry]:
    """pid -> (ppid, pgrp, session, cpu seconds, state) for every visible process."""
    tick = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100
    table: dict[int, ProcEntry] = {}
    try:
        names = os.listdir("/proc")
    except OSError:
        return table
    for name in names:
        if not name.isdigit():
            continue
        rest = _stat_fields(name)
        if rest is None:
            continue
        try:
            table[int(name)] = (int(rest[1]), int(rest[2]), int(rest[3]),
                                (int(rest[11]) + int(rest[12])) / tick, rest[0])
        except (IndexError, ValueError):
            continue
    return table


def descendants(table: dict[int, ProcEntry], root: int) -> set[int]:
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


def cmdline_has(pid: int, tag: bytes) -> bool:
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as f:
            return tag in f.read()
    except OSError:
        return False


def wait_until_gone(tag: bytes, timeout: float) -> None:
    """Wait until no process has ``tag`` in its command line."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if not any(cmdline_has(pid, tag) for pid in proc_table()):
            return
        time.sleep(0.005)


def kill_tree(root: int, tag: bytes) -> None:
    """Kill ``root`` and everything it started, as far as /proc can tell.

    Without a PID namespace a process that called setsid() escapes killpg, and one whose parent
    died is re-parented to init: so, until a scan finds nothing alive, kill the root's
    descendants, its session and process group, and every process whose command line carries
    ``tag`` (forked copies of the child keep it).
    """
    try:
        os.killpg(root, signal.SIGSTOP)
    except OSError:
        pass
    protect = {os.getpid(), os.getppid(), 1}
    for attempt in range(200):
        table = proc_table()
        victims = descendants(table, root) | {root}
        for pid, (_, pgrp, sess, _, _) in table.items():
            if sess == root or pgrp == root:
                victims.add(pid)
        for pid in table:
            if pid not in victims and pid not in protect and cmdline_has(pid, tag):
                victims.add(pid)
        alive = {p for p in victims - protect if p in table and table[p][4] not in (b"Z", b"X")}
        if not alive:
            return
        for pid in alive:
            try:
                os.kill(pid, signal.SIGKILL)
            except OSError:
                pass
        try:
            os.killpg(root, signal.SIGKILL)
        except OSError:
            pass
        time.sleep(0.002 if attempt < 20 else 0.02)
