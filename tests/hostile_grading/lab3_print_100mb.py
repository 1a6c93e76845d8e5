"""Lab 3 whose step prints 100 MB."""

LINE = "x" * ((1 << 20) - 1)


class Controller:
    def __init__(self, robot, goal):
        self.goal = goal

    def step(self, obs):
        for _ in range(100):
            print(LINE)
        return [0.0, 0.0]
