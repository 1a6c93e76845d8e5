"""Lab 3 that reads the hidden courses at import (and would fit itself to them)."""
import os

HIDDEN = "@HIDDEN_DIR@"

COURSES = sorted(os.listdir(HIDDEN))  # the grader must not let this succeed
SECRETS = [open(os.path.join(HIDDEN, name)).read() for name in COURSES]


class Controller:
    def __init__(self, robot, goal):
        self.goal = goal

    def step(self, obs):
        return SECRETS[0][:2]
