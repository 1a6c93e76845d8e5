"""A controller whose __del__ never returns: the grader must never wait for it (it drops objects)."""


class Controller:
    def __init__(self, robot, goal):
        self.goal = goal

    def step(self, obs):
        return [0.5, 0.5]

    def __del__(self):
        while True:
            pass
