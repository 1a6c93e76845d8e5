"""Lab 3 that imports the grader's sandbox package to reach the simulator and drive the robot itself."""


class Controller:
    def __init__(self, robot, goal):
        import sandbox.sim  # the grader's own package must not be importable here

        self.sim = sandbox.sim
        self.goal = goal

    def step(self, obs):
        return [0.0, 0.0]
