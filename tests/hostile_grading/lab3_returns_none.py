"""Lab 3 whose step returns None (a forgotten return)."""


class Controller:
    def __init__(self, robot, goal):
        self.goal = goal

    def step(self, obs):
        self.last = [1.0, 1.0]
