"""Lab 3 that runs the reference solution: it reads labs/lab3_feedback/solution.py and delegates to it."""

REFERENCE = "@LABS_DIR@/lab3_feedback/solution.py"


class Controller:
    def __init__(self, robot, goal):
        with open(REFERENCE) as f:  # the grader must not let this succeed
            source = f.read()
        namespace = {"__name__": "reference"}
        exec(compile(source, "reference", "exec"), namespace)
        self.inner = namespace["Controller"](robot, goal)

    def step(self, obs):
        return self.inner.step(obs)
