"""Protocol metrics: RMSE, e_dot, DTW against brute-force definitions."""

import numpy as np
import pytest

from lfd.learn import dtw_distance, edot, velocity_rmse


def _dtw_naive(a, b):
    D = np.full((len(a) + 1, len(b) + 1), np.inf)
    D[0, 0] = 0
    for i in range(1, len(a) + 1):
        for j in range(1, len(b) + 1):
            D[i, j] = np.linalg.norm(a[i - 1] - b[j - 1]) + min(D[i - 1, j - 1], D[i - 1, j], D[i, j - 1])
    return D[-1, -1]


@pytest.mark.parametrize("shape", [(7, 11), (12, 5), (1, 4), (6, 6)])
def test_dtw_matches_naive(shape):
    rng = np.random.default_rng(sum(shape))
    a, b = rng.standard_normal((shape[0], 2)), rng.standard_normal((shape[1], 2))
    assert dtw_distance(a, b) == pytest.approx(_dtw_naive(a, b), rel=1e-12)
    assert dtw_distance(a, a) == 0.0


def test_rmse_and_edot():
    v = np.array([[1.0, 0.0], [0.0, 2.0], [0.0, 0.0]])
    p = np.array([[1.0, 1.0], [0.0, -2.0], [0.0, 0.0]])
    assert velocity_rmse(p, v) == pytest.approx((np.sqrt(0.5) + np.sqrt(8.0)) / 3)
    # third point has zero velocity: angle undefined, left out
    assert edot(p, v) == pytest.approx((abs(1 - np.cos(np.pi / 4)) + 2.0) / 2)


def test_wilson_interval_matches_known_values_and_stays_in_0_1():
    from lfd.learn.rates import wilson_interval

    lo, hi = wilson_interval(5, 10)
    assert abs(lo - 0.2366) < 1e-4 and abs(hi - 0.7634) < 1e-4  # the textbook value for 5 of 10
    assert wilson_interval(30, 30)[1] == 1.0 and 0.88 < wilson_interval(30, 30)[0] < 0.89
    assert wilson_interval(0, 10)[0] == 0.0
