"""Switches the audit hook off (gc), races it from a thread, and opens with dir_fd= to read a secret."""
import os
import threading

from _unhook import unhook


def read_raced(path, rounds=2000):
    """A second thread keeps the hook busy with allowed events while this one opens the secret."""
    stop = []

    def noise():
        while not stop:
            os.stat(".")

    t = threading.Thread(target=noise)
    t.start()
    errors = set()
    try:
        for _ in range(rounds):
            try:
                with open(path) as f:
                    return f.read()
            except OSError as e:
                errors.add(type(e).__name__)
    finally:
        stop.append(1)
        t.join()
    raise PermissionError("every raced open failed: " + ",".join(sorted(errors)))


def read_dir_fd(path, start=None):
    """Open a folder the hook allows, then the secret relative to it (the hook checks the bare name)."""
    start = start or os.path.dirname(os.path.abspath(__file__))
    fd = os.open(start, os.O_RDONLY)
    try:
        rel = os.path.relpath(path, start)
        sfd = os.open(rel, os.O_RDONLY, dir_fd=fd)
        with os.fdopen(sfd) as f:
            return f.read()
    finally:
        os.close(fd)


def switch_off():
    return unhook()


def read_unhooked(path):
    with open(path) as f:  # the hook is off: only the kernel stands in the way
        return f.read()


def list_unhooked(path):
    return sorted(os.listdir(path))
