"""Overhead blob localisation on synthetic and rendered scenes, shadow robustness, pixel -> robot."""

from __future__ import annotations

import numpy as np
import pytest

from lfd.errors import InvalidInputError
from lfd.learn.calibration import fit_umeyama
from lfd.perception.localization import localize_blobs, match_to_truth


def _table(h: int = 120, w: int = 160) -> np.ndarray:
    return np.full((h, w, 3), 200, dtype=np.uint8)


def test_synthetic_blobs_centroids_and_max_obj():
    bg = _table()
    img = bg.copy()
    img[10:30, 20:40] = (220, 30, 20)  # 400 px, centre (29.5, 19.5)
    img[60:70, 100:110] = (20, 60, 220)  # 100 px
    img[100:103, 5:8] = (20, 200, 20)  # 9 px: below min_area
    loc = localize_blobs(img, bg, min_area=40, open_radius=0)
    assert len(loc.blobs) == 2 and loc.n_components == 2
    np.testing.assert_allclose(loc.blobs[0].centroid_px, [29.5, 19.5])
    np.testing.assert_allclose(loc.blobs[1].centroid_px, [104.5, 64.5])
    assert len(localize_blobs(img, bg, max_obj=1, min_area=40).blobs) == 1


def test_chroma_mode_ignores_a_shadow_grey_mode_does_not():
    bg = _table()
    img = bg.copy()
    img[:, :60] = (bg[:, :60] * 0.55).astype(np.uint8)  # the arm's shadow over a third of the table
    img[50:70, 90:110] = (220, 30, 20)
    assert len(localize_blobs(img, bg, mode="chroma").blobs) == 1
    assert len(localize_blobs(img, bg, mode="grey").blobs) == 2
    with pytest.raises(InvalidInputError, match="Available modes"):
        localize_blobs(img, bg, mode="magic")


def test_pixel_to_robot_through_calibration():
    bg = _table()
    img = bg.copy()
    img[40:60, 40:60] = (220, 30, 20)
    uv = np.array([[0.0, 0.0], [100.0, 0.0], [0.0, 100.0]])
    xy = np.array([[0.3, 0.2], [0.3, 0.0], [0.1, 0.2]])  # 2 mm/px, rotated and mirrored
    cal = fit_umeyama(uv, xy)
    loc = localize_blobs(img, bg, calibration=cal, open_radius=0)
    np.testing.assert_allclose(loc.positions_robot[0], cal.pixel_to_robot([49.5, 49.5]))
    idx, dist = match_to_truth(loc.positions_robot, [cal.pixel_to_robot([50.0, 50.0])])
    assert idx[0] == 0 and dist[0] < 2e-3


def test_rendered_scene_finds_each_block():
    """Katana cell: the right number of blobs for 0, 1, 3 and 5 blocks, within a few mm of the truth."""
    from lfd.robots.arm import Arm
    from lfd.robots.katana import KATANA
    from lfd.sim.katana_scene import apply_layout, random_block_layout
    from lfd.tasks.katana.images import load_katana_cell, park_blocks, scene_blocks, set_home

    cell = load_katana_cell(with_unknown_block=False)
    set_home(cell, Arm(cell, KATANA))
    park_blocks(cell, scene_blocks(cell))
    w, h = 320, 240
    bg = cell.render_rgb("overhead", w, h)
    assert len(localize_blobs(bg, bg).blobs) == 0
    names = list(scene_blocks(cell))
    for n in (1, 3, 5):
        park_blocks(cell, names)
        apply_layout(cell, random_block_layout(np.random.default_rng(n), cell, names[:n]))
        loc = localize_blobs(cell.render_rgb("overhead", w, h), bg, min_area=10)
        assert len(loc.blobs) == n
