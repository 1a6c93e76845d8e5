"""Kinematics against hand-worked values and round trips (no physics)."""

import math

import numpy as np
import pytest

from sandbox.geometry import Pose, rotation_T, rotation_T_inv, wrap_angle, wrap_angles
from sandbox.kinematics import (
    forward_kinematics,
    integrate_arc,
    inverse_kinematics,
    odometry_arc,
    odometry_euler,
    odometry_from_ticks,
    pose_errors,
    robot_to_world_velocity,
    world_to_robot_velocity,
)
from sandbox.robots import EPUCK, PRESETS

R, D = EPUCK.wheel_radius, EPUCK.axle_length


def test_forward_kinematics_hand_worked():
    # e-puck, φ̇_L = 2, φ̇_R = 4 rad/s: ẋ_R = 0.0205·3 = 0.0615 m/s, θ̇ = 0.0205·2/0.052 = 0.788462 rad/s
    x_dot, y_dot, theta_dot = forward_kinematics(2.0, 4.0, R, D)
    assert x_dot == pytest.approx(0.0615)
    assert y_dot == 0.0
    assert theta_dot == pytest.approx(0.7884615, rel=1e-6)


def test_inverse_kinematics_hand_worked():
    # ẋ_R = 0.1 m/s, θ̇ = 1 rad/s: φ̇_L = (0.1 − 0.026)/0.0205 = 3.609756, φ̇_R = 0.126/0.0205 = 6.146341
    left, right = inverse_kinematics(0.1, 1.0, R, D)
    assert left == pytest.approx(3.609756, rel=1e-6)
    assert right == pytest.approx(6.146341, rel=1e-6)


@pytest.mark.parametrize("robot", list(PRESETS.values()), ids=list(PRESETS))
def test_ik_fk_round_trip(robot):
    rng = np.random.default_rng(1)
    for x_dot, theta_dot in rng.uniform(-1, 1, size=(200, 2)):
        left, right = inverse_kinematics(x_dot, theta_dot, robot.wheel_radius, robot.axle_length)
        v, lateral, w = forward_kinematics(left, right, robot.wheel_radius, robot.axle_length)
        assert (v, lateral, w) == pytest.approx((x_dot, 0.0, theta_dot), abs=1e-12)
    for left, right in rng.uniform(-6, 6, size=(200, 2)):
        v, _, w = forward_kinematics(left, right, robot.wheel_radius, robot.axle_length)
        assert inverse_kinematics(v, w, robot.wheel_radius, robot.axle_length) == pytest.approx((left, right), abs=1e-9)


def test_rotation_matrices_are_inverse_and_match_velocity_helpers():
    for theta in np.linspace(-4, 4, 17):
        assert rotation_T(theta) @ rotation_T_inv(theta) == pytest.approx(np.eye(3))
        xi_r = np.array([0.3, 0.0, 0.7])
        assert rotation_T(theta) @ xi_r == pytest.approx(robot_to_world_velocity(theta, *xi_r))
        assert world_to_robot_velocity(theta, *(rotation_T(theta) @ xi_r)) == pytest.approx(tuple(xi_r))
    # facing +y, driving forward moves the robot along +y
    assert rotation_T(math.pi / 2) @ [1, 0, 0] == pytest.approx([0, 1, 0])


def test_wrap_angle_range():
    for a in [-10, -math.pi, -3, 0, 3, math.pi, 10, 7 * math.pi]:
        w = wrap_angle(a)
        assert -math.pi < w <= math.pi
        assert math.isclose(math.cos(w), math.cos(a), abs_tol=1e-9) and math.isclose(math.sin(w), math.sin(a), abs_tol=1e-9)
    assert wrap_angle(-math.pi) == math.pi
    assert wrap_angles(np.array([-math.pi, 3 * math.pi])) == pytest.approx([math.pi, math.pi])


def test_pose_errors_hand_worked_and_wrapped():
    # goal straight to the robot's left, facing backwards: ρ = 1, α = +π/2 (counter-clockwise), η = π
    assert pose_errors(Pose(0, 0, 0), Pose(0, 1, math.pi)) == pytest.approx((1.0, math.pi / 2, math.pi))
    # a goal behind and to the right of a robot facing +y: α is wrapped, not −3π/4 − π/2
    rho, alpha, eta = pose_errors(Pose(1, 1, math.pi / 2), Pose(0, 0, -math.pi / 2 + 0.1))
    assert rho == pytest.approx(math.sqrt(2))
    assert alpha == pytest.approx(wrap_angle(-3 * math.pi / 4 - math.pi / 2))
    assert -math.pi < alpha <= math.pi and -math.pi < eta <= math.pi
    assert eta == pytest.approx(wrap_angle(-math.pi + 0.1))
    # x_g < x_r: atan2, not atan, gives the bearing to a goal behind the robot
    assert pose_errors(Pose(0, 0, 0), Pose(-1, 0, 0))[1] == pytest.approx(math.pi)


def test_odometry_straight_spin_and_arc():
    dt = 0.05
    pose = Pose(0, 0, 0)
    for _ in range(20):
        pose = odometry_euler(pose, 2.0, 2.0, dt, R, D)
    assert pose == pytest.approx((R * 2.0 * 1.0, 0.0, 0.0))
    spin = odometry_arc(Pose(0, 0, 0), -1.0, 1.0, 1.0, R, D)
    assert spin == pytest.approx((0.0, 0.0, 2 * R / D))
    # a quarter circle of radius 0.5 m: ends at (0.5, 0.5) facing +y
    quarter = integrate_arc(Pose(0, 0, 0), math.pi / 4, math.pi / 2)
    assert quarter == pytest.approx((0.5, 0.5, math.pi / 2))


def test_euler_converges_to_the_exact_arc():
    exact = odometry_arc(Pose(0.1, 0.2, 0.3), 2.0, 5.0, 2.0, R, D)
    errors = []
    for steps in (10, 100, 1000):
        pose = Pose(0.1, 0.2, 0.3)
        for _ in range(steps):
            pose = odometry_euler(pose, 2.0, 5.0, 2.0 / steps, R, D)
        errors.append(math.dist(pose[:2], exact[:2]))
    assert errors[0] > errors[1] > errors[2]
    # Euler is first order: ten times the steps, a tenth of the error
    assert 8 < errors[1] / errors[2] < 12


def test_odometry_from_ticks_matches_wheel_speeds():
    ticks = EPUCK.encoder_ticks_per_rev
    # one full revolution of the right wheel only, in 10 increments
    pose = Pose(0, 0, 0)
    for _ in range(10):
        pose = odometry_from_ticks(pose, 0, ticks / 10, ticks, R, D)
    expected = odometry_arc(Pose(0, 0, 0), 0.0, 2 * math.pi, 1.0, R, D)
    assert pose == pytest.approx(expected, abs=1e-12)
