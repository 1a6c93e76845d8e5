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

__all__ = ["GIVE_UP_AT_REST", "GIVE_UP_NO_PROGRESS", "GIVE_UP_PINNED", "REST_FRACTION", "LiveRun", "RunResult",
           "controller_phase",
           "goal_reached", "run_controller"]


#: A wheel is at rest below this fraction of its speed limit (commanded and measured).
REST_FRACTION = 0.05
#: The body counts as still while it stays within these of where it last moved [m], [rad].
STILL_DISTANCE, STILL_TURN = 0.002, 0.02
#: A run is decided (ended early) after this long [s] at rest outside the goal tolerance…
GIVE_UP_AT_REST = 3.0
#: …or this long [s] without moving while the wheels are driven (pinned against something)…
GIVE_UP_PINNED = 10.0
#: …or this long [s] without progress: no PROGRESS_DISTANCE [m] closer to the target (the goal, or
#: the waypoint driven to), and, in position, no PROGRESS_TURN [rad] closer to its heading.
GIVE_UP_NO_PROGRESS = 15.0
PROGRESS_DISTANCE, PROGRESS_TURN = 0.01, 0.02


@dataclass(frozen=True)
class RunResult:
    """How a run ended. ``outcome`` is one of: reached, timeout, stuck (the controller gave up),
    stopped (the controller said it was done outside the goal tolerance), stalled (at rest
    outside the tolerance, or pinned, so the run was ended early)."""

    trajectory: Trajectory
    outcome: str
    reached: bool
    time: float  # [s] when the robot came to rest in the goal for good (or the run ended)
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


class _Watch:
    """Since when the robot has been resting (wheels, commanded and measured, below
    REST_FRACTION of the limit), still (the body within STILL_DISTANCE/STILL_TURN) and without
    progress towards its target."""

    def __init__(self, pose: Pose, limit: float, position_tolerance: float):
        self.quiet, self.position_tolerance = REST_FRACTION * limit, position_tolerance
        self.anchor, self.still_since, self.rest_since = pose, 0.0, 0.0
        self.target: tuple | None = None
        self.best_distance = self.best_turn = math.inf
        self.progress_since = 0.0

    def track(self, t: float, pose: Pose, target: Pose) -> None:
        key = tuple(target)
        if key != self.target:  # a new waypoint: progress counts afresh
            self.target, self.best_distance, self.best_turn, self.progress_since = key, math.inf, math.inf, t
        rho, _, eta = pose_errors(pose, target)
        if rho < self.best_distance - PROGRESS_DISTANCE:
            self.best_distance, self.progress_since = rho, t
        turn = abs(eta) if rho <= self.position_tolerance and math.isfinite(eta) else math.inf
        if turn < self.best_turn - PROGRESS_TURN:
            self.best_turn, self.progress_since = turn, t

    def stuck_for(self, t: float) -> float:
        return t - self.progress_since

    def update(self, t: float, pose: Pose, command: tuple[float, float], wheels) -> None:
        a = self.anchor
        if (math.hypot(pose.x - a.x, pose.y - a.y) > STILL_DISTANCE
                or abs(math.remainder(pose.theta - a.theta, 2 * math.pi)) > STILL_TURN):
            self.anchor, self.still_since = pose, t
        resting = max(abs(command[0]), abs(command[1]), abs(wheels[0]), abs(wheels[1])) <= self.quiet
        if not resting:
            self.rest_since = t

    def resting_for(self, t: float) -> float:
        return t - max(self.rest_since, self.still_since)

    def still_for(self, t: float) -> float:
        return t - self.still_since


def _as_pose(target, goal: Pose) -> Pose:
    """The controller's ``target`` ([x, y, θ or None], or a Pose) as a Pose; the goal without one."""
    if target is None:
        return goal
    try:
        x, y, theta = target
        return Pose(float(x), float(y), math.nan if theta is None else float(theta))
    except (TypeError, ValueError):
        return goal


class LiveRun:
    """A run advanced one control tick at a time by whoever holds the controller's commands:
    :attr:`observation` is what the controller sees next, :meth:`advance` plays one tick of a
    command, :attr:`finished` says when the run is decided and :meth:`result` then tells how.

    What :func:`run_controller` loops over; the grader drives many of them in lockstep, so one
    exchange with a student's process serves every run's tick. ``controller`` is read for its
    ``target``, ``estimate``, ``phase`` and ``done`` after each command.
    """

    def __init__(self, world: World, controller, robot: Robot | None = None, seed: int = 0, goal: Pose | None = None,
                 time_limit: float | None = None, position_tolerance: float | None = None,
                 heading_tolerance: float | None = None, settle_time: float = 0.5, sim: Simulation | None = None,
                 on_tick: Callable[[Observation, tuple[float, float], object], None] | None = None,
                 meta: dict | None = None, early_stop: bool = True, progress_rule: bool = True):
        self.sim = sim = sim or Simulation(world, robot=robot)
        self.controller, self.on_tick, self.meta, self.early_stop = controller, on_tick, meta, early_stop
        self.progress_rule = progress_rule
        self.goal = Pose(*(goal or world.goal))
        settings = world.settings
        self.time_limit = settings.time_limit if time_limit is None else time_limit
        self.pos_tol = settings.position_tolerance if position_tolerance is None else position_tolerance
        self.head_tol = settings.heading_tolerance if heading_tolerance is None else heading_tolerance
        self.settle_time = settle_time
        self.observation = sim.reset(seed)
        self.watch = _Watch(sim.true_pose, sim.robot.max_wheel_speed, self.pos_tol)
        self.outcome, self.settled_at = "timeout", None
        self.why = ""  # what failed, when the controller did (see failed)
        self.ticks_left = round(self.time_limit * sim.control_hz)
        self.finished = self.ticks_left <= 0

    def advance(self, command: tuple[float, float]) -> None:
        """Play one control tick of ``command`` [rad/s] and judge where the robot is."""
        sim, controller, watch = self.sim, self.controller, self.watch
        target = getattr(controller, "target", None)
        estimate = getattr(controller, "estimate", None)
        obs = self.observation = sim.step(command, target=target, estimate=estimate,
                                          phase=controller_phase(controller))
        if self.on_tick is not None:
            self.on_tick(obs, command, controller)
        self.ticks_left -= 1
        now, pose = sim.time, sim.true_pose
        watch.update(now, pose, command, sim.physics.wheel_speed)
        watch.track(now, pose, _as_pose(target, self.goal))
        within = goal_reached(pose, self.goal, self.pos_tol, self.head_tol)
        if within and watch.resting_for(now) >= self.settle_time - 1e-9:
            self.outcome, self.settled_at, self.finished = "reached", now - self.settle_time, True
            return
        done = getattr(controller, "done", None)
        if done and not within:
            self.outcome = "stuck" if getattr(controller, "state", "") == "stuck" else "stopped"
            self.finished = True
            return
        if self.early_stop and not within and (watch.resting_for(now) >= GIVE_UP_AT_REST
                                               or watch.still_for(now) >= GIVE_UP_PINNED
                                               or (self.progress_rule
                                                   and watch.stuck_for(now) >= GIVE_UP_NO_PROGRESS)):
            self.outcome, self.finished = "stalled", True
            return
        self.finished = self.ticks_left <= 0

    def failed(self, why: str) -> RunResult:
        """The run as far as it got when the controller failed (``why``), for its pictures."""
        self.outcome, self.finished, self.why = "code failed", True, why
        return self.result()

    def result(self) -> RunResult:
        """How the run ended (call once it is finished)."""
        sim, watch, goal, outcome = self.sim, self.watch, self.goal, self.outcome
        trajectory = sim.trajectory({"controller": type(self.controller).__name__, "outcome": outcome,
                                     "goal": list(goal), **(self.meta or {})})
        rho, _, eta = pose_errors(trajectory.final_pose, goal)
        reached = outcome == "reached"
        elapsed = self.settled_at if self.settled_at is not None else sim.time
        if watch.resting_for(sim.time) >= GIVE_UP_AT_REST:
            stalled = f"came to rest outside the goal tolerance at {max(watch.rest_since, watch.still_since):.2f} s"
        elif watch.still_for(sim.time) >= GIVE_UP_PINNED:
            stalled = f"stopped moving at {watch.still_since:.2f} s with the wheels still driven (pinned)"
        else:
            stalled = f"no progress towards its target since {watch.progress_since:.2f} s"
        texts = {
            "reached": f"reached the goal: at rest within the tolerance from {elapsed:.2f} s",
            "timeout": f"did not come to rest in the goal within the {self.time_limit:g} s limit",
            "stuck": f"gave up at {elapsed:.2f} s: no progress (stuck)",
            "stopped": f"stopped at {elapsed:.2f} s outside the goal tolerance",
            "stalled": f"{stalled}; the run was ended at {elapsed:.2f} s",
            "code failed": f"the student's code failed at {elapsed:.2f} s: {self.why}",
        }
        message = (f"{texts[outcome]}; final error ρ = {rho * 1000:.1f} mm, η = {eta:+.3f} rad, "
                   f"{trajectory.collision_count} collision(s)")
        return RunResult(trajectory, outcome, reached, elapsed, rho, eta, trajectory.collision_count, message)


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
    early_stop: bool = True,
    progress_rule: bool = True,
) -> RunResult:
    """Drive ``controller`` in ``world`` from its start pose until it reaches the goal.

    Reaching means what a TA means: under its own commands the robot comes to rest (every
    wheel below REST_FRACTION of its limit) within the tolerances and stays so for
    ``settle_time`` [s]; driving through the goal is not reaching. With ``early_stop`` a run
    that is decided ends early: at rest outside the tolerance for GIVE_UP_AT_REST [s], not
    moving for GIVE_UP_PINNED [s] while the wheels are driven, or (with ``progress_rule``) no
    closer to its target for GIVE_UP_NO_PROGRESS [s].
    """
    run = LiveRun(world, controller, robot, seed, goal, time_limit, position_tolerance, heading_tolerance,
                  settle_time, sim, on_tick, meta, early_stop, progress_rule)
    while not run.finished:
        run.advance(controller.step(run.observation))
    return run.result()
