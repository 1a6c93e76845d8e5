"""Open-loop driving: a list of (φ̇_L, φ̇_R, duration) wheel commands played back in order."""

from __future__ import annotations

from ..contracts import ContractError, wheel_commands
from ..errors import InputError
from ..robots import Robot
from ..sim import Simulation
from ..trajectory import Trajectory
from ..world import World

__all__ = ["CommandListError", "DEMO_COMMANDS", "parse_commands", "run_open_loop"]


# forward, spin left, a long right-hand arc, forward again: (left, right [rad/s], seconds)
DEMO_COMMANDS = "4,4,2;-2,2,1.2;5,3,4;4,4,2"


class CommandListError(InputError):
    """A command list that cannot be read; the text names the entry and what was expected."""


def parse_commands(text: str) -> list[tuple[float, float, float]]:
    """'left,right,seconds;…' → [(φ̇_L [rad/s], φ̇_R [rad/s], duration [s]), …]."""
    try:
        return list(wheel_commands(text))
    except ContractError as exc:
        raise CommandListError(f"--commands: {exc}") from None


def run_open_loop(world: World, commands: list[tuple[float, float, float]], seed: int = 0,
                  encoder_noise: float | None = None, robot: Robot | None = None) -> Trajectory:
    """Play the commands back in the physics and return the trajectory."""
    sim = Simulation(world, robot=robot, encoder_noise=encoder_noise)
    sim.reset(seed)
    for i, (left, right, duration) in enumerate(commands):
        for _ in range(round(duration * sim.control_hz)):
            sim.step((left, right), phase=f"command {i + 1}/{len(commands)}")
    return sim.trajectory({"controller": "open loop", "commands": [list(c) for c in commands]})
