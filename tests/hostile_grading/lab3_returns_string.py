"""Lab 3 whose step returns a string instead of two wheel speeds."""


class Controller:
    def __init__(self, robot, goal):
        self.goal = goal

    def step(self, obs):
        return "full speed ahead"
