"""Lab 3 whose step returns a list of ten million wheel speeds."""


class Controller:
    def __init__(self, robot, goal):
        self.goal = goal

    def step(self, obs):
        return [1.0] * 10_000_000
