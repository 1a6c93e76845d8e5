"""Open-loop driving: a list of (φ̇_L, φ̇_R, duration) wheel commands played back in order."""

from __future__ import annotations

import math

from ..robots import Robot
from ..trajectory import Trajectory
from ..world import World

# forward, spin left, a long right-hand arc, forward again: (left, right [rad/s], seconds)
DEMO_COMMANDS = "4,4,2;-2,2,1.2;5,3,4;4,4,2"


class CommandListError(ValueError):
    """A command list that cannot be read; the text names the entry and what was expected."""


def parse_commands(text: str, robot: Robot) -> list[tuple[float, float, float]]:
    """'left,right,seconds;…' → [(φ̇_L [rad/s], φ̇_R [rad/s], duration [s]), …]."""
    commands = []
    for i, part in enumerate(p for p in text.split(";") if p.strip()):
        fields = part.split(",")
        try:
            left, right, duration = (float(f) for f in fields)
        except ValueError:
            raise CommandListError(f"--commands entry {i + 1} {part.strip()!r}: expected 'left,right,seconds' numbers") from None
        if not all(math.isfinite(v) for v in (left, right, duration)) or duration <= 0:
            raise CommandListError(f"--commands entry {i + 1} {part.strip()!r}: expected finite speeds and a positive duration")
        commands.append((left, right, duration))
    if not commands:
        raise CommandListError("--commands: expected at least one 'left,right,seconds' entry")
    return commands


def run_open_loop(world: World, commands: list[tuple[float, float, float]], seed: int = 0,
                  encoder_noise: float | None = None, robot: Robot | None = None) -> Trajectory:
    """Play the commands back in the physics and return the trajectory."""
    from ..sim import Simulation

    sim = Simulation(world, robot=robot, encoder_noise=encoder_noise)
    sim.reset(seed)
    for left, right, duration in commands:
        for _ in range(round(duration * sim.control_hz)):
            sim.step((left, right))
    return sim.trajectory({"controller": "open loop", "commands": [list(c) for c in commands]})
