"""Raises from a call."""


def forward_kinematics(r, L, phi_dot_l, phi_dot_r):
    omega = r * (phi_dot_r - phi_dot_l) / L
    return [omega / (phi_dot_l - phi_dot_r), omega]  # line 6: division by zero when equal


class BadMessage(Exception):
    def __str__(self):
        raise RuntimeError("no message for you")


def evil_message():
    raise BadMessage()
