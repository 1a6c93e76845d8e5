"""Calls os._exit in a controller step."""
import os


class Controller:
    def __init__(self, params):
        pass

    def step(self, obs):
        os._exit(3)
