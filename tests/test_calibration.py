"""Camera-to-robot calibration: exact recovery of a known similarity, robustness, the file round trip."""

from __future__ import annotations

import json

import numpy as np
import pytest

from lfd.errors import DataFileError, InvalidInputError
from lfd.io.calibration_file import load_calibration, save_calibration
from lfd.learn.calibration import (
    METHODS,
    Calibration,
    detect_flip,
    fit_calibration,
    fit_ransac,
    fit_two_stage,
    pixel_to_camera_plane,
    rotation_2d,
)

# A known overhead-camera map: 1.9 mm per pixel, rotated 90 deg, mirrored (v down), offset.
G, THETA, P = 0.0019, np.pi / 2, np.array([0.21, 0.61])


def _truth(uv: np.ndarray, flip: bool = True) -> np.ndarray:
    return G * pixel_to_camera_plane(uv, flip) @ rotation_2d(THETA).T + P


@pytest.fixture
def pairs() -> tuple[np.ndarray, np.ndarray]:
    uv = np.random.default_rng(3).uniform([40, 30], [600, 450], (8, 2))
    return uv, _truth(uv)


@pytest.mark.parametrize("method", METHODS)
def test_recovers_known_transform_without_noise(pairs, method):
    uv, xy = pairs
    cal = fit_calibration(uv, xy, method)
    assert cal.flip_v
    np.testing.assert_allclose(cal.params(), [G, THETA, *P], rtol=1e-9, atol=1e-9)
    assert cal.rms_m < 1e-9
    # Independent check: map fresh pixels and compare with the true model.
    fresh = np.random.default_rng(4).uniform(0, 640, (5, 2))
    np.testing.assert_allclose(cal.pixel_to_robot(fresh), _truth(fresh), atol=1e-9)
    np.testing.assert_allclose(cal.robot_to_pixel(cal.pixel_to_robot(fresh)), fresh, atol=1e-6)


@pytest.mark.parametrize("flip", [True, False])
def test_detects_handedness(pairs, flip):
    uv, _ = pairs
    xy = _truth(uv, flip)
    assert detect_flip(uv, xy) is flip
    assert fit_calibration(uv, xy, "umeyama").rms_m < 1e-9


def test_two_points_fit_exactly_and_two_stage_needs_no_angle_guess():
    uv = np.array([[100.0, 80.0], [500.0, 400.0]])
    cal = fit_two_stage(uv, _truth(uv), flip_v=True)
    np.testing.assert_allclose(cal.params(), [G, THETA, *P], atol=1e-9)
    with pytest.raises(InvalidInputError, match="at least 2"):
        fit_two_stage(uv[:1], _truth(uv[:1]))


def test_ransac_survives_a_wrong_point(pairs):
    uv, xy = pairs
    bad = xy.copy()
    bad[2] += [0.04, -0.03]  # block put 5 cm from where the arm was
    least = fit_calibration(uv, bad, "umeyama")
    robust = fit_ransac(uv, bad, rng=np.random.default_rng(0))
    assert not robust.inliers[2] and robust.inliers.sum() == 7
    np.testing.assert_allclose(robust.params(), [G, THETA, *P], atol=1e-9)
    assert least.rms_error_m(uv, xy) > 5e-3  # plain least squares is dragged off
    assert fit_calibration(uv, bad, "soft-l1").rms_error_m(uv, xy) < 0.5 * least.rms_error_m(uv, xy)


def test_noise_averages_out_with_more_points():
    rng = np.random.default_rng(0)
    val = rng.uniform(0, 640, (50, 2))
    errs = {}
    for n in (3, 30):
        e = []
        for _ in range(20):
            uv = rng.uniform([40, 30], [600, 450], (n, 2))
            cal = fit_calibration(uv + rng.normal(0, 1.0, uv.shape), _truth(uv), "umeyama")
            e.append(cal.rms_error_m(val, _truth(val)))
        errs[n] = np.mean(e)
    assert errs[30] < errs[3]


def test_file_round_trip(tmp_path, pairs):
    uv, xy = pairs
    cal = fit_calibration(uv, xy, "two-stage")
    path = save_calibration(tmp_path / "cal.json", cal, table_z=-0.12, camera="overhead")
    back = load_calibration(path)
    assert isinstance(back.calibration, Calibration)
    np.testing.assert_allclose(back.calibration.params(), cal.params())
    np.testing.assert_allclose(back.calibration.pixel_to_robot(uv), cal.pixel_to_robot(uv))
    assert back.table_z == pytest.approx(-0.12) and back.camera == "overhead"
    doc = json.loads(path.read_text())
    assert {"G", "cos_t", "sin_t", "Px", "Py"} <= set(doc)


def test_bad_files(tmp_path):
    with pytest.raises(DataFileError, match="not found"):
        load_calibration(tmp_path / "missing.json")
    (tmp_path / "junk.json").write_text("{not json")
    with pytest.raises(DataFileError, match="not valid JSON"):
        load_calibration(tmp_path / "junk.json")
    (tmp_path / "other.json").write_text('{"format": "lfd-calibration", "G": 1}')
    with pytest.raises(DataFileError, match="lacks keys"):
        load_calibration(tmp_path / "other.json")
    with pytest.raises(InvalidInputError, match="Available methods"):
        fit_calibration(np.zeros((3, 2)), np.zeros((3, 2)), "magic")
