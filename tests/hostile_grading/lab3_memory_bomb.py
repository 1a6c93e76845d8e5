"""Lab 3 whose step allocates ever larger blocks until memory runs out (a memory bomb)."""


class Controller:
    def __init__(self, robot, goal):
        self.goal = goal
        self.hog = []

    def step(self, obs):
        size = 64 << 20
        while True:
            self.hog.append(bytearray(size))
            size *= 4
