"""Obstacle geometry (pure numpy): distances to oriented rectangles against hand-worked values, the shortest
obstacle-free path against the tangent-and-arc length of a rounded square, the planners' obstacle feasibility."""

import numpy as np
import pytest

from lfd.learn.push_baselines import MeanTravelBaseline
from lfd.plan.obstacle_clearance import (
    ClearanceSettings,
    Footprint,
    footprint_distance,
    goal_clearance_reason,
    obstacle_feasibility,
    segment_clearance,
    shortest_free_path,
)

SQUARE = Footprint((0.0, 0.0), (0.1, 0.05), 0.0)


def _all(s, th=None, d=None):
    return np.ones(len(np.atleast_2d(s)), dtype=bool)


def test_distance_to_an_oriented_rectangle_matches_hand_values():
    pts = [[0.0, 0.0], [0.2, 0.0], [0.0, 0.1], [0.13, 0.09]]
    np.testing.assert_allclose(footprint_distance(pts, [SQUARE]), [0.0, 0.1, 0.05, 0.05], atol=1e-12)
    turned = Footprint((1.0, 1.0), (0.1, 0.05), np.pi / 2)  # long side now along y
    np.testing.assert_allclose(footprint_distance([[1.0, 1.25], [1.15, 1.0]], [turned]), [0.15, 0.10], atol=1e-12)
    corners = turned.corners()
    np.testing.assert_allclose(np.sort(corners[:, 0]), [0.95, 0.95, 1.05, 1.05], atol=1e-12)
    assert np.isinf(footprint_distance([[0, 0]], [])[0])


def test_segment_clearance_is_the_closest_approach_along_the_segment():
    c = segment_clearance([[-0.5, 0.12]], [[0.5, 0.12]], [SQUARE], step=0.001)
    assert c[0] == pytest.approx(0.07, abs=1e-6)
    assert segment_clearance([[-0.5, 0.0]], [[0.5, 0.0]], [SQUARE])[0] == 0.0


def test_shortest_free_path_matches_the_tangent_and_arc_length_around_a_square():
    # around a 0.2 m square inflated by 0.05 m from (-0.3, 0) to (0.3, 0): two tangents to the rounded
    # corners' circles, two arcs and the straight top side
    sq = Footprint((0.0, 0.0), (0.1, 0.1), 0.0)
    band = 0.05
    pc = np.hypot(0.2, 0.1)
    tangent = np.sqrt(pc**2 - band**2)
    arc = (np.arctan2(0.1, 0.2) + np.arcsin(band / pc)) * band
    truth = 2 * (tangent + arc) + 0.2
    free = shortest_free_path((-0.3, 0.0), (0.3, 0.0), [sq], band, _all)
    assert free == pytest.approx(truth, rel=0.03)
    assert shortest_free_path((-0.3, 0.0), (0.3, 0.0), [], band, _all) == pytest.approx(0.6, abs=1e-9)
    wall = Footprint((0.0, 0.0), (0.02, 1.0), 0.0)  # cuts the grid in two
    assert np.isinf(shortest_free_path((-0.3, 0.0), (0.3, 0.0), [wall], band, _all))


class _Spread(MeanTravelBaseline):
    def predict_std(self, start_xy, theta, distance=None):
        return np.full((len(np.atleast_2d(start_xy)), 2), 0.02)


def test_obstacle_feasibility_refuses_pushes_into_an_obstacle_and_widens_with_the_spread():
    model = MeanTravelBaseline(0.10)  # every push moves the object 10 cm along its direction
    box = Footprint((0.2, 0.0), (0.05, 0.05), 0.0)
    st = ClearanceSettings(object_radius=0.04, clearance=0.02, spread_k=2.0, tool_radius=0.03, approach_offset=0.10,
                           tool_behind=0.0)
    feas = obstacle_feasibility(_all, model, [box], st)
    s = np.array([[0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.125]])
    th = np.array([0.0, np.pi, np.pi / 2, 0.0])
    ok = feas(s, th, np.full(4, 0.10))
    # toward the box: swept into it; away and sideways: clear; along y = 0.125 the object ends 9 cm from the box
    # (> its 6 cm band) and the tool line passes 9 cm from it (> 4 cm): allowed
    assert ok.tolist() == [False, True, True, True]
    wide = obstacle_feasibility(_all, _Spread(0.10), [box], st)(s, th, np.full(4, 0.10))
    assert wide.tolist() == [False, True, True, False]  # 6 cm + 2 x 2 cm > 9 cm
    assert obstacle_feasibility(_all, model, [], st) is _all


def test_a_start_near_an_obstacle_may_only_be_left_without_getting_closer():
    model = MeanTravelBaseline(0.10)
    box = Footprint((0.0, 0.0), (0.05, 0.05), 0.0)
    st = ClearanceSettings(object_radius=0.04, clearance=0.02, tool_radius=0.0, approach_offset=0.0, tool_behind=0.0)
    feas = obstacle_feasibility(_all, model, [box], st)
    s = np.array([[0.1, 0.0], [0.1, 0.0]])  # 5 cm from the box: inside the 6 cm band
    assert feas(s, np.array([0.0, np.pi]), np.full(2, 0.1)).tolist() == [True, False]


def test_a_goal_inside_or_next_to_an_obstacle_is_named():
    assert "inside the obstacle" in goal_clearance_reason((0.0, 0.0), [SQUARE], 0.06)
    assert "needs 6.0 cm" in goal_clearance_reason((0.14, 0.0), [SQUARE], 0.06)
    assert goal_clearance_reason((0.3, 0.0), [SQUARE], 0.06) == ""


def test_a_push_must_leave_the_gripper_room_at_its_end_unless_it_ends_at_the_goal():
    model = MeanTravelBaseline(0.10)
    box = Footprint((0.0, 0.2), (0.05, 0.05), 0.0)
    st = ClearanceSettings(object_radius=0.03, clearance=0.0, tool_radius=0.0, approach_offset=0.0, tool_behind=0.0,
                           end_room=0.08)
    s = np.array([[-0.15, 0.11], [-0.15, 0.11]])  # pushed along +x: the end (-0.05, 0.11) is 4 cm from the box
    th, d = np.zeros(2), np.full(2, 0.1)
    assert obstacle_feasibility(_all, model, [box], st)(s[:1], th[:1], d[:1]).tolist() == [False]
    at_goal = ClearanceSettings(**{**st.__dict__, "goal": (-0.05, 0.11), "goal_tolerance": 0.03})
    assert obstacle_feasibility(_all, model, [box], at_goal)(s[:1], th[:1], d[:1]).tolist() == [True]
    far = np.array([[-0.15, 0.0]])  # 15 cm from the box at its end: room
    assert obstacle_feasibility(_all, model, [box], st)(far, th[:1], d[:1]).tolist() == [True]
