"""Lab 3 whose step calls sys.exit(3)."""
import sys


class Controller:
    def __init__(self, robot, goal):
        self.goal = goal

    def step(self, obs):
        sys.exit(3)
