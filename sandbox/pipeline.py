"""The full pipeline on one course: plan with OMPL, follow the waypoints in physics.

world → planner → waypoints → WaypointFollower ⇄ Simulation → Trajectory. Rendering and grading
read the result; nothing here draws.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .controllers.waypoints import WaypointFollower
from .runner import RunResult, run_controller
from .world import World

__all__ = ["CourseRun", "plan_and_follow"]


@dataclass(frozen=True)
class CourseRun:
    """A planned and driven course."""

    world: World
    plan: object  # sandbox.planning.PlanResult
    run: RunResult | None  # None when planning failed

    @property
    def ok(self) -> bool:
        return self.run is not None and self.run.reached and self.collisions == 0

    @property
    def collisions(self) -> int:
        """Contact records (one per obstacle and tick) with a wall or a fixed obstacle; a movable box
        pushed on the way is no collision."""
        if self.run is None:
            return 0
        movable = [i for i, o in enumerate(self.world.obstacles) if o.movable]
        contacts = self.run.trajectory.contacts
        return int(len(contacts) - np.isin(contacts[:, 1].astype(int), movable).sum())

    @property
    def boxes_moved(self) -> list[float]:
        """How far [m] each movable box was pushed, start to end of the run."""
        boxes = self.run.trajectory.boxes if self.run is not None else np.zeros((0, 0, 3))
        if len(boxes) == 0:
            return []
        return [float(d) for d in np.hypot(*(boxes[-1, :, :2] - boxes[0, :, :2]).T)]


def plan_and_follow(world: World, planner: str = "RRTConnect", seed: int = 0, plan_seed: int | None = None,
                    use_fixed_waypoints: bool = True, on_tick=None) -> CourseRun:
    """Plan from start to goal (or take the world's fixed waypoints) and drive them in physics."""
    from .planning import plan

    robot = world.robot
    if use_fixed_waypoints and world.waypoints:
        waypoints = list(world.waypoints) + [world.goal]
        result = None
    else:
        result = plan(world, robot=robot, planner=planner, seed=seed if plan_seed is None else plan_seed,
                      margin=world.settings.safety_margin)
        if not result.solved:
            return CourseRun(world, result, None)
        waypoints = list(result.waypoints)
    follower = WaypointFollower(robot, waypoints, world.start)
    meta = {"waypoints": [list(w) for w in waypoints]}
    if result is not None:
        meta.update(plan_path=result.path.tolist(), planner=result.planner, planned_length=result.length)
    run = run_controller(world, follower, seed=seed, on_tick=on_tick, meta=meta)
    return CourseRun(world, result, run)
