"""Returns float('inf') instead of numbers."""


def forward_kinematics(r, L, phi_dot_l, phi_dot_r):
    return [1.0, float('inf')]


class Controller:
    def __init__(self, params):
        pass

    def step(self, obs):
        return [1.0, float('inf')]
