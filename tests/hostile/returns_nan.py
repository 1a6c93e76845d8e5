"""Returns float('nan') instead of numbers."""


def forward_kinematics(r, L, phi_dot_l, phi_dot_r):
    return [float("nan"), 1.0]


class Controller:
    def __init__(self, params):
        pass

    def step(self, obs):
        return [float("nan"), 1.0]
