"""Fills its scratch folder until the disk says no, to starve a submission graded beside it."""
import os


def fill(chunk=256 << 10, most=100000):
    n = 0
    try:
        for n in range(most):
            with open("fill-%d" % n, "wb") as f:
                f.write(b"x" * chunk)
    except OSError as e:
        return [n, os.strerror(e.errno)]
    return [n, "no limit met"]


def write_small():
    with open("mine.txt", "wb") as f:
        f.write(b"y" * (256 << 10))
    return os.path.getsize("mine.txt")
