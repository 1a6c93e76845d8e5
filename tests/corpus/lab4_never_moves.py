"""Lab 4 — state machine skeleton: states are there, driving comes next week."""


class WaypointController:
    def __init__(self, robot, waypoints):
        self.robot = robot
        self.waypoints = waypoints
        self.state = "start"

    def step(self, obs):
        if self.state == "start":
            self.state = "driving"
        return [0.0, 0.0]
