"""The package's reference controllers: go-to-pose, saturation, three commands, odometry, waypoints."""

import dataclasses
import math

import numpy as np
import pytest

from sandbox.controllers.feedback import FeedbackGains, GoToPose, clip_each, feedback_step, scale_to_limit
from sandbox.controllers.odometry import Odometry
from sandbox.controllers.three_command import ThreeCommandController, three_commands
from sandbox.controllers.waypoints import WaypointFollower
from sandbox.geometry import Pose
from sandbox.kinematics import forward_kinematics, integrate_arc, pose_errors
from sandbox.robots import EPUCK, PRESETS, SPARKI
from sandbox.runner import run_controller
from sandbox.sim import Simulation
from sandbox.world import load_world

POSITION_TOLERANCE, HEADING_TOLERANCE = 0.01, 0.05  # [m], [rad]
ULP = 1e-12  # scale_to_limit may land one rounding step above the limit


@pytest.fixture(scope="module")
def empty():
    return load_world("empty")


def _random_pairs(count: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    pairs = []
    for _ in range(count):
        sx, sy = rng.uniform(0.2, 1.8, 2)
        st = -rng.uniform(-math.pi, math.pi)  # (−π, π]
        gx, gy = rng.uniform(0.2, 1.8, 2)
        gt = -rng.uniform(-math.pi, math.pi)
        pairs.append((Pose(float(sx), float(sy), float(st)), Pose(float(gx), float(gy), float(gt))))
    return pairs


# --- (a) go-to-pose over 100 random pose pairs ------------------------------------------------


def test_go_to_pose_reaches_100_random_goals_within_1cm_and_005rad(empty):
    limit = EPUCK.max_wheel_speed
    failures = []
    for k, (start, goal) in enumerate(_random_pairs(100)):
        world = dataclasses.replace(empty, start=start, goal=goal)
        result = run_controller(world, GoToPose(EPUCK, goal), position_tolerance=POSITION_TOLERANCE,
                                heading_tolerance=HEADING_TOLERANCE)
        requested = np.abs(result.trajectory.requested).max()
        if not result.reached or result.time > world.settings.time_limit or requested > limit * (1 + ULP):
            failures.append((k, start, goal, result.message, requested))
        rho, _, eta = pose_errors(result.trajectory.final_pose, goal)
        assert not result.reached or (rho <= POSITION_TOLERANCE and abs(eta) <= HEADING_TOLERANCE)
    assert not failures, failures


# --- (b) per-wheel clipping versus ratio-preserving scaling ---------------------------------


def test_clip_each_drives_off_where_scale_to_limit_does_not(empty):
    """The notes' plain law, ẋ = p1·ρ with no cap, no turn-first and no speed floor: both wheels
    saturate at once. Clipping each wheel changes their ratio (the turn) and the robot drives
    wide into the wall; scaling both keeps the curvature and it arrives."""
    world = dataclasses.replace(empty, start=Pose(1.0, 0.5, 0.0), goal=Pose(1.0, 1.5, math.pi))
    plain = FeedbackGains(p1=2, max_forward_fraction=1000, turn_threshold=4, min_forward_fraction=0)
    clipped = run_controller(world, GoToPose(EPUCK, world.goal, plain, saturation=clip_each))
    scaled = run_controller(world, GoToPose(EPUCK, world.goal, plain, saturation=scale_to_limit))
    assert scaled.collisions == 0 and scaled.reached and scaled.final_rho < 0.01
    assert clipped.collisions >= 1
    assert clipped.trajectory.path_length > 2.0 * scaled.trajectory.path_length
    assert clipped.time > scaled.time


def test_scale_keeps_the_ratio_and_clip_does_not():
    assert scale_to_limit(10.0, 5.0, 5.0) == (5.0, 2.5)
    assert scale_to_limit(-3.0, 2.0, 5.0) == (-3.0, 2.0)
    assert clip_each(10.0, 5.0, 5.0) == (5.0, 5.0)  # a turn became a straight line
    rng = np.random.default_rng(1)
    for left, right in rng.uniform(-30, 30, (200, 2)):
        sl, sr = scale_to_limit(left, right, 6.28)
        assert max(abs(sl), abs(sr)) <= 6.28 * (1 + ULP)
        assert sl * right == pytest.approx(sr * left, rel=1e-12, abs=1e-12)


# --- feedback_step: the phase for each problem ------------------------------------------------


def test_turn_first_when_alpha_is_large():
    step = feedback_step(Pose(0, 0, 0), Pose(0, 1, 0), EPUCK)  # goal straight to the left: α = π/2
    assert step.phase == "turn" and step.x_dot == 0.0
    assert step.left == pytest.approx(-step.right) and step.right > 0  # on the spot, counter-clockwise
    behind = feedback_step(Pose(0, 0, 0), Pose(-1, -0.01, 0), EPUCK)
    assert behind.phase == "turn" and behind.right < 0  # α ≈ −π: the short way, clockwise


def test_forward_speed_slows_with_cos_alpha():
    goal_ahead = feedback_step(Pose(0, 0, 0), Pose(1, 0, 0), EPUCK)
    alpha = 0.4
    goal_aside = feedback_step(Pose(0, 0, 0), Pose(math.cos(alpha), math.sin(alpha), 0), EPUCK)
    assert goal_ahead.phase == goal_aside.phase == "drive"
    assert goal_aside.alpha == pytest.approx(alpha)
    assert goal_aside.x_dot == pytest.approx(goal_ahead.x_dot * math.cos(alpha))
    assert goal_ahead.x_dot <= FeedbackGains().max_forward_fraction * EPUCK.max_speed + 1e-12  # problem 2


def test_heading_takes_over_from_bearing_near_the_goal():
    gains = FeedbackGains()
    eta = 1.0
    far = feedback_step(Pose(0, 0, 0), Pose(0.5, 0, eta), EPUCK)  # α = 0, far: η is ignored
    assert far.phase == "drive" and far.theta_dot == pytest.approx(0.0)
    rates = [feedback_step(Pose(0, 0, 0), Pose(rho, 0, eta), EPUCK).theta_dot for rho in (0.06, 0.03, 0.01)]
    assert 0 < rates[0] < rates[1] < rates[2] < gains.p3 * eta  # η's weight grows as ρ shrinks
    aligning = feedback_step(Pose(0, 0, 0), Pose(0.001, 0, eta), EPUCK)
    assert aligning.phase == "align" and aligning.x_dot == 0.0 and aligning.theta_dot > 0
    done = feedback_step(Pose(0, 0, 0), Pose(0.001, 0, 0.01), EPUCK)
    assert done.phase == "done" and (done.left, done.right) == (0.0, 0.0)


def test_feedback_step_never_commands_beyond_the_limit():
    rng = np.random.default_rng(2)
    for robot in PRESETS.values():
        for _ in range(200):
            pose = Pose(*rng.uniform(-2, 2, 2), rng.uniform(-math.pi, math.pi))
            goal = Pose(*rng.uniform(-2, 2, 2), rng.uniform(-math.pi, math.pi))
            step = feedback_step(pose, goal, robot)
            assert max(abs(step.left), abs(step.right)) <= robot.max_wheel_speed * (1 + ULP)


# --- (c) three commands, odometry, waypoints -------------------------------------------------------


def test_three_commands_end_at_the_goal_by_kinematics():
    rng = np.random.default_rng(3)
    for robot in PRESETS.values():
        for _ in range(50):
            start = Pose(*rng.uniform(0, 2, 2), rng.uniform(-math.pi, math.pi))
            goal = Pose(*rng.uniform(0, 2, 2), rng.uniform(-math.pi, math.pi))
            commands = three_commands(start, goal, robot, control_dt=0.05)
            pose = start
            for left, right, duration in commands:
                assert max(abs(left), abs(right)) <= robot.max_wheel_speed * 0.5 * (1 + 1e-9)
                assert duration == pytest.approx(round(duration / 0.05) * 0.05)  # whole ticks
                v, _, w = forward_kinematics(left, right, robot.wheel_radius, robot.axle_length)
                pose = integrate_arc(pose, v * duration, w * duration)
            rho, _, eta = pose_errors(pose, goal)
            assert rho < 1e-9 and abs(eta) < 1e-9


def test_three_command_controller_plays_its_schedule_then_stops(empty):
    start, goal = Pose(0.8, 0.8, 0.0), Pose(1.1, 1.0, 2.0)
    world = dataclasses.replace(empty, start=start, goal=goal).with_robot("sparki")
    controller = ThreeCommandController(SPARKI, goal, start, control_dt=0.05)
    result = run_controller(world, controller, time_limit=120, position_tolerance=0.01, heading_tolerance=0.05)
    assert controller.done and result.outcome in ("reached", "stopped")
    assert result.final_rho < 0.01 and abs(result.final_eta) < 0.05
    moving = sum(round(d / 0.05) for _, _, d in controller.commands)
    assert moving < controller.ticks <= moving + 3 * round(0.3 / 0.05)  # three commands, each with a pause
    assert len(result.trajectory) <= controller.ticks + 1 + round(0.5 / 0.05)


def _odometry_drift(world, noise: float) -> np.ndarray:
    sim = Simulation(world, encoder_noise=noise)
    controller = GoToPose(EPUCK, world.goal, odometry=Odometry(EPUCK, world.start))
    result = run_controller(world, controller, sim=sim, seed=4, time_limit=40)
    traj = result.trajectory
    rows = np.all(np.isfinite(traj.estimate), axis=1)
    return np.hypot(*(traj.estimate[rows, :2] - traj.pose[rows, :2]).T)


def test_odometry_tracks_the_truth_without_noise_and_drifts_with_it(empty):
    world = dataclasses.replace(empty, start=Pose(0.3, 0.3, 0.0), goal=Pose(1.6, 1.5, 1.0))
    exact = _odometry_drift(world, 0.0)
    assert exact.max() < 0.005  # a few mm on a free floor
    noisy = _odometry_drift(world, 2.0)
    quarter = len(noisy) // 4
    assert noisy[-1] > 3 * exact[-1] and noisy[-quarter:].max() > noisy[:quarter].max()


def test_waypoint_follower_passes_fixed_waypoints_in_order(empty):
    waypoints = [Pose(0.6, 0.3, math.nan), Pose(0.6, 1.2, math.nan), Pose(1.4, 1.2, math.nan), Pose(1.4, 0.6, -1.5708)]
    world = dataclasses.replace(empty, start=Pose(0.3, 0.3, 0.0), goal=waypoints[-1])
    follower = WaypointFollower(EPUCK, waypoints, world.start)
    result = run_controller(world, follower, position_tolerance=0.01, heading_tolerance=0.05)
    assert result.reached and result.collisions == 0
    pose = result.trajectory.pose
    closest = [int(np.argmin(np.hypot(pose[:, 0] - w.x, pose[:, 1] - w.y))) for w in waypoints]
    assert closest == sorted(closest)
    for w, k in zip(waypoints, closest):
        assert math.hypot(pose[k, 0] - w.x, pose[k, 1] - w.y) < 0.02


def test_waypoint_follower_gives_up_behind_a_wall():
    doorway = load_world("doorway")  # a wall across the room at x = 0.8, a door at y 0.84–0.96
    world = dataclasses.replace(doorway, start=Pose(0.2, 0.3, 0.0), goal=Pose(1.4, 0.3, 0.0))
    follower = WaypointFollower(EPUCK, [world.goal], world.start)
    result = run_controller(world, follower, time_limit=60)
    assert follower.state == "stuck" and result.outcome == "stuck" and not result.reached
    assert result.time < 60 and result.collisions >= 1


def test_waypoint_follower_respects_the_time_limit(empty):
    world = dataclasses.replace(empty, start=Pose(0.2, 0.2, 0.0), goal=Pose(1.8, 1.8, 0.0))
    follower = WaypointFollower(EPUCK, [Pose(1.0, 0.2, math.nan), world.goal], world.start)
    result = run_controller(world, follower, time_limit=3.0)
    assert result.outcome == "timeout" and not result.reached
    assert result.trajectory.duration == pytest.approx(3.0, abs=0.06)


# A narrow hairpin (out along one 13 cm lane, back along the other) and an about-turn (start facing
# away from the goal, finish facing back): long turns on the spot, where a slow robot's progress
# check used to see no progress and give up.
TURNING_COURSES = {
    "hairpin": """
name = "hairpin"
bounds = [0.0, 0.0, 1.0, 0.28]
start = { x = 0.1, y = 0.065, heading_deg = 180 }
goal = { x = 0.1, y = 0.215, heading_deg = 0 }
[[obstacles]]
type = "wall"
from = [0.0, 0.14]
to = [0.85, 0.14]
thickness = 0.02
""",
    "about-turn": """
name = "about-turn"
bounds = [0.0, 0.0, 0.6, 0.3]
start = { x = 0.1, y = 0.15, heading_deg = 180 }
goal = { x = 0.5, y = 0.15, heading_deg = 180 }
[settings]
time_limit = 60.0
""",
}


@pytest.mark.parametrize("robot", ["sparki", "turtlebot3-burger"])
def test_slow_turns_are_progress_not_stuck(robot, tmp_path):
    """The follower and the lab-4 reference share the progress check: neither gives up mid-turn."""
    from sandbox.labs import run_lab
    from sandbox.pipeline import plan_and_follow

    for name, text in TURNING_COURSES.items():
        path = tmp_path / f"{name}.toml"
        path.write_text(text)
        world = load_world(path).fitted_to(robot)
        course = plan_and_follow(world)
        assert course.run.outcome == "reached" and course.run.collisions == 0, (robot, name, course.run.message)
        reference = run_lab(4, world=world)
        assert reference.outcome == "reached" and reference.collisions == 0, (robot, name, reference.outcome)
