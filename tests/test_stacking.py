"""Stacking-order planner: properties checked without physics."""

from itertools import permutations

import numpy as np
import pytest

from lfd.errors import InvalidInputError
from lfd.plan.stacking import BlockGeometry, plan_stack
from lfd.sim.katana_scene import BLOCKS, TOWER_ORDER
from lfd.tasks.katana.tower import block_geometry

CATALOGUE = [block_geometry(BLOCKS[n]) for n in BLOCKS]


def _brute_force_height(blocks, need):
    """Tallest tower over every ordered subset that keeps flat supports and the in-radius."""
    best = 0.0
    for k in range(1, len(blocks) + 1):
        for order in permutations(blocks, k):
            ok = all(a.flat_top and min(a.top_inradius, b.bottom_inradius) >= need
                     for a, b in zip(order[:-1], order[1:], strict=True))
            if ok:
                best = max(best, sum(b.height for b in order))
    return best


def test_height_strategy_on_the_catalogue_builds_the_known_tower():
    for shuffle in range(5):
        blocks = list(np.random.default_rng(shuffle).permutation(CATALOGUE))
        plan = plan_stack(blocks)
        assert plan.order == TOWER_ORDER  # largest flat top first, the prism last
        assert plan.feasible
        assert plan.height == pytest.approx(sum(BLOCKS[n].height for n in BLOCKS))
        assert "largest flat top" in plan.steps[0].reason
        assert "no flat top" in plan.steps[-1].reason


def test_prism_only_last_and_every_interface_has_the_margin():
    rng = np.random.default_rng(3)
    for _ in range(20):
        k = int(rng.integers(1, 6))
        blocks = list(rng.permutation(CATALOGUE)[:k])
        plan = plan_stack(blocks, margin=0.005, placement_error=0.003)
        names = plan.order
        for i, s in enumerate(plan.steps):
            if i < len(names) - 1:
                assert BLOCKS[s.name].shape != "prism"
            if i > 0:
                assert s.contact_inradius >= plan.required_inradius
        assert plan.height == pytest.approx(_brute_force_height(blocks, plan.required_inradius))


def test_a_stricter_margin_leaves_the_narrow_block_out_with_a_reason():
    plan = plan_stack(CATALOGUE, margin=0.012, placement_error=0.003)  # needs 18 mm: the 30 mm cube fails
    assert "block_small_cube" not in plan.order
    assert "in-radius" in plan.left_out["block_small_cube"]
    assert plan.height == pytest.approx(_brute_force_height(CATALOGUE, 0.018))


def test_reach_limit_caps_the_tower():
    plan = plan_stack(CATALOGUE, max_support_z=0.08)
    assert all(s.support_z <= 0.08 for s in plan.steps)
    assert len(plan.order) < len(CATALOGUE)


def test_given_and_random_are_checked_not_fixed():
    given = plan_stack(list(reversed([block_geometry(BLOCKS[n]) for n in TOWER_ORDER])), "given")
    assert given.order[0] == "block_prism"
    assert not given.feasible and "no flat top" in given.steps[1].reason
    a = plan_stack(CATALOGUE, "random", rng=np.random.default_rng(5))
    b = plan_stack(CATALOGUE, "random", rng=np.random.default_rng(5))
    assert a.order == b.order and sorted(a.order) == sorted(BLOCKS)


def test_replan_continues_on_the_standing_base():
    base = [block_geometry(BLOCKS["block_brick"]), block_geometry(BLOCKS["block_cube"])]
    rest = [block_geometry(BLOCKS[n]) for n in ("block_prism", "block_small_cube")]
    plan = plan_stack(rest, base=base)
    assert plan.order == ("block_small_cube", "block_prism")
    assert plan.steps[0].support_z == pytest.approx(0.075)


def test_bad_input():
    with pytest.raises(InvalidInputError, match="Available strategies"):
        plan_stack(CATALOGUE, "tallest")
    with pytest.raises(InvalidInputError, match="duplicate"):
        plan_stack([CATALOGUE[0], CATALOGUE[0]])
    assert plan_stack([]).order == ()
    assert BlockGeometry("x", 0.01, 0.0, 0.01, 0.0).flat_top is False
