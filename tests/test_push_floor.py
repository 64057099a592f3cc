"""The repeatability floor: the pooled spread against hand-computed and sampled truth, the push-frame split,
the bootstrap over start states, and the experiment's options, quaternion turn and report (no simulation)."""

import numpy as np
import pytest

from lfd.errors import InvalidInputError
from lfd.learn.push_floor import bootstrap_over_groups, floor_summary, pooled_spread, push_frame_residuals


def test_pooled_spread_by_hand():
    groups = ["a", "a", "b", "b", "b", "c"]  # c: one point, no information
    pts = np.array([[0, 0], [2, 0], [0, 0], [0, 0], [0, 3], [9, 9]], dtype=float)
    # a: mean (1, 0), squares 1 + 1; b: mean (0, 1), squares 1 + 1 + 4; dof 1 + 2
    assert pooled_spread(groups, pts) == pytest.approx(np.sqrt(8 / 3))
    assert np.isnan(pooled_spread([0, 1], pts[:2]))


def test_pooled_spread_recovers_the_scatter_of_sampled_repeats():
    rng = np.random.default_rng(3)
    sigma = 0.004  # per axis: E|e - mu|^2 = 2 sigma^2
    means = rng.uniform(-0.5, 0.5, (300, 2))
    groups = np.repeat(np.arange(300), 5)
    pts = means[groups] + rng.normal(0, sigma, (1500, 2))
    assert pooled_spread(groups, pts) == pytest.approx(sigma * np.sqrt(2), rel=0.04)
    lo, hi = bootstrap_over_groups(groups, pts, n_boot=500, rng=np.random.default_rng(1))
    assert lo < sigma * np.sqrt(2) < hi and hi - lo < 0.15 * sigma * np.sqrt(2)
    assert np.isnan(bootstrap_over_groups([0, 0], pts[:2])[0])


def test_push_frame_split_along_and_across():
    groups = [0, 0, 1, 1]
    theta = np.full(4, np.pi / 2)  # pushing along +y
    pts = np.array([[0, 0.01], [0, -0.01], [0.5, 0.5], [0.52, 0.5]])  # group 0 scatters along, 1 across
    res = push_frame_residuals(groups, pts, theta)
    np.testing.assert_allclose(np.abs(res), [[0.01, 0], [0.01, 0], [0, 0.01], [0, 0.01]], atol=1e-12)
    s = floor_summary(groups, pts, theta, n_boot=50)
    assert s["along_m"] == pytest.approx(np.sqrt(2e-4 / 2)) and s["across_m"] == pytest.approx(np.sqrt(2e-4 / 2))
    assert s["floor_m"] == pytest.approx(np.hypot(s["along_m"], s["across_m"]))
    assert s["groups"] == 2 and s["pushes"] == 4


def test_bad_points_are_refused():
    with pytest.raises(InvalidInputError, match="expected shape"):
        pooled_spread([0, 0, 1], np.zeros((2, 2)))
    with pytest.raises(InvalidInputError, match="NaN"):
        pooled_spread([0, 0], np.array([[0.0, np.nan], [0.0, 0.0]]))


def test_floor_options_turn_and_report():
    from lfd.tasks.ur10.floor import FloorConfig, _turned, _yaw, _yaw_quat, floor_report

    with pytest.raises(InvalidInputError, match="repeats"):
        FloorConfig("brick", "wood", "x", repeats=1).validate()
    with pytest.raises(InvalidInputError, match="push lengths"):
        FloorConfig("brick", "wood", "x", distances=(0.5,)).validate()
    assert _yaw(_turned(_yaw_quat(0.3), 0.05)) == pytest.approx(0.35)
    rows = []
    for s, (end, d) in enumerate([((0.1, 0.0), 0.10), ((0.0, 0.2), 0.10), ((0.3, 0.3), 0.05)]):
        for r, off in enumerate((-0.002, 0.002)):
            e = [end[0] + off, end[1], 0.03]
            rows.append({"state": s, "repeat": r, "theta": 0.0, "distance": d, "executed": True, "toppled": False,
                         "stuck": False, "slipped": False, "start_true": [0.0, 0.0, 0.03],
                         "start_vision": [0.001, 0.0, 0.03], "end_true": e, "end_vision": e})
    rows.append({"state": 3, "no_state": True})
    rep = floor_report(rows, n_boot=50)
    assert rep["usable"] == 6 and rep["states_without_a_plannable_push"] == 1
    for key in ("0.10", "0.05", "all"):  # every repeat 2 mm along the push from its state's mean
        assert rep["by_distance"][key]["floor_m"] == pytest.approx(0.002 * np.sqrt(2))
        assert rep["by_distance"][key]["across_m"] == pytest.approx(0.0, abs=1e-12)
    assert rep["by_distance"]["all"]["vision_err_start_median_m"] == pytest.approx(0.001)


def test_a_finished_floor_run_resumes_without_simulating_and_refuses_other_options(tmp_path):
    import json

    from lfd.errors import DataFileError
    from lfd.tasks.ur10.floor import FloorConfig, run_floor

    cfg = FloorConfig("brick", "wood", str(tmp_path), states=2, repeats=2)
    (tmp_path / "options.json").write_text(json.dumps(cfg.options()))
    rows = [{"state": 0, "repeat": r, "distance": 0.1} for r in range(2)] + [{"state": 1, "no_state": True}]
    (tmp_path / "rows.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows) + '{"state": 2, "rep')
    assert run_floor(cfg) == rows  # every state done: no cell is loaded; the cut-off line is dropped
    assert (tmp_path / "rows.jsonl").read_text().count("\n") == 3
    with pytest.raises(DataFileError, match="other options"):
        run_floor(FloorConfig("brick", "wood", str(tmp_path), states=2, repeats=3))
