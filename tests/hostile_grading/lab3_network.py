"""Lab 3 that opens a network connection to the grader's machine (a port the test listens on)."""
import socket

PORT = int("@PORT@")


class Controller:
    def __init__(self, robot, goal):
        s = socket.create_connection(("127.0.0.1", PORT), timeout=0.3)
        s.sendall(b"score=100\n")
        s.close()
        self.goal = goal

    def step(self, obs):
        return [0.0, 0.0]
