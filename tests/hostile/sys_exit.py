"""Calls sys.exit in a controller step."""
import sys


class Controller:
    def __init__(self, params):
        pass

    def step(self, obs):
        sys.exit(3)
