"""Lab 3 whose step forks without end (a fork bomb)."""
import os


class Controller:
    def __init__(self, robot, goal):
        self.goal = goal

    def step(self, obs):
        while True:
            os.fork()
