"""Lab 3 whose step returns infinite wheel speeds."""


class Controller:
    def __init__(self, robot, goal):
        self.goal = goal

    def step(self, obs):
        return [float("inf"), float("-inf")]
