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
    if world.settings.plan_through_boxes:  # the robot pushes a box out of its way: it touches nothing else
        assert course.ok and course.collisions == 0 and max(course.boxes_moved) > 0.05
    else:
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


def test_fixed_waypoints_from_the_world_file_are_driven_without_planning():
    from sandbox.world import parse_world

    world = parse_world("""
bounds = [0.0, 0.0, 2.0, 1.0]
start = { x = 0.2, y = 0.2, heading_deg = 90 }
goal = { x = 1.8, y = 0.8, heading_deg = 0 }
waypoints = [{ x = 0.25, y = 0.85 }, { x = 0.75, y = 0.85 }, { x = 0.75, y = 0.15, heading_deg = -90 }]
[[obstacles]]
type = "wall"
from = [0.5, 0.0]
to = [0.5, 0.7]
thickness = 0.02
""", source="fixed.toml")
    assert np.isnan(world.waypoints[0].theta) and world.waypoints[2].theta == pytest.approx(-np.pi / 2)
    course = plan_and_follow(world)
    assert course.plan is None  # nothing was planned
    assert course.ok, course.run.message
    passed = course.run.trajectory.meta["waypoints"]
    assert [w[:2] for w in passed] == [[0.25, 0.85], [0.75, 0.85], [0.75, 0.15], [1.8, 0.8]]
    # the robot really went round the wall's top end: above y = 0.7 at x = 0.5
    pose = course.run.trajectory.pose
    near_wall = np.abs(pose[:, 0] - 0.5) < 0.02
    assert near_wall.any() and (pose[near_wall, 1] > 0.7).all()
