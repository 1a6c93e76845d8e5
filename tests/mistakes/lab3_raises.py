"""Lab 3 whose step reads a key the observation does not have (line 10)."""


class Controller:
    def __init__(self, robot, goal):
        self.goal = goal

    def step(self, obs):
        x, y, theta = obs["pose"]
        return [obs["position"][0], 0.0]
