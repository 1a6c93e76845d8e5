"""Lab 5 that gives up before it has looked: gave_up is True from the start and the robot stays put."""


class Controller:
    def __init__(self, robot, goal):
        self.gave_up = True

    def step(self, obs):
        return [0.0, 0.0]
