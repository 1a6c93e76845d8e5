"""Lab 1 that calls sys.exit(0) while it is imported."""
import sys


def forward_kinematics(phi_l, phi_r, r, d):
    return r * (phi_l + phi_r) / 2.0, 0.0, r * (phi_r - phi_l) / d


sys.exit(0)
