"""Runs a controller in the simulation until it reaches the goal, gives up, or runs out of time.

A controller is any object with ``step(observation) -> (φ̇_L, φ̇_R)``; optional attributes
``target`` (the pose it drives to), ``estimate`` (its own pose estimate), ``phase`` (what it is
doing, a short name) and ``done`` are recorded and respected. The runner — not the controller — holds the simulator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

from .geometry import Pose
from .kinematics import pose_errors
from .robots import Robot
from .sim import Observation, Simulation
from .trajectory import Trajectory
from .world import World

__all__ = ["RunResult", "goal_reached", "run_controller"]


@dataclass(frozen=True)
class RunResult:
    """How a run ended. ``outcome`` is one of: reached, timeout, stuck, stopped."""

    trajectory: Trajectory
    outcome: str
    reached: bool
    time: float  # [s] simulated until the goal criterion held (or the run ended)
    final_rho: float  # [m]
    final_eta: float  # [rad]
    collisions: int
    message: str


def goal_reached(pose: Pose, goal: Pose, position_tolerance: float, heading_tolerance: float) -> bool:
    rho, _, eta = pose_errors(pose, goal)
    return rho <= position_tolerance and (math.isnan(goal.theta) or abs(eta) <= heading_tolerance)


def controller_phase(controller) -> str:
    """The controller's ``phase`` attribute as a short printable name ("" when it has none)."""
    phase = getattr(controller, "phase", None)
    if not isinstance(phase, str):
        return ""
    return "".join(c for c in phase if c.isprintable())[:24]


def run_controller(
    world: World,
    controller,
    robot: Robot | None = None,
    seed: int = 0,
    goal: Pose | None = None,
    time_limit: float | None = None,
    position_tolerance: float | None = None,
    heading_tolerance: float | None = None,
    settle_time: float = 0.5,
    sim: Simulation | None = None,
    on_tick: Callable[[Observation, tuple[float, float], object], None] | None = None,
    meta: dict | None = None,
) -> RunResult:
    """Drive ``controller`` in ``world`` from its start pose; stop when the true pose meets the
    goal criterion and stays within it for ``settle_time`` [s] of standing still."""
    sim = sim or Simulation(world, robot=robot)
    robot = sim.robot
    goal = Pose(*(goal or world.goal))
    settings = world.settings
    time_limit = settings.time_limit if time_limit is None else time_limit
    pos_tol = settings.position_tolerance if position_tolerance is None else position_tolerance
    head_tol = settings.heading_tolerance if heading_tolerance is None else heading_tolerance

    obs = sim.reset(seed)
    outcome, reached_at = "timeout", None
    ticks = round(time_limit * sim.control_hz)
    for _ in range(ticks):
        command = controller.step(obs)
        target = getattr(controller, "target", None)
        estimate = getattr(controller, "estimate", None)
        obs = sim.step(command, target=target, estimate=estimate, phase=controller_phase(controller))
        if on_tick is not None:
            on_tick(obs, command, controller)
        within = goal_reached(sim.true_pose, goal, pos_tol, head_tol)
        reached_at = (reached_at or sim.time) if within else None
        done = getattr(controller, "done", None)
        # A controller that says when it is done is let finish its approach; one that does not
        # is stopped as soon as the goal criterion holds.
        if within and (done is None or done):
            outcome = "reached"
            break
        if done:
            outcome = "stuck" if getattr(controller, "state", "") == "stuck" else "stopped"
            break
    else:
        if reached_at is not None:
            outcome = "reached"
    if outcome == "reached":
        for _ in range(round(settle_time * sim.control_hz)):
            obs = sim.step((0.0, 0.0), target=goal, phase="settle")
        if not goal_reached(sim.true_pose, goal, pos_tol, head_tol):
            outcome = "stopped"
    trajectory = sim.trajectory({"controller": type(controller).__name__, "outcome": outcome,
                                 "goal": list(goal), **(meta or {})})
    rho, _, eta = pose_errors(trajectory.final_pose, goal)
    reached = outcome == "reached"
    elapsed = reached_at if reached_at is not None else sim.time
    texts = {
        "reached": f"reached the goal in {elapsed:.2f} s",
        "timeout": f"did not reach the goal within the {time_limit:g} s limit",
        "stuck": f"gave up at {elapsed:.2f} s: no progress (stuck)",
        "stopped": f"stopped at {elapsed:.2f} s outside the goal tolerance",
    }
    message = (f"{texts[outcome]}; final error ρ = {rho * 1000:.1f} mm, η = {eta:+.3f} rad, "
               f"{trajectory.collision_count} collision(s)")
    return RunResult(trajectory, outcome, reached, elapsed, rho, eta, trajectory.collision_count, message)
