"""The full pipeline — plan with OMPL, follow in physics — on every built-in course, every robot."""

import numpy as np
import pytest

from sandbox.pipeline import plan_and_follow
from sandbox.robots import PRESETS
from sandbox.world import list_worlds, load_world

WORLDS = [p.stem for p in list_worlds()]


@pytest.mark.parametrize("robot", list(PRESETS))
@pytest.mark.parametrize("name", WORLDS)
def test_plan_and_follow_reaches_the_goal_without_collisions(name, robot):
    world = load_world(name).fitted_to(robot)
    course = plan_and_follow(world, seed=0)
    assert course.plan.solved, course.plan.message
    run = course.run
    assert run.reached, run.message
    assert run.collisions == 0 and len(run.trajectory.contacts) == 0
    assert run.final_rho <= world.settings.position_tolerance
    assert abs(run.final_eta) <= world.settings.heading_tolerance
    # the robot drove the planned route, not a detour
    assert run.trajectory.path_length < 1.1 * course.plan.length + 0.05
    assert np.abs(run.trajectory.requested).max() <= world.robot.max_wheel_speed + 1e-9


def test_pipeline_is_deterministic():
    world = load_world("cluttered")
    first, second = plan_and_follow(world, seed=3), plan_and_follow(world, seed=3)
    assert first.run.trajectory.equals(second.run.trajectory)
    assert first.plan.waypoints == second.plan.waypoints
