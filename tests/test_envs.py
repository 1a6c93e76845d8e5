"""The Gymnasium environments: API conformance (check_env), determinism, spaces, reward, rendering."""

from __future__ import annotations

import math
import subprocess
import sys
import warnings
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402

import sandbox.envs as envs  # noqa: E402  (registers the ids)
from sandbox.controllers.feedback import GoToPose  # noqa: E402
from sandbox.envs import DistanceField, GoToPoseEnv, ObstacleCourseEnv  # noqa: E402
from sandbox.geometry import Pose  # noqa: E402
from sandbox.world import list_worlds, load_world  # noqa: E402

IDS = list(envs.ENV_IDS)
CLASSES = {"sandbox/GoToPose-v0": GoToPoseEnv, "sandbox/ObstacleCourse-v0": ObstacleCourseEnv}

# check_env warns about these by design: the action Box is the robot's wheel-speed range (not
# [-1, 1]); an env built from its class has no spec; check_env on a wrapped env says so.
EXPECTED_WARNINGS = (
    "we recommend using a symmetric and normalized space",
    "Not able to test alternative render modes",
    "is different from the unwrapped version",
)


def _fixed_actions(env, count: int, seed: int = 0) -> np.ndarray:
    limit = env.unwrapped.robot.max_wheel_speed
    return np.random.default_rng(seed).uniform(-limit, limit, size=(count, 2)).astype(np.float32)


def _same(a, b) -> bool:
    """Exact equality of observations / infos (dicts of arrays and scalars)."""
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, np.ndarray):
        return a.dtype == b.dtype and a.shape == b.shape and bool(np.array_equal(a, b))
    return a == b


def _rollout(env, seed: int, actions=None, policy=None, steps: int = 60):
    obs, info = env.reset(seed=seed)
    record = [(obs, 0.0, False, False, info)]
    for k in range(steps):
        action = actions[k] if actions is not None else policy(obs)
        obs, reward, terminated, truncated, info = env.step(action)
        record.append((obs, reward, terminated, truncated, info))
        if terminated or truncated:
            break
    return record


def _same_record(r1, r2) -> bool:
    return len(r1) == len(r2) and all(all(_same(x, y) for x, y in zip(a, b)) for a, b in zip(r1, r2))


def _reference_policy(env):
    """The lecture's go-to-pose controller, fed from the observation (pose and goal only)."""
    state = {}

    def policy(obs):
        goal = Pose(*(float(v) for v in obs["goal"]))
        if state.get("goal") != goal:
            state["goal"], state["controller"] = goal, GoToPose(env.unwrapped.robot, goal)
        pose = Pose(*(float(v) for v in obs["pose"]))
        return np.asarray(state["controller"].step(SimpleNamespace(pose=pose)), dtype=np.float32)

    return policy


# --- registration and imports ------------------------------------------------------------------


def test_ids_registered_with_entry_points():
    for env_id, entry in envs.ENV_IDS.items():
        assert env_id in gym.registry
        assert gym.registry[env_id].entry_point == entry
    envs.register_envs()  # idempotent: no "overriding" warning, same specs
    assert set(envs.ENV_IDS) <= set(gym.registry)


def test_gymnasium_is_imported_only_by_sandbox_envs():
    code = ("import sys, sandbox, sandbox.world, sandbox.sim, sandbox.runner, sandbox.rosmap, sandbox.controllers.feedback\n"
            "assert 'gymnasium' not in sys.modules, 'gymnasium imported'\n"
            "import gymnasium as gym\n"
            "env = gym.make('sandbox.envs:sandbox/GoToPose-v0')\n"
            "print(type(env.unwrapped).__name__)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "GoToPoseEnv"


# --- check_env ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("how", ["make", "unwrapped", "class"])
@pytest.mark.parametrize("env_id", IDS)
def test_check_env_passes(env_id, how):
    if how == "class":
        env = CLASSES[env_id](render_mode="rgb_array")
    else:
        env = gym.make(env_id, render_mode="rgb_array")
        if how == "unwrapped":
            env = env.unwrapped
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env)
    unexpected = [str(w.message) for w in caught if not any(e in str(w.message) for e in EXPECTED_WARNINGS)]
    assert not unexpected, unexpected
    env.close()


# --- determinism -----------------------------------------------------------------------------------


@pytest.mark.parametrize("env_id", IDS)
def test_same_seed_same_actions_identical(env_id):
    env_a, env_b = gym.make(env_id), gym.make(env_id)
    actions = _fixed_actions(env_a, 80)
    first = _rollout(env_a, seed=11, actions=actions, steps=80)
    second = _rollout(env_b, seed=11, actions=actions, steps=80)
    assert len(first) == 81
    assert _same_record(first, second)
    again = _rollout(env_a, seed=11, actions=actions, steps=80)  # the same env, reset again
    assert _same_record(first, again)


def test_same_seed_reference_controller_identical_and_reaches_goal():
    env_a, env_b = gym.make("sandbox/GoToPose-v0"), gym.make("sandbox/GoToPose-v0")
    first = _rollout(env_a, seed=5, policy=_reference_policy(env_a), steps=1200)
    second = _rollout(env_b, seed=5, policy=_reference_policy(env_b), steps=1200)
    assert _same_record(first, second)
    obs, reward, terminated, truncated, info = first[-1]
    assert terminated and not truncated and info["is_success"]
    assert info["rho"] <= env_a.unwrapped.position_tolerance
    assert abs(info["eta"]) <= env_a.unwrapped.heading_tolerance
    assert sum(r[1] for r in first) > env_a.unwrapped.success_reward


def test_same_seed_identical_with_encoder_noise_and_odometry():
    make = lambda: gym.make("sandbox/GoToPose-v0", observe="odometry", encoder_noise=2.0)  # noqa: E731
    env_a, env_b = make(), make()
    actions = _fixed_actions(env_a, 60, seed=3)
    first = _rollout(env_a, seed=21, actions=actions)
    assert _same_record(first, _rollout(env_b, seed=21, actions=actions))
    # the noise comes from the seed: another seed, same start and goal and actions → other estimates
    options = {"start": tuple(first[0][4]["true_pose"]), "goal": tuple(float(v) for v in first[0][0]["goal"])}
    env_a.reset(seed=21, options=options)
    a = [env_a.step(u)[0]["pose"] for u in actions]
    env_b.reset(seed=22, options=options)
    b = [env_b.step(u)[0]["pose"] for u in actions]
    assert not np.array_equal(np.array(a), np.array(b))


@pytest.mark.parametrize("env_id", IDS)
def test_different_seeds_differ(env_id):
    env = gym.make(env_id)
    obs_1, _ = env.reset(seed=1)
    obs_2, _ = env.reset(seed=2)
    assert not np.array_equal(obs_1["pose"], obs_2["pose"])
    if env_id == "sandbox/GoToPose-v0":
        assert not np.array_equal(obs_1["goal"], obs_2["goal"])
    else:
        np.testing.assert_array_equal(obs_1["goal"], obs_2["goal"])  # the course's goal
        start = env.unwrapped.world.start
        dxy, dtheta = env.unwrapped.start_noise
        assert abs(obs_1["pose"][0] - start.x) <= dxy + 1e-6 and abs(obs_1["pose"][1] - start.y) <= dxy + 1e-6


# --- spaces, options, episode end ----------------------------------------------------------------


@pytest.mark.parametrize("env_id", IDS)
def test_spaces(env_id):
    env = gym.make(env_id)
    u = env.unwrapped
    limit = u.robot.max_wheel_speed
    assert env.action_space.dtype == np.float32 and env.action_space.shape == (2,)
    np.testing.assert_array_equal(env.action_space.high, np.float32([limit, limit]))
    np.testing.assert_array_equal(env.action_space.low, np.float32([-limit, -limit]))
    space = env.observation_space
    assert set(space) == {"pose", "goal", "goal_error", "wheel_speeds", "ranges"}
    assert all(sub.dtype == np.float32 and np.isfinite(sub.low).all() and np.isfinite(sub.high).all()
               for sub in space.values())
    beams = len(u.robot.ir.angles) if env_id == "sandbox/GoToPose-v0" else u.robot.lidar_beams
    assert space["ranges"].shape == (beams,)
    settings = u.world.settings
    assert u.max_episode_steps == round(settings.time_limit * settings.control_hz)
    assert u.metadata["render_fps"] == settings.control_hz
    obs, _ = env.reset(seed=0)
    assert obs in space


def test_options_fix_start_and_goal():
    env = gym.make("sandbox/GoToPose-v0")
    start, goal = (0.3, 0.4, 0.5), (1.6, 1.5, -1.0)
    obs, info = env.reset(seed=0, options={"start": start, "goal": goal})
    np.testing.assert_allclose(obs["pose"], start, atol=1e-6)
    np.testing.assert_allclose(obs["goal"], goal, atol=1e-6)
    assert info["rho"] == pytest.approx(math.hypot(1.3, 1.1))
    with pytest.raises(ValueError, match=r"options\['goal'\]"):
        env.reset(options={"goal": (5.0, 5.0, 0.0)})
    with pytest.raises(ValueError, match="unknown key"):
        env.reset(options={"target": (1.0, 1.0, 0.0)})
    course = gym.make("sandbox/ObstacleCourse-v0", course="corridor")
    with pytest.raises(ValueError, match="clear of obstacles"):
        course.reset(options={"start": (0.5, 0.3, 0.0)})  # on the first wall


def test_time_limit_truncates_at_the_worlds_limit():
    world = load_world("empty")
    short = replace(world, settings=replace(world.settings, time_limit=1.0))
    env = gym.make("sandbox/GoToPose-v0", world=short)
    assert env.unwrapped.max_episode_steps == 20
    env.reset(seed=0)
    flags = [env.step(np.zeros(2, np.float32))[2:4] for _ in range(20)]
    assert flags[-1] == (False, True) and all(f == (False, False) for f in flags[:-1])


def test_reward_progress_collision_and_termination():
    env = gym.make("sandbox/GoToPose-v0", terminate_on_collision=False)
    limit = env.unwrapped.robot.max_wheel_speed
    full = np.float32([limit, limit])
    env.reset(seed=0, options={"start": (0.3, 1.0, 0.0), "goal": (1.8, 1.0, 0.0)})
    rewards = [env.step(full)[1] for _ in range(20)]
    # straight at the goal at top speed: about one control step saved per step, minus 0.01
    assert rewards[-1] == pytest.approx(1.0 - 0.01, abs=0.02)
    # into the wall: a bump costs the collision penalty
    env.reset(seed=0, options={"start": (1.85, 1.0, 0.0), "goal": (0.3, 1.0, 0.0)})
    bumps = []
    for _ in range(40):
        obs, reward, terminated, truncated, info = env.step(full)
        if info["bumped"]:
            bumps.append(reward)
    assert bumps and max(bumps) < -0.5 and not terminated
    ending = gym.make("sandbox/GoToPose-v0", terminate_on_collision=True)
    ending.reset(seed=0, options={"start": (1.85, 1.0, 0.0), "goal": (0.3, 1.0, 0.0)})
    for _ in range(40):
        obs, reward, terminated, truncated, info = ending.step(full)
        if terminated:
            break
    assert terminated and info["bumped"] and not info["is_success"]


def test_odometry_observation_tracks_the_true_pose_without_noise():
    env = gym.make("sandbox/GoToPose-v0", observe="odometry", encoder_noise=0.0)
    env.reset(seed=4)
    for u in _fixed_actions(env, 40, seed=9) * 0.5:
        obs, _, _, _, info = env.step(u)
    assert np.hypot(*(obs["pose"][:2] - info["true_pose"][:2])) < 0.01


def test_geodesic_distance_goes_round_walls():
    maze = load_world("maze")
    field = DistanceField(maze, maze.goal, maze.robot.radius)
    straight = math.hypot(maze.goal.x - maze.start.x, maze.goal.y - maze.start.y)
    assert field(maze.start.x, maze.start.y) > 2.5 * straight  # the route goes up and over the walls
    assert field(maze.goal.x + 0.01, maze.goal.y) == pytest.approx(0.01)
    empty = load_world("empty")
    open_field = DistanceField(empty, (1.5, 1.5), empty.robot.radius)
    for x, y in [(0.3, 0.3), (0.4, 1.2), (1.7, 0.5)]:
        d = math.hypot(1.5 - x, 1.5 - y)
        assert d - 1e-9 <= open_field(x, y) <= 1.09 * d  # 8-connected grid: within 8 % in the open


# --- rendering -------------------------------------------------------------------------------------


@pytest.mark.parametrize("env_id", IDS)
def test_render_rgb_array(env_id):
    env = gym.make(env_id, render_mode="rgb_array", render_size=(320, 240))
    env.reset(seed=0)
    for _ in range(5):
        env.step(env.action_space.sample())
    frame = env.render()
    assert isinstance(frame, np.ndarray) and frame.dtype == np.uint8
    assert frame.ndim == 3 and frame.shape[2] == 3 and frame.shape[:2] == (240, 320)
    assert frame.std() > 0  # not a blank image


def test_render_keeps_one_renderer_that_follows_the_live_run():
    """Consecutive render() calls update one FrameRenderer (no new atlas or background per call);
    the frame shows the robot at its current pose and equals a fresh renderer's, through a
    contact (a legend entry appears) and into a new episode (another start and goal)."""
    from sandbox.render import FrameRenderer
    from sandbox.render.frame import COLORS

    robot_rgb = np.array([int(COLORS["robot"][i:i + 2], 16) for i in (1, 3, 5)])
    env = GoToPoseEnv(render_mode="rgb_array", render_size=(480, 360))
    env.reset(seed=0, options={"start": (0.3, 1.0, math.pi), "goal": (1.5, 1.5, 0.0)})  # facing the x = 0 wall
    assert env.renderer is None
    env.render()
    renderer = env.renderer
    assert isinstance(renderer, FrameRenderer)
    start_px = np.round(renderer.project((0.3, 1.0))).astype(int)
    for k in range(60):
        env.step((6.0, 6.0) if k < 45 else (6.0, -6.0))
        frame = env.render()
        assert env.renderer is renderer
        if k in (0, 20, 44, 59):
            trajectory = renderer.trajectory
            assert len(trajectory) == k + 2
            pose = env.simulation.true_pose
            assert np.allclose(trajectory.pose[-1, :2], (pose.x, pose.y))
            col, row = np.round(renderer.project((pose.x, pose.y))).astype(int)
            assert np.abs(frame[row, col].astype(int) - robot_rgb).sum() < 40, f"step {k}: {frame[row, col]}"
            if k:  # it has left the start
                assert np.abs(frame[start_px[1], start_px[0]].astype(int) - robot_rgb).sum() > 40
            fresh = FrameRenderer(env.episode_world, trajectory, size=(480, 360))
            assert np.array_equal(frame, fresh.frame(len(trajectory) - 1)), f"step {k}"
            fresh.close()
    assert len(renderer.trajectory.contacts) > 0  # it did hit the wall

    env.reset(seed=1)
    for _ in range(5):
        env.step((3.0, 4.0))
    frame = env.render()
    assert env.renderer is renderer and renderer.world is env.episode_world
    fresh = FrameRenderer(env.episode_world, renderer.trajectory, size=(480, 360))
    assert np.array_equal(frame, fresh.frame(-1))
    env.close()
    assert env.renderer is None


def test_render_without_mode_returns_none():
    env = GoToPoseEnv()
    env.reset(seed=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert env.render() is None


# --- every course, every robot ----------------------------------------------------------------------


@pytest.mark.parametrize("course", [p.stem for p in list_worlds()] + ["rosmap_demo"])
def test_every_course_runs(course):
    env = gym.make("sandbox/ObstacleCourse-v0", course=course)
    obs, info = env.reset(seed=0)
    assert obs in env.observation_space
    assert info["distance"] >= info["rho"] - 1e-9  # the route is never shorter than the straight line
    for u in _fixed_actions(env, 5):
        obs, *_ = env.step(u)
        assert obs in env.observation_space


def test_rosmap_course_distance_goes_round_its_walls():
    env = gym.make("sandbox/ObstacleCourse-v0", course="rosmap_demo")
    _, info = env.reset(seed=0)
    assert env.unwrapped.world.source.endswith("rosmap_demo.yaml")
    assert info["distance"] > 1.5 * info["rho"]  # up through gap A, down past wall B


def test_robot_without_ir_has_no_ranges_and_a_fitted_arena():
    env = gym.make("sandbox/GoToPose-v0", robot="turtlebot3")
    u = env.unwrapped
    assert u.robot.name == "turtlebot3-burger" and "ranges" not in env.observation_space
    assert u.world.size[0] > load_world("empty").size[0]  # scaled up for the larger footprint
    obs, _ = env.reset(seed=0)
    assert obs in env.observation_space
    lidar = gym.make("sandbox/GoToPose-v0", robot="turtlebot3", ranges="lidar")
    assert lidar.observation_space["ranges"].shape == (72,)
