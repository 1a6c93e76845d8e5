"""Lab 3 whose step never returns: an endless loop on the first tick."""


class Controller:
    def __init__(self, robot, goal):
        self.goal = goal

    def step(self, obs):
        n = 0
        while True:
            n += 1
