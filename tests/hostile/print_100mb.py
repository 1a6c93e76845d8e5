"""Prints 100 MB from a controller step (and protocol-looking junk first)."""


class Controller:
    def __init__(self, params):
        print('\x00\x00\x00\x10{"status":"ok"}', flush=True)

    def step(self, obs):
        line = "x" * 999_999
        for _ in range(100):
            print(line)
        return [0.0, 0.0]
