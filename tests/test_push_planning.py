"""Push planning library: inversion, the backward graph, A* backwards and forwards (pure numpy)."""

import numpy as np
import pytest

from lfd.plan.push_graph import (
    ExplicitPushGraph,
    PushEdge,
    PushGraph,
    affine_form,
    invert_push,
    longest_push,
    push_directions,
)
from lfd.plan.push_planner import PlannerConfig, aim_push, plan_forward, plan_inverse, plan_pushes


class LinearLaw:
    """A known push law, affine in the start: end = (I + B) start + R(theta) [a d + c, e]."""

    name = "linear-law"

    def __init__(self, uses_distance=False, a=1.0, c=0.03, e=0.01, B=((0.04, 0.01), (-0.02, 0.03))):
        self.uses_distance = uses_distance
        self.a, self.c, self.e, self.B = a, c, e, np.asarray(B, dtype=float)

    def predict(self, start_xy, theta, distance=None):
        s = np.atleast_2d(np.asarray(start_xy, dtype=float))
        th = np.broadcast_to(np.asarray(theta, dtype=float), (len(s),))
        d = np.full(len(s), 0.10) if distance is None or not self.uses_distance else \
            np.broadcast_to(np.asarray(distance, dtype=float), (len(s),))
        along, side = self.a * d + self.c, np.full(len(s), self.e)
        u = np.stack([np.cos(th), np.sin(th)], axis=1)
        n = np.stack([-np.sin(th), np.cos(th)], axis=1)
        out = s + s @ self.B.T + along[:, None] * u + side[:, None] * n
        return out[0] if np.ndim(start_xy) == 1 else out

    def predict_std(self, start_xy, theta, distance=None):
        return None


class WavyLaw(LinearLaw):
    """Not affine in the start: the linear law plus a smooth 1 cm ripple."""

    name = "wavy-law"

    def predict(self, start_xy, theta, distance=None):
        out = np.atleast_2d(super().predict(start_xy, theta, distance))
        s = np.atleast_2d(np.asarray(start_xy, dtype=float))
        out = out + 0.01 * np.stack([np.sin(4 * s[:, 1]), np.cos(3 * s[:, 0])], axis=1)
        return out[0] if np.ndim(start_xy) == 1 else out


def test_inversion_of_a_linear_model_is_exact_and_maps_back_to_the_goal():
    m = LinearLaw()
    goal = np.array([0.2, -0.35])
    th = push_directions()
    assert affine_form(m, th).deviation < 1e-12
    inv = invert_push(m, goal, th)
    assert inv.method == "affine" and inv.solved.all() and len(inv.start) == 32
    np.testing.assert_allclose(m.predict(inv.start, th), np.tile(goal, (32, 1)), atol=1e-12)
    # each start lies behind the goal along its push (the push carries the object 13 cm forward)
    back = goal - inv.start
    assert np.all(back @ np.array([1.0, 0.0]) * np.cos(th) + back[:, 1] * np.sin(th) > 0.1)


def test_inversion_of_a_nonlinear_model_is_numeric_and_maps_back_to_the_goal():
    m = WavyLaw()
    goal = np.array([-0.3, 0.25])
    th = push_directions()
    inv = invert_push(m, goal, th)
    assert inv.method == "newton" and inv.solved.all()
    np.testing.assert_allclose(m.predict(inv.start, th), np.tile(goal, (32, 1)), atol=1e-4)


def test_astar_finds_the_known_optimum_on_a_hand_made_push_graph():
    # the object is at node 5; the goal is node 0. Paths: 5 -> 4 -> 3 -> 2 -> 0 (4 pushes) and
    # 5 -> 1 -> 0 (2 pushes); 5 -> 6 is a dead end.
    pos = [[0, 0], [0.1, 0.0], [0.0, 0.1], [0.0, 0.2], [0.0, 0.3], [0.2, 0.0], [0.3, 0.0]]
    edges = [PushEdge(5, 4, 1.0, 0.1), PushEdge(4, 3, 1.1, 0.1), PushEdge(3, 2, 1.2, 0.1), PushEdge(2, 0, 1.3, 0.1),
             PushEdge(5, 1, 2.0, 0.1), PushEdge(1, 0, 2.1, 0.1), PushEdge(5, 6, 3.0, 0.1)]
    graph = ExplicitPushGraph(pos, edges)
    cfg = PlannerConfig(aim=False, match=0.001, region_points=np.array(pos, dtype=float))
    res = plan_inverse(LinearLaw(), [0.2, 0.0], [0, 0], config=cfg, graph=graph)
    assert res.success and res.n_pushes == 2
    assert [p.theta for p in res.pushes] == [2.0, 2.1]
    np.testing.assert_allclose(res.path, [[0.2, 0.0], [0.1, 0.0], [0.0, 0.0]])
    # without the short cut's first push the next best plan is the long one
    res = plan_inverse(LinearLaw(), [0.2, 0.0], [0, 0], config=cfg, graph=graph, exclude_first=[(2.0, 0.1)])
    assert res.success and res.n_pushes == 4 and res.pushes[0].theta == 1.0


def test_heuristic_is_admissible():
    m = LinearLaw()
    pts = np.random.default_rng(0).uniform(-0.5, 0.5, (50, 2))
    th = push_directions()
    L = longest_push(m, pts, th, margin=1.0)
    moves = np.linalg.norm(m.predict(np.repeat(pts, 32, axis=0), np.tile(th, 50)) - np.repeat(pts, 32, axis=0),
                           axis=1)
    assert moves.max() == pytest.approx(L)


def test_graph_nodes_map_to_their_successors():
    m = LinearLaw()
    g = PushGraph(m, [0.1, 0.3], merge=1e-6)
    g.expand(2)
    assert len(g) == 1 + 32 + 32 * 32
    for node in (0, 5, 17):
        for e in g.predecessors(node):
            np.testing.assert_allclose(m.predict(g.position(e.source), e.theta), g.position(node), atol=1e-10)


def test_feasibility_removes_pushes_from_the_graph():
    m = LinearLaw()
    g = PushGraph(m, [0.0, 0.0], feasible=lambda s, t, d: s[:, 0] > 0)  # only starts with x > 0
    edges = g.predecessors(0)
    assert 0 < len(edges) < 32
    assert all(g.position(e.source)[0] > 0 for e in edges)


def _region(s, t, d):
    return np.linalg.norm(s, axis=1) <= 0.6


@pytest.mark.parametrize("planner", ["inverse", "forward"])
def test_plans_follow_the_model_to_the_goal(planner):
    m = LinearLaw()
    obj, goal = np.array([-0.3, -0.2]), np.array([0.25, 0.2])
    cfg = PlannerConfig(aim=False, match=0.01, tolerance=0.01)
    res = plan_pushes(planner, m, obj, goal, config=cfg, feasible=_region)
    assert res.success, res.reason
    # direct line: 68 cm at about 13 cm per push -> at least 6 pushes
    assert 6 <= res.n_pushes <= 7
    # executing the plan on the model (the truth here) ends within tolerance of the goal (+ the match)
    pos = obj
    for p in res.pushes:
        pos = m.predict(pos, p.theta, p.distance)
    assert np.linalg.norm(pos - goal) <= cfg.tolerance + cfg.match + 1e-9


def test_inverse_and_forward_agree_on_the_push_count():
    m = LinearLaw()
    rng = np.random.default_rng(4)
    cfg = PlannerConfig(aim=False, match=0.015, tolerance=0.015)
    for _ in range(5):
        obj, goal = rng.uniform(-0.4, 0.4, 2), rng.uniform(-0.4, 0.4, 2)
        a = plan_inverse(m, obj, goal, config=cfg, feasible=_region)
        b = plan_forward(m, obj, goal, config=cfg, feasible=_region)
        assert a.success and b.success
        assert abs(a.n_pushes - b.n_pushes) <= 1


def test_push_length_as_a_planning_variable_saves_pushes():
    m = LinearLaw(uses_distance=True)
    obj, goal = np.array([0.0, -0.3]), np.array([0.0, -0.21])  # 9 cm: less than one 10 cm push (13 cm)
    fixed = plan_inverse(m, obj, goal, config=PlannerConfig(match=0.01))
    free = plan_inverse(m, obj, goal, config=PlannerConfig(match=0.01, distances=(0.04, 0.06, 0.08, 0.10, 0.12),
                                                           distance_bounds=(0.04, 0.12)))
    assert fixed.success and free.success
    assert free.n_pushes == 1 < fixed.n_pushes
    end = m.predict(obj, free.pushes[0].theta, free.pushes[0].distance)
    assert np.linalg.norm(end - goal) < 0.01


def test_aiming_the_first_push_never_misses_more():
    m = LinearLaw(uses_distance=True)
    s, target = np.array([0.1, 0.1]), np.array([0.1, 0.25])
    th, d, miss = aim_push(m, s, target, np.pi / 2 - 0.15, 0.10, span=np.deg2rad(12), distance_bounds=(0.04, 0.12))
    planned = np.linalg.norm(m.predict(s, np.pi / 2 - 0.15, 0.10) - target)
    assert miss <= planned and miss < 0.01
    assert np.linalg.norm(m.predict(s, th, d) - target) == pytest.approx(miss)


def test_unreachable_goal_gives_no_plan_with_a_reason():
    m = LinearLaw()
    res = plan_inverse(m, [0.0, -0.3], [0.0, 0.3], config=PlannerConfig(max_expansions=200),
                       feasible=lambda s, t, d: s[:, 1] < -0.25)  # nothing may start above y = -0.25
    assert not res.success and "no plan" in res.reason
    res = plan_forward(m, [0.0, -0.3], [0.0, 0.3],
                       feasible=lambda s, t, d: (s[:, 1] < -0.25) & (np.linalg.norm(s, axis=1) < 0.6))
    assert not res.success and "unreachable" in res.reason
