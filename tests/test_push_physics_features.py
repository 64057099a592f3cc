"""Camera features of a push against the geometry of a known synthetic footprint."""

from __future__ import annotations

import numpy as np
import pytest

from lfd.errors import InvalidInputError
from lfd.learn.push_features import camera_features, feature_matrix, fill_missing


def box_points(half_x: float, half_y: float, yaw: float, centre: tuple[float, float], n: int = 4000) -> np.ndarray:
    rng = np.random.default_rng(0)
    local = rng.uniform([-half_x, -half_y], [half_x, half_y], size=(n, 2))
    c, s = np.cos(yaw), np.sin(yaw)
    xy = local @ np.array([[c, s], [-s, c]]) + np.asarray(centre)
    return np.column_stack([xy, np.full(n, 0.02)])


def test_a_box_pushed_on_its_short_face_shows_its_depth_extent_and_a_square_face() -> None:
    pts = box_points(0.04, 0.02, yaw=np.pi / 2, centre=(0.3, -0.1))
    f = camera_features(pts, (0.3, -0.1), theta=np.pi / 2, distance=0.1, yaw=np.pi / 2)
    # the 2nd percentile of points spread evenly over the 8 cm along the push: 2 % of 8 cm inside the face
    assert f["contact depth"] == pytest.approx(0.04 - 0.02 * 0.08, abs=1e-3)
    assert f["contact side"] == pytest.approx(0.0, abs=2e-3)
    assert f["face slope"] == pytest.approx(0.0, abs=0.05)
    assert f["extent along"] == pytest.approx(0.08, abs=4e-3)
    assert f["extent across"] == pytest.approx(0.04, abs=3e-3)
    assert (f["cos 2phi"], f["sin 2phi"]) == pytest.approx((1.0, 0.0))
    assert f["push length"] == 0.1


def test_a_turned_box_shows_the_slope_of_its_face_and_the_side_met_first() -> None:
    # the long axis turned +30 deg from the push: the rearmost corner lies right of the push line (y < 0)
    # and the face behind it recedes to the left
    pts = box_points(0.04, 0.02, yaw=np.radians(60), centre=(0.0, 0.0))
    f = camera_features(pts, (0.0, 0.0), theta=np.radians(30), distance=0.1)
    assert f["contact side"] < 0
    assert f["face slope"] > 0
    assert (f["cos 2phi"], f["sin 2phi"]) == (0.0, 0.0)  # unknown yaw


def test_too_few_points_give_nan_and_the_training_mean_fills_them() -> None:
    f = camera_features(np.zeros((3, 3)), (0.0, 0.0), 0.0, 0.1)
    assert np.isnan(f["contact depth"]) and np.isnan(f["extent along"])
    good = camera_features(box_points(0.04, 0.02, 0.0, (0, 0)), (0.0, 0.0), 0.0, 0.1)
    x = feature_matrix([good, f], ("contact", "footprint"))
    tr, te = fill_missing(x[:1], x[1:])
    np.testing.assert_allclose(te, tr)
    with pytest.raises(InvalidInputError, match="available"):
        feature_matrix([good], ("colour",))
