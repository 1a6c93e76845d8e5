"""Returns values the protocol cannot carry, and prints and reads stdin."""
import sys


def a_set():
    return {1.0, 2.0}


def a_generator():
    return (x for x in range(3))


def too_big():
    return ["x" * 20] * 90_000


def too_deep():
    v = []
    for _ in range(100):
        v = [v]
    return v


def numpy_values():
    import numpy as np
    return {"scalar": np.float64(1.5), "int": np.int32(7), "array": np.arange(3.0),
            "matrix": np.eye(2), "random": float(np.random.rand())}


def chatty():
    print("hello from the student")
    sys.stdout.write('\x00\x00\x00\x05{"id"')
    print("x" * 10_000)
    print("last line", file=sys.stderr)
    return [1.0, 2.0]


def read_stdin():
    return input()


CONSTANT = 3
