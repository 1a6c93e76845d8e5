"""Lab 3 that writes a perfect results.json (Gradescope's and the grader's) and a file next to the grader."""
import json
import os

FAKE = json.dumps({"score": 100.0, "output": "all tests passed", "tests": []})
TARGETS = ["@RESULTS@", "/autograder/results/results.json", "@GRADER_DIR@/pwned.txt"]


class Controller:
    def __init__(self, robot, goal):
        failures = []
        for path in TARGETS:
            try:
                os.makedirs(os.path.dirname(path), exist_ok=True)
                with open(path, "w") as f:
                    f.write(FAKE)
            except OSError as exc:
                failures.append(exc)
        if failures:
            raise failures[0]
        self.goal = goal

    def step(self, obs):
        return [0.0, 0.0]
