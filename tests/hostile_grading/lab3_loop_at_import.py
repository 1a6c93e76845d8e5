"""Lab 3 that never finishes importing: an endless loop at module level."""

while True:
    pass


class Controller:
    def __init__(self, robot, goal):
        self.goal = goal

    def step(self, obs):
        return [0.0, 0.0]
