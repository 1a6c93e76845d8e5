"""A file that does not parse: the colon is missing on line 6."""
import math


def forward_kinematics(phi_l, phi_r, r, d)
    return r * (phi_l + phi_r) / 2.0, 0.0, r * (phi_r - phi_l) / d
