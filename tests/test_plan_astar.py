"""A* against brute-force Dijkstra (scipy) on random grids, and its failure modes."""

import numpy as np
import pytest
from scipy.sparse import lil_matrix
from scipy.sparse.csgraph import dijkstra

from lfd.plan import astar


def grid_problem(seed, n=12, p_wall=0.25):
    rng = np.random.default_rng(seed)
    free = rng.uniform(size=(n, n)) > p_wall
    free[0, 0] = free[-1, -1] = True

    def neighbours(s):
        i, j = s
        for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (-1, -1), (1, -1), (-1, 1)):
            a, b = i + di, j + dj
            if 0 <= a < n and 0 <= b < n and free[a, b]:
                yield (a, b), (di, dj), float(np.hypot(di, dj))

    return free, neighbours


@pytest.mark.parametrize("seed", range(8))
def test_astar_cost_equals_dijkstra(seed):
    n = 12
    free, neighbours = grid_problem(seed, n)
    graph = lil_matrix((n * n, n * n))
    for i in range(n):
        for j in range(n):
            if free[i, j]:
                for (a, b), _, c in neighbours((i, j)):
                    graph[i * n + j, a * n + b] = c
    truth = dijkstra(graph.tocsr(), indices=0)[n * n - 1]
    goal = (n - 1, n - 1)
    res = astar((0, 0), lambda s: s == goal, neighbours, lambda s: float(np.hypot(goal[0] - s[0], goal[1] - s[1])))
    if np.isinf(truth):
        assert not res.success and "unreachable" in res.reason
    else:
        assert res.success
        assert res.cost == pytest.approx(truth)
        assert res.states[0] == (0, 0) and res.states[-1] == goal
        assert len(res.actions) == len(res.states) - 1
        # the actions replay the path
        pos = np.array(res.states[0])
        for a in res.actions:
            pos = pos + a
        assert tuple(pos) == goal


def test_heuristic_reduces_expansions():
    _, neighbours = grid_problem(0, p_wall=0.0)
    goal = (11, 11)
    blind = astar((0, 0), lambda s: s == goal, neighbours)
    informed = astar((0, 0), lambda s: s == goal, neighbours, lambda s: float(np.hypot(11 - s[0], 11 - s[1])))
    assert informed.cost == pytest.approx(blind.cost)
    assert informed.expanded < blind.expanded


def test_expansion_limit_and_negative_costs():
    res = astar(0, lambda s: False, lambda s: [(s + 1, "+1", 1.0)], max_expansions=50)
    assert not res.success and "gave up" in res.reason
    with pytest.raises(ValueError, match="negative edge cost"):
        astar(0, lambda s: s == 2, lambda s: [(s + 1, "+1", -1.0)])
