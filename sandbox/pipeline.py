"""The full pipeline on one course: plan with OMPL, follow the waypoints in physics.

world → planner → waypoints → WaypointFollower ⇄ Simulation → Trajectory. Rendering and grading
read the result; nothing here draws.
"""

from __future__ import annotations

from dataclasses import dataclass

from .controllers.waypoints import WaypointFollower
from .runner import RunResult, run_controller
from .world import World


@dataclass(frozen=True)
class CourseRun:
    """A planned and driven course."""

    world: World
    plan: object  # sandbox.planning.PlanResult
    run: RunResult | None  # None when planning failed

    @property
    def ok(self) -> bool:
        return self.run is not None and self.run.reached and self.run.collisions == 0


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
