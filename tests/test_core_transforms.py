"""Rigid-transform helpers: round trips and known rotations."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from lfd.sim.transforms import (
    invert_transform,
    make_transform,
    matrix_to_quat,
    matrix_to_rpy,
    quat_to_matrix,
    quat_to_yaw,
    rot_x,
    rot_y,
    rot_z,
    rotation_angle,
    rpy_to_matrix,
    transform_points,
    yaw_to_quat,
)

angles = st.floats(-3.0, 3.0)


@settings(max_examples=50, deadline=None)
@given(angles, st.floats(-1.5, 1.5), angles)
def test_rpy_round_trip(roll, pitch, yaw):
    r = rpy_to_matrix(roll, pitch, yaw)
    np.testing.assert_allclose(matrix_to_rpy(r), [roll, pitch, yaw], atol=1e-9)


@settings(max_examples=50, deadline=None)
@given(angles, st.floats(-1.5, 1.5), angles)
def test_quaternion_round_trip(roll, pitch, yaw):
    r = rpy_to_matrix(roll, pitch, yaw)
    np.testing.assert_allclose(quat_to_matrix(matrix_to_quat(r)), r, atol=1e-9)
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-12)


def test_elementary_rotations_match_right_hand_rule():
    np.testing.assert_allclose(rot_z(np.pi / 2) @ [1, 0, 0], [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(rot_x(np.pi / 2) @ [0, 1, 0], [0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(rot_y(np.pi / 2) @ [0, 0, 1], [1, 0, 0], atol=1e-12)


def test_study_push_orientation_points_forward_and_down():
    # roll pi, pitch pi/4, yaw theta: the approach axis (+x) points along theta, tilted 45 deg down.
    theta = 0.7
    x_axis = rpy_to_matrix(np.pi, np.pi / 4, theta)[:, 0]
    expected = np.array([np.cos(theta), np.sin(theta), -1.0]) / np.sqrt(2) * [1, 1, 1]
    expected[:2] = np.array([np.cos(theta), np.sin(theta)]) / np.sqrt(2)
    np.testing.assert_allclose(x_axis, expected, atol=1e-12)


def test_yaw_quaternion_and_angles():
    assert abs(quat_to_yaw(yaw_to_quat(1.2)) - 1.2) < 1e-12
    assert abs(rotation_angle(rot_z(0.3), rot_z(-0.2)) - 0.5) < 1e-12


def test_transform_inverse_round_trip():
    rng = np.random.default_rng(0)
    t = make_transform(rpy_to_matrix(*rng.uniform(-1, 1, 3)), rng.uniform(-1, 1, 3))
    pts = rng.normal(size=(10, 3))
    np.testing.assert_allclose(transform_points(invert_transform(t), transform_points(t, pts)), pts, atol=1e-12)
