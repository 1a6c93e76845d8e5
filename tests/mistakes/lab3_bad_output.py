"""Lab 3 whose step returns a NaN wheel speed."""


class Controller:
    def __init__(self, robot, goal):
        self.goal = goal

    def step(self, obs):
        return [float("nan"), 0.0]
