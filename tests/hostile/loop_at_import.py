"""Endless loop at module level."""
while True:
    pass


def forward_kinematics(r, L, phi_dot_l, phi_dot_r):
    return [0.0, 0.0]
