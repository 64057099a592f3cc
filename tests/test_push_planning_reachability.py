"""Reachability map: HDF5 round trip, the planners' lookup, the heat map, and the grid of `lfd reachability`."""

import numpy as np
import pytest

from lfd.errors import DataFileError, InvalidInputError
from lfd.io.reachability_map import ReachabilityMap, load_reachability, save_reachability
from lfd.tasks.ur10.reachability import REASONS, ReachabilityConfig, grid, planned_points, summarize_map


def _map():
    x = y = np.array([-0.1, 0.0, 0.1])
    th = np.arange(4) * np.pi / 2
    code = np.zeros((3, 3, 4), dtype=np.int8)
    code[0, 0] = -1  # not computed
    code[1, 2, 1] = REASONS.index("approach_ik")  # at (0.1, 0.0) the push along +y fails
    return ReachabilityMap(x, y, th, code, REASONS, {"object": "brick", "step": 0.1})


def test_round_trip_and_lookup(tmp_path):
    m = _map()
    back = load_reachability(save_reachability(tmp_path / "r.h5", m))
    np.testing.assert_array_equal(back.code, m.code)
    assert back.reasons == REASONS and back.meta["object"] == "brick"
    # nearest grid point and nearest direction
    ok = back.feasible([[0.09, 0.01], [0.09, 0.01], [0.5, 0.5], [-0.1, -0.1]], [np.pi / 2 + 0.2, 0.1, 0.0, 0.0])
    assert ok.tolist() == [False, True, False, False]  # failing push, fine push, off the grid, not computed
    assert np.isnan(back.fraction[0, 0]) and back.fraction[1, 2] == 0.75
    assert back.reason_counts()["approach_ik"] == 1


def test_not_a_map_is_refused(tmp_path):
    with pytest.raises(DataFileError, match="not found"):
        load_reachability(tmp_path / "none.h5")
    import h5py

    with h5py.File(tmp_path / "other.h5", "w") as f:
        f.attrs["format"] = "something"
    with pytest.raises(DataFileError, match="not a reachability map"):
        load_reachability(tmp_path / "other.h5")


def test_heat_map_png(tmp_path):
    from lfd.viz.push_paths import plot_reachability

    assert plot_reachability(_map(), tmp_path / "r.png").stat().st_size > 5000


def test_grid_covers_the_pushable_region_every_step():
    g = grid(0.05)
    assert g[0] == pytest.approx(-0.95) and g[-1] == pytest.approx(0.95) and np.allclose(np.diff(g), 0.05)
    _, _, cells = planned_points(ReachabilityConfig("brick"))
    pts = np.array([[g[ix], g[iy]] for iy, ix in cells])
    assert np.all(np.linalg.norm(pts, axis=1) <= 0.6 + 1e-9) and len(cells) > 400
    s = summarize_map(_map())
    assert s["points_computed"] == 8 and s["directions"] == 4
    with pytest.raises(InvalidInputError, match="Available objects"):
        ReachabilityConfig("cube").validate()
