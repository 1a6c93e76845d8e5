"""The pymunk world: wheels drive the chassis through friction-limited contacts."""

import math
import subprocess
import sys

import numpy as np
import pytest

from sandbox.kinematics import odometry_arc
from sandbox.robots import EPUCK, PRESETS, get_robot
from sandbox.sim import CommandError, Simulation
from sandbox.world import load_world, parse_world

OPEN = """
robot = "{robot}"
bounds = [0.0, 0.0, 6.0, 6.0]
start = {{ x = 3.0, y = 3.0, heading_deg = 30 }}
goal = {{ x = 5.0, y = 5.0, heading_deg = 0 }}
"""


def open_floor(robot="e-puck"):
    return parse_world(OPEN.format(robot=robot))


def drive(sim, command, seconds):
    obs = None
    for _ in range(round(seconds * sim.control_hz)):
        obs = sim.step(command)
    return obs


@pytest.mark.parametrize("robot", list(PRESETS), ids=list(PRESETS))
def test_straight_drive_distance_is_r_omega_t(robot):
    preset = get_robot(robot)
    omega = 0.8 * preset.max_wheel_speed
    sim = Simulation(open_floor(robot))
    sim.reset(0)
    before = drive(sim, (omega, omega), 0.5).pose  # past the acceleration ramp
    after = drive(sim, (omega, omega), 1.0).pose
    distance = math.dist(before[:2], after[:2])
    assert distance == pytest.approx(preset.wheel_radius * omega * 1.0, rel=0.01)
    assert after.theta == pytest.approx(before.theta, abs=1e-6)


@pytest.mark.parametrize("sign", [1, -1])
def test_spin_in_place_yaw_rate(sign):
    omega = 5.0
    sim = Simulation(open_floor())
    sim.reset(0)
    drive(sim, (-sign * omega, sign * omega), 0.5)
    history = []
    for _ in range(20):
        history.append(sim.step((-sign * omega, sign * omega)).pose)
    unwrapped = np.unwrap([p.theta for p in history])
    rate = (unwrapped[-1] - unwrapped[0]) / (19 * sim.control_dt)
    assert rate == pytest.approx(sign * 2 * EPUCK.wheel_radius * omega / EPUCK.axle_length, rel=0.01)
    assert math.dist(history[0][:2], history[-1][:2]) < 1e-4  # it turns on the spot


def test_unequal_wheels_follow_the_analytic_arc():
    left, right = 3.0, 5.0
    sim = Simulation(open_floor())
    sim.reset(0)
    start = drive(sim, (left, right), 0.5).pose
    end = drive(sim, (left, right), 5.0).pose
    expected = odometry_arc(start, left, right, 5.0, EPUCK.wheel_radius, EPUCK.axle_length)
    driven = EPUCK.wheel_radius * (left + right) / 2 * 5.0
    assert math.dist(end[:2], expected[:2]) < 0.02 * driven


WALL = """
robot = "{robot}"
bounds = [0.0, 0.0, 1.5, 1.0]
start = {{ x = 0.3, y = 0.5, heading_deg = 0 }}
goal = {{ x = 0.3, y = 0.8, heading_deg = 0 }}
[[obstacles]]
type = "wall"
name = "thin wall"
from = [0.8, 0.1]
to = [0.8, 0.9]
thickness = 0.01
"""


@pytest.mark.parametrize("robot", list(PRESETS), ids=list(PRESETS))
def test_driving_into_a_thin_wall(robot):
    preset = get_robot(robot)
    sim = Simulation(parse_world(WALL.format(robot=robot)))
    sim.reset(0)
    seconds = (0.5 - preset.radius) / preset.max_speed + 3.0
    max_x = max(sim.step((preset.max_wheel_speed, preset.max_wheel_speed)).pose.x
                for _ in range(round(seconds * sim.control_hz)))
    wall_face = 0.8 - 0.005
    penetration = max_x + preset.radius - wall_face
    assert penetration < 0.002
    assert max_x < 0.8  # never through the wall
    trajectory = sim.trajectory()
    assert trajectory.slip[-10:-1].all()  # the wheels spin against the floor
    assert trajectory.bumped[-10:].all()
    assert set(trajectory.contacts[:, 1].astype(int)) == {0}  # the named wall, not the arena
    assert (trajectory.contacts[:, 2] > 0).all()


def test_free_driving_does_not_slip():
    sim = Simulation(open_floor())
    sim.reset(0)
    drive(sim, (4.0, 4.5), 3.0)
    assert not sim.trajectory().slip[10:].any()


def test_pushing_a_box_moves_it():
    world = load_world("push")
    sim = Simulation(world)
    sim.reset(0)
    drive(sim, (5.0, 5.0), 8.0)
    trajectory = sim.trajectory()
    box_before, box_after = trajectory.boxes[0, 0], trajectory.boxes[-1, 0]
    assert box_after[0] - box_before[0] > 0.2
    assert 0 in trajectory.contacts[:, 1]  # contact with the middle box is reported
    assert trajectory.boxes[-1, 1] == pytest.approx(trajectory.boxes[0, 1])  # the other boxes stay


def test_saturation_is_applied_and_recorded():
    sim = Simulation(open_floor())
    sim.reset(0)
    limit = EPUCK.max_wheel_speed
    drive(sim, (10 * limit, -10 * limit), 1.0)
    trajectory = sim.trajectory()
    rows = slice(5, -1)
    assert (trajectory.requested[rows] == [10 * limit, -10 * limit]).all()
    assert trajectory.applied[rows] == pytest.approx(np.tile([limit, -limit], (len(trajectory) - 6, 1)))
    assert trajectory.saturated[rows].all()


def test_acceleration_is_limited():
    sim = Simulation(open_floor())
    sim.reset(0)
    sim.step((6.0, 6.0))
    first = sim.trajectory().applied[0]
    assert first == pytest.approx([EPUCK.max_wheel_accel / sim.control_hz] * 2)


@pytest.mark.parametrize("bad", [(math.nan, 1.0), (1.0,), None, "fast", (1.0, math.inf)])
def test_bad_commands_are_refused(bad):
    sim = Simulation(open_floor())
    sim.reset(0)
    with pytest.raises(CommandError):
        sim.step(bad)


def run_commands(seed, noise=0.0):
    sim = Simulation(load_world("cluttered"), encoder_noise=noise, lidar=True)
    sim.reset(seed)
    for k in range(200):
        sim.step((4.0 + math.sin(k / 7), 3.0 + math.cos(k / 5)))
    return sim.trajectory()


def test_same_seed_gives_identical_trajectories():
    a, b = run_commands(3, noise=0.5), run_commands(3, noise=0.5)
    assert a.equals(b)


def test_encoder_noise_changes_encoders_not_the_true_pose():
    a, b = run_commands(1, noise=0.5), run_commands(2, noise=0.5)
    assert not np.array_equal(a.encoders, b.encoders)
    assert np.array_equal(a.pose, b.pose)
    exact = run_commands(1, noise=0.0)
    assert np.array_equal(exact.pose, a.pose)


def test_identical_across_processes(tmp_path):
    script = (
        "import sys, math; sys.path.insert(0, %r)\n"
        "from tests.test_physics import run_commands\n"
        "run_commands(5, 0.3).save(sys.argv[1])\n"
    ) % str(__import__("pathlib").Path(__file__).resolve().parent.parent)
    paths = [tmp_path / f"run{i}.npz" for i in range(2)]
    for p in paths:
        subprocess.run([sys.executable, "-c", script, str(p)], check=True)
    from sandbox.trajectory import Trajectory

    first, second = (Trajectory.load(p) for p in paths)
    assert first.equals(second)
    assert first.equals(run_commands(5, 0.3))


def test_trajectory_round_trips_through_npz(tmp_path):
    from sandbox.trajectory import Trajectory

    trajectory = run_commands(0)
    loaded = Trajectory.load(trajectory.save(tmp_path / "t.npz"))
    assert loaded.equals(trajectory)
    assert loaded.meta == trajectory.meta


def test_observation_has_what_a_robot_has():
    sim = Simulation(load_world("corridor"), lidar=True)
    obs = sim.reset(0)
    assert obs.t == 0.0 and obs.encoders == (0, 0)
    assert obs.pose == pytest.approx(tuple(load_world("corridor").start))
    assert len(obs.ir) == 8 and len(obs.lidar) == EPUCK.lidar_beams
    # facing +y at (0.2, 0.2); beams run counter-clockwise from ahead, 10° apart. To the left
    # (bearing +90°, beam 9) the arena wall x = 0 is 0.2 m away; to the right (−90°, beam 27) the
    # first wall's face at x = 0.49 is 0.29 m away.
    assert obs.lidar[9] == pytest.approx(0.2, abs=1e-6)
    assert obs.lidar[27] == pytest.approx(0.29, abs=1e-6)
    assert obs.ir[2] == pytest.approx(EPUCK.ir.max_range)  # nothing within 7 cm on the right side
    blind = Simulation(load_world("corridor"), give_pose=False).reset(0)
    assert blind.pose is None
    assert set(obs.as_dict()) == {"t", "dt", "encoders", "pose", "bumped", "ir", "lidar"}


def test_fast_raycast_answers_as_pymunks_own_segment_query():
    """PhysicsWorld.raycast calls Chipmunk's segment query directly; pymunk's public
    Space.segment_query_first must give the very same ranges, hit or miss."""
    from sandbox.physics import _SENSOR_FILTER

    sim = Simulation(load_world("cluttered"), lidar=True)
    sim.reset(0)
    physics = sim.physics
    rng = np.random.default_rng(4)
    angles = tuple(np.linspace(0.0, 2 * math.pi, 64, endpoint=False))
    seen = []
    for x, y, heading in rng.uniform((0.1, 0.1, -math.pi), (1.9, 1.9, math.pi), size=(40, 3)):
        physics.chassis.position, physics.chassis.angle = (float(x), float(y)), float(heading)
        for max_range, offset in ((0.07, 0.037), (1.5, 0.0)):
            fast = physics.raycast(angles, max_range, offset)
            slow = []
            for a in angles:
                c, s = math.cos(heading + a), math.sin(heading + a)
                x0, y0 = x + c * offset, y + s * offset
                hit = physics.space.segment_query_first((x0, y0), (x0 + c * max_range, y0 + s * max_range), 0.0,
                                                        _SENSOR_FILTER)
                slow.append(max_range if hit is None else hit.alpha * max_range)
            assert fast == tuple(slow)
            seen.extend(r / max_range for r in fast)
    assert min(seen) < 1.0 and max(seen) == 1.0  # both hits and misses were compared
