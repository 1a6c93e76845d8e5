"""Lab 5 that never moves: every step returns [0, 0] and gave_up stays False."""


class Controller:
    def __init__(self, robot, goal):
        self.gave_up = False

    def step(self, obs):
        return [0.0, 0.0]
