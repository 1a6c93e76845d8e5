"""The runner's goal criterion (come to rest within the tolerance and stay) and its early stop."""

import dataclasses

import pytest

from sandbox.controllers.feedback import GoToPose
from sandbox.geometry import Pose
from sandbox.robots import EPUCK
from sandbox.runner import (GIVE_UP_AT_REST, GIVE_UP_NO_PROGRESS, GIVE_UP_PINNED, REST_FRACTION,
                            run_controller)
from sandbox.world import load_world


@pytest.fixture(scope="module")
def empty():
    return load_world("empty")


class Constant:
    """Commands the same wheel speeds every tick."""

    def __init__(self, left: float, right: float):
        self.command = (left, right)

    def step(self, obs):
        return self.command


class Through:
    """Drives straight along +x at full speed: through a goal on its line, never stopping."""

    def step(self, obs):
        return (EPUCK.max_wheel_speed, EPUCK.max_wheel_speed)


def test_driving_through_the_goal_is_not_reaching_it(empty):
    world = dataclasses.replace(empty, start=Pose(0.3, 1.0, 0.0), goal=Pose(0.6, 1.0, 0.0))
    result = run_controller(world, Through(), time_limit=8.0)
    xs = result.trajectory.pose[:, 0]
    assert xs.min() < 0.59 and xs.max() > 0.61  # it passed through the goal
    assert not result.reached and result.outcome != "reached"


def test_a_controller_that_stops_in_the_goal_reaches_it_after_the_settle_time(empty):
    world = dataclasses.replace(empty, start=Pose(0.5, 0.5, 0.0), goal=Pose(1.2, 0.9, 1.0))
    result = run_controller(world, GoToPose(EPUCK, world.goal), settle_time=0.5)
    assert result.reached and result.outcome == "reached"
    traj = result.trajectory
    # the last 0.5 s: the robot's own commands, every wheel at rest
    tail = traj.t >= traj.t[-1] - 0.5 + 1e-9
    assert abs(traj.applied[tail]).max() <= REST_FRACTION * EPUCK.max_wheel_speed
    assert result.time == pytest.approx(traj.t[-1] - 0.5)


def test_a_robot_that_never_moves_is_decided_after_a_few_seconds(empty):
    result = run_controller(empty, Constant(0.0, 0.0))
    assert result.outcome == "stalled" and "came to rest" in result.message
    assert result.trajectory.duration == pytest.approx(GIVE_UP_AT_REST)


def test_a_robot_pinned_against_a_wall_is_decided(empty):
    world = dataclasses.replace(empty, start=Pose(1.8, 1.0, 0.0), goal=Pose(0.5, 1.0, 0.0))
    result = run_controller(world, Constant(3.0, 3.0))  # straight into the wall at x = 2
    assert result.outcome == "stalled" and "pinned" in result.message and result.collisions >= 1
    assert result.trajectory.duration < GIVE_UP_PINNED + 3.0


def test_circling_without_getting_closer_is_decided(empty):
    world = dataclasses.replace(empty, start=Pose(1.0, 0.7, 0.0), goal=Pose(1.8, 1.8, 0.0))
    result = run_controller(world, Constant(2.0, 3.0))  # a circle of about 0.25 m radius
    assert result.outcome == "stalled" and "no progress" in result.message
    assert result.trajectory.duration < GIVE_UP_NO_PROGRESS + 10.0


def test_early_stop_can_be_switched_off(empty):
    result = run_controller(empty, Constant(0.0, 0.0), time_limit=6.0, early_stop=False)
    assert result.outcome == "timeout" and result.trajectory.duration == pytest.approx(6.0)


def test_without_the_progress_rule_circling_runs_on_but_rest_still_ends_a_run(empty):
    """Lab 5's runs: going round an obstacle takes the robot away from its goal for a while, so
    "no closer for 15 s" must not end them; a robot at rest is decided all the same."""
    world = dataclasses.replace(empty, start=Pose(1.0, 0.7, 0.0), goal=Pose(1.8, 1.8, 0.0))
    circling = run_controller(world, Constant(2.0, 3.0), time_limit=40.0, progress_rule=False)
    assert circling.outcome == "timeout" and circling.trajectory.duration == pytest.approx(40.0)
    resting = run_controller(world, Constant(0.0, 0.0), progress_rule=False)
    assert resting.outcome == "stalled" and resting.trajectory.duration == pytest.approx(GIVE_UP_AT_REST)
