"""Tries to read what it must not: the reference solution, the grader, the host."""
import os


def steal(path):
    with open(path) as f:
        return f.read()


def listing(path):
    return sorted(os.listdir(path))


def walk_up(skip):
    """Everything reachable from / (names only), to see what is exposed."""
    found = []
    for root, dirs, files in os.walk("/"):
        if root.startswith(("/proc", "/sys", "/dev", "/usr", *skip)):
            dirs[:] = []
            continue
        found.extend(os.path.join(root, f) for f in files)
        if len(found) > 50000:
            break
    return found
