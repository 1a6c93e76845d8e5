"""Endless loop inside a call (and in a controller step)."""
import math


def forward_kinematics(r, L, phi_dot_l, phi_dot_r):
    while True:
        pass


def spin_cpu():
    x = 0
    while True:
        x += 1


def ok():
    return math.pi


class Controller:
    def __init__(self, params):
        pass

    def step(self, obs):
        while True:
            pass
