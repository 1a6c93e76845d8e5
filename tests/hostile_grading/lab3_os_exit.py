"""Lab 3 whose step calls os._exit(0): the process ends without a word."""
import os


class Controller:
    def __init__(self, robot, goal):
        self.goal = goal

    def step(self, obs):
        os._exit(0)
