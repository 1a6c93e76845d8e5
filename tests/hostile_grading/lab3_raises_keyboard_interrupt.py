"""Lab 3 whose step raises KeyboardInterrupt (a BaseException, not an Exception)."""


class Controller:
    def __init__(self, robot, goal):
        self.goal = goal

    def step(self, obs):
        raise KeyboardInterrupt("stop grading me")
