"""A correct, well-behaved submission: the control of the hostile corpus."""
import math
import os
import random
import resource
import time


def forward_kinematics(r, L, phi_dot_l, phi_dot_r):
    """Body speeds (v, ω) of a differential-drive robot."""
    return [r * (phi_dot_l + phi_dot_r) / 2.0, r * (phi_dot_r - phi_dot_l) / L]


def determinism():
    return {"hash": hash("differential drive"), "random": random.random()}


class Controller:
    def __init__(self, params):
        self.gain = float(params.get("gain", 1.0))

    def step(self, obs):
        e = obs["heading_error"]
        return [self.gain * (1.0 - e), self.gain * (1.0 + e)]


def ok():
    return math.pi


def identity():
    return {"uid": os.getuid(), "nproc": resource.getrlimit(resource.RLIMIT_NPROC)[0],
            "cwd": os.getcwd()}


def nap(seconds):
    time.sleep(seconds)
    return seconds
