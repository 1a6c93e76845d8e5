"""Lab 3 whose step returns wheel speeds of ±9e307: finite, but they break the grader's drawing."""


class Controller:
    def __init__(self, robot, goal):
        self.goal = goal

    def step(self, obs):
        return [9e307, -9e307]
