"""Held-out scoring against known truth: RMSE and NMSE by hand, NMSE 1 for the mean displacement, bootstrap
intervals that cover the sampling distribution's truth, paired ratios, group resampling, bad input."""

import numpy as np
import pytest

from lfd.errors import InvalidInputError
from lfd.learn.push_scoring import intervals_disjoint, nmse, resample_indices, rmse, score_table


def test_rmse_and_nmse_by_hand():
    start = np.zeros((2, 2))
    end = np.array([[0.1, 0.0], [0.3, 0.0]])  # displacements 0.1 and 0.3: variance sum 2 * 0.1^2
    pred = np.array([[0.1, 0.1], [0.3, 0.0]])
    assert rmse(pred, end) == pytest.approx(np.sqrt(0.01 / 2))
    assert nmse(pred, end, start) == pytest.approx(0.01 / 0.02)
    mean_disp = start + (end - start).mean(axis=0)
    assert nmse(mean_disp, end, start) == pytest.approx(1.0)
    assert nmse(end, end, start) == 0.0
    # push frame: pushes along +x and +y travelling 0.3 and 0.1 m vary by 0.1 m about their mean travel
    th = np.array([0.0, np.pi / 2])
    pred2 = start + np.array([[0.1, 0.0], [0.0, 0.1]])  # the mean push-frame travel of pushes of 0.1 and 0.3
    end3 = np.array([[0.3, 0.0], [0.0, 0.1]])
    assert nmse(pred2 + [[0.1, 0.0], [0.0, 0.1]], end3, start, th) == pytest.approx(1.0)


def test_bootstrap_intervals_cover_the_truth_and_ratios_are_paired():
    rng = np.random.default_rng(0)
    n, s1, s2 = 400, 0.01, 0.02  # per-axis error std of two models: RMSE sqrt(2) s
    start = rng.uniform(-0.4, 0.4, (n, 2))
    end = start + rng.normal(0.05, 0.03, (n, 2))
    preds = {"a": end + rng.normal(0, s1, (n, 2)), "b": end + rng.normal(0, s2, (n, 2))}
    t = score_table(start, end, preds, reference="b", n_boot=1000, rng=np.random.default_rng(1))
    a, b = t["models"]["a"], t["models"]["b"]
    assert a["rmse_ci_m"][0] < np.sqrt(2) * s1 < a["rmse_ci_m"][1]
    assert b["rmse_ci_m"][0] < np.sqrt(2) * s2 < b["rmse_ci_m"][1]
    assert a["ratio_ci"][0] < 0.5 < a["ratio_ci"][1] and b["ratio_to_reference"] == 1.0
    assert intervals_disjoint(a["rmse_ci_m"], b["rmse_ci_m"])
    # NMSE: mean squared error over the displacement variance (2 * 0.03^2 per push)
    assert a["nmse"] == pytest.approx(2 * s1**2 / (2 * 0.03**2), rel=0.2)
    assert a["nmse_ci"][0] < a["nmse"] < a["nmse_ci"][1]


def test_interval_coverage_over_repeated_samples():
    rng = np.random.default_rng(5)
    hits = 0
    for _ in range(60):
        end = rng.normal(0, 0.05, (120, 2))
        pred = end + rng.normal(0, 0.01, (120, 2))
        lo, hi = score_table(np.zeros((120, 2)), end, {"m": pred}, n_boot=300, rng=rng)["models"]["m"]["rmse_ci_m"]
        hits += lo < np.sqrt(2) * 0.01 < hi
    assert 50 <= hits <= 60  # a 95 % interval: about 57 of 60


def test_group_resampling_keeps_groups_whole():
    groups = np.repeat([10, 20, 30], [2, 3, 1])
    for idx in resample_indices(6, 20, np.random.default_rng(2), groups):
        labels = groups[idx]
        for g, size in ((10, 2), (20, 3), (30, 1)):
            assert np.sum(labels == g) % size == 0


def test_bad_input_is_refused():
    with pytest.raises(InvalidInputError, match="expected shape"):
        rmse(np.zeros((3, 2)), np.zeros((2, 2)))
    with pytest.raises(InvalidInputError, match="NaN"):
        rmse(np.array([[np.nan, 0.0]]), np.zeros((1, 2)))
    with pytest.raises(InvalidInputError, match="reference"):
        score_table(np.zeros((2, 2)), np.ones((2, 2)), {"m": np.ones((2, 2))}, reference="x")
