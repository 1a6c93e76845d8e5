"""Returns 'fast' instead of numbers."""


def forward_kinematics(r, L, phi_dot_l, phi_dot_r):
    return 'fast'


class Controller:
    def __init__(self, params):
        pass

    def step(self, obs):
        return 'fast'
