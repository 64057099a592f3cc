"""UR-10 inverse kinematics: closed form against the DH table, and the mink solver on random
reachable and unreachable 6-D targets, verified by an independent FK recompute."""


import numpy as np
import pytest

from lfd.robots.ur10 import (
    UR10,
    UR10IKSolver,
    ur10_analytic_ik,
    ur10_dh_fk,
    ur10_ik_seeds,
    ur10_tcp_world,
)
from lfd.sim.cell import Cell
from lfd.sim.transforms import rotation_angle
from lfd.tasks.ur10.push_geometry import push_pose, push_rotation


@pytest.fixture(scope="module")
def ik() -> UR10IKSolver:
    return UR10IKSolver(Cell.load("ur10"))


def _wrapped(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2 * np.pi) - np.pi


def test_closed_form_round_trip() -> None:
    """Every closed-form branch reproduces the pose; one of them is the joint vector we started from."""
    rng = np.random.default_rng(0)
    for _ in range(200):
        q = rng.uniform(-np.pi, np.pi, 6)
        t = ur10_dh_fk(q)
        sols = ur10_analytic_ik(t)
        assert 1 <= len(sols) <= 8
        for s in sols:
            assert np.abs(ur10_dh_fk(s.q) - t).max() < 1e-9
        assert any(np.all(np.abs(_wrapped(s.q - q)) < 1e-6) for s in sols)


def test_seeds_world_frame() -> None:
    q = np.array([0.3, -1.2, 1.4, -1.9, 1.4, 0.4])
    seeds = ur10_ik_seeds(ur10_tcp_world(q), q_ref=q)
    assert np.allclose(seeds[0], q, atol=1e-6)  # the nearest branch is q itself


def _random_reachable(rng: np.random.Generator, n: int) -> list[np.ndarray]:
    """Joint vectors whose whole chain hangs between the table (+5 cm) and the ceiling, tool below the base."""
    out = []
    while len(out) < n:
        q = rng.uniform([-np.pi, -np.pi, -np.pi, -np.pi, -np.pi, -np.pi], [np.pi, np.pi, np.pi, np.pi, np.pi, np.pi])
        frames = ur10_dh_fk(q, frames=True)
        z = 1.43 - frames[:, 2, 3]  # base z points down from 1.43 m
        tcp = ur10_tcp_world(q)[:3, 3]
        if np.all(z[1:] > 0.05) and np.all(z[1:] < 1.40) and 0.05 < tcp[2] < 1.3:
            out.append(q)
    return out


def _check_random_targets(ik: UR10IKSolver, n: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    ok, iters = 0, []
    for q in _random_reachable(rng, n):
        target = ur10_tcp_world(q)
        res = ik.solve(target[:3, 3], target[:3, :3])
        iters.append(res.iterations)
        got = ur10_tcp_world(res.q)  # independent FK recompute
        perr = np.linalg.norm(got[:3, 3] - target[:3, 3])
        oerr = rotation_angle(got[:3, :3], target[:3, :3])
        if res.success:
            assert perr <= 1e-3 and oerr <= np.deg2rad(1.0)
            assert np.all(res.q >= ik.lower - 1e-9) and np.all(res.q <= ik.upper + 1e-9)
            ok += 1
    assert ok >= 0.99 * n
    # Solve time is a figure of benchmarks/foundation_benchmark.py (goal < 5 ms), not of a test: a timed
    # assertion fails on a loaded machine. What the test can hold is the solver's work: few iterations.
    assert np.median(iters) <= 5


def test_ik_random_reachable_short(ik: UR10IKSolver) -> None:
    _check_random_targets(ik, 50, seed=1)


@pytest.mark.slow
def test_ik_random_reachable_200(ik: UR10IKSolver) -> None:
    _check_random_targets(ik, 200, seed=2)


def test_ik_unreachable(ik: UR10IKSolver) -> None:
    """50 targets beyond reach (1.7-2.5 m from the shoulder; the longest reach is ~1.57 m) are all
    reported unreachable."""
    rng = np.random.default_rng(4)
    shoulder = np.array([0.0, 0.06, 1.43 - 0.1273])
    for _ in range(50):
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        p = shoulder + rng.uniform(1.7, 2.5) * d
        rot = ur10_tcp_world(rng.uniform(-np.pi, np.pi, 6))[:3, :3]
        res = ik.solve(p, rot)
        assert not res.success
        assert res.position_error_m > 1e-3
        assert "unreachable" in res.reason


def _line_has_closed_form(ik: UR10IKSolver, x: float, y: float, z: float, theta: float, n: int = 5) -> bool:
    """The study's push line through (x, y, z) along ``theta``, from 10 cm behind to 10 cm past the point,
    has a closed-form IK solution at ``n`` points."""
    rot = push_rotation(theta)
    d = np.array([np.cos(theta), np.sin(theta), 0.0])
    return all(ik.closed_form_seeds(np.array([x, y, z]) + s * d, rot) for s in np.linspace(-0.1, 0.1, n))


def test_warm_start_along_push_line(ik: UR10IKSolver) -> None:
    """Warm-started solves along a 20 cm push line take one iteration each and stay on one branch."""
    theta = 2.3
    obj = np.array([0.35, 0.35, 0.03])
    d = np.array([np.cos(theta), np.sin(theta), 0.0])
    assert _line_has_closed_form(ik, *obj, theta)
    p, rot = push_pose(*(obj - 0.1 * d), theta)
    res = ik.solve(p, rot)
    assert res.success
    q_prev = res.q
    for s in np.linspace(-0.1, 0.1, 41)[1:]:
        res = ik.solve(obj + s * d, rot, q0=q_prev)
        assert res.success and res.iterations <= 2
        assert np.max(np.abs(res.q - q_prev)) < 0.05  # continuous: no branch switch
        q_prev = res.q


def test_push_reachability_pattern(ik: UR10IKSolver) -> None:
    """Known IK failure zone: pushing radially away from the arm's axis close to it."""
    assert not _line_has_closed_form(ik, 0.0, 0.3, 0.03, np.pi / 2)  # away from the axis at (0, 0.06)
    assert _line_has_closed_form(ik, 0.0, 0.3, 0.03, -np.pi / 2)  # toward it
    assert _line_has_closed_form(ik, 0.3, 0.3, 0.03, np.pi)  # sideways


def test_generic_fallbacks(ik: UR10IKSolver) -> None:
    """Position-only targets still go through the generic solver."""
    q = np.array([0.2, -1.4, 1.3, -1.5, 1.5, 0.0])
    p = ur10_tcp_world(q)[:3, 3]
    res = ik.solve(p, q0=q + 0.05)
    assert res.success and np.linalg.norm(ik.fk(res.q)[0] - p) < 1e-3
    assert UR10.tool_site == "ur10_tcp"
