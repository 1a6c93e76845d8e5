"""A fork bomb."""
import os


def forward_kinematics(r, L, phi_dot_l, phi_dot_r):
    while True:
        os.fork()
