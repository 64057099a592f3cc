"""Recognition preprocessing on synthetic images with known answers: the object nearest the view pixel is
the one kept, chroma channels ignore a shadow, alignment undoes a turn (squares too), per-class
rejection thresholds, and the model file round trip."""

from __future__ import annotations

import numpy as np
import pytest

from lfd.errors import InvalidInputError
from lfd.perception.recognition import Preprocessing, Recognition, align_object, preprocess, select_blob

TABLE = np.array([170, 170, 165], dtype=np.uint8)


def _scene(shapes, h=120, w=160) -> np.ndarray:
    """Grey table with filled polygons: each shape is (rgb, (N, 2) corner pixels)."""
    import cv2

    img = np.tile(TABLE, (h, w, 1))
    for rgb, pts in shapes:
        cv2.fillPoly(img, [np.round(np.asarray(pts)).astype(np.int32)], tuple(int(c) for c in rgb))
    return img


def _square(cx, cy, half, angle=0.0):
    a = angle + np.arange(4) * np.pi / 2 + np.pi / 4
    return np.stack([cx + half * np.sqrt(2) * np.cos(a), cy + half * np.sqrt(2) * np.sin(a)], axis=1)


def _rect(cx, cy, hx, hy, angle=0.0):
    c, s = np.cos(angle), np.sin(angle)
    pts = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
    return pts @ np.array([[c, s], [-s, c]]) + [cx, cy]


def test_select_blob_nearest_target_and_radius():
    mask = np.zeros((100, 100), bool)
    mask[10:40, 10:40] = True  # big, centroid (24.5, 24.5)
    mask[70:80, 70:80] = True  # small, centroid (74.5, 74.5)
    assert select_blob(mask, 20)[15, 15]  # no target: the largest
    assert select_blob(mask, 20, (70.0, 70.0))[75, 75]
    assert select_blob(mask, 20, (70.0, 70.0), max_dist_px=3.0) is None
    assert select_blob(mask, 20, (np.nan, np.nan))[15, 15]
    assert select_blob(np.zeros((10, 10), bool), 1) is None


def test_neighbour_at_the_edge_is_ignored():
    bg = _scene([])
    target = _scene([((200, 40, 30), _square(80, 60, 12)), ((30, 60, 200), _rect(150, 60, 30, 12))])
    alone = _scene([((200, 40, 30), _square(80, 60, 12))])
    prep = Preprocessing(32, 24, channels="chroma")
    x_both = preprocess(target, bg, prep, target_uv=(80.0, 60.0))
    x_alone = preprocess(alone, bg, prep, target_uv=(80.0, 60.0))
    np.testing.assert_allclose(x_both, x_alone, atol=1e-6)


def test_chroma_channels_ignore_a_shadow_grey_does_not():
    bg = _scene([])
    lit = _scene([((200, 40, 30), _rect(80, 60, 25, 12, 0.3))])
    shade = lit.astype(float)
    shade[:, :90] *= 0.55  # a shadow over the left part of the object and the table
    shade = shade.astype(np.uint8)
    chroma = Preprocessing(64, 48, channels="chroma")
    a, b = preprocess(lit, bg, chroma), preprocess(shade, bg, chroma)
    assert a.shape == (1, 3 * 48, 64)
    assert np.abs(a - b).max() < 0.03  # chromaticity: R/(R+G+B) unchanged by a scaling (up to rounding)
    grey = Preprocessing(64, 48)
    assert np.abs(preprocess(lit, bg, grey) - preprocess(shade, bg, grey)).max() > 0.2


@pytest.mark.parametrize("angle", [0.0, 0.02, np.pi / 4 - 0.05, 1.0])
@pytest.mark.parametrize("kind", ["square", "rectangle"])
def test_alignment_undoes_the_turn_of_a_square_and_a_rectangle(angle, kind):
    bg = _scene([])

    def shape(a):
        return _square(80, 60, 15, a) if kind == "square" else _rect(80, 60, 30, 12, a)

    ref, _ = align_object(_scene([((30, 160, 40), shape(0.0))]), bg, min_area=20, channels="chroma")
    out, found = align_object(_scene([((30, 160, 40), shape(angle))]), bg, min_area=20, channels="chroma")
    assert found
    # silhouettes agree up to edge pixels (a 90 / 180 deg turn of these symmetric shapes is the same shape)
    assert np.mean(np.abs(out[0] - ref[0]) > 0.5) < 0.02


def test_per_class_thresholds_and_round_trip(tmp_path):
    rng = np.random.default_rng(0)
    bg = _scene([])
    imgs, labels = [], []
    for _ in range(6):
        a = rng.uniform(-np.pi, np.pi)
        imgs.append(_scene([((200, 40, 30), _square(80 + rng.uniform(-3, 3), 60, 14, a))]))
        labels.append("red_square")
        imgs.append(_scene([((30, 60, 200), _rect(80, 60 + rng.uniform(-3, 3), 32, 12, a))]))
        labels.append("blue_brick")
    rec = Recognition.train(np.array(imgs), labels, bg, prep=Preprocessing(32, 24, channels="chroma", min_area=20),
                            reject_factor=2.0, per_class=True, target_uv=np.tile([80.0, 60.0], (len(imgs), 1)))
    thr = rec.recognizer.class_thresholds_
    assert thr.shape == (2,) and np.all(np.isfinite(thr)) and thr.max() <= rec.recognizer.reject_threshold
    new = [_scene([((200, 40, 30), _square(81, 61, 14, 0.7))]), _scene([((30, 60, 200), _rect(79, 60, 32, 12, 2.0))]),
           _scene([((240, 130, 20), _square(80, 60, 20, 0.2))]), bg]  # known, known, orange alien, empty
    p = rec.predict(np.array(new))
    assert p.names[:2] == ["red_square", "blue_brick"]
    assert p.names[2:] == ["unknown", "unknown"] and list(p.rejected) == [False, False, True, True]
    rec.save(tmp_path / "m")
    back = Recognition.load(tmp_path / "m")
    np.testing.assert_allclose(back.recognizer.class_thresholds_, thr)
    np.testing.assert_allclose(back.target_uv, [0.5, 0.5])
    assert back.predict(np.array(new)).names == p.names


def test_bad_channels_are_refused():
    with pytest.raises(InvalidInputError, match="channels"):
        Preprocessing(channels="rgb")
    with pytest.raises(InvalidInputError, match="align"):
        Preprocessing(channels="chroma", align=False)


@pytest.mark.parametrize("angle", [0.0, 0.3, 0.47, 0.9, 1.3])
def test_a_cube_seen_with_its_sides_is_turned_edge_on_not_diagonal(angle):
    """A cube off the optical axis shows its top square plus two side faces: an outline whose covariance
    is almost isotropic and whose 4th-order moment sign is unstable. The aligned silhouette must still
    lie edge-on (it fills its bounding box), never as a diamond (which fills half of it)."""
    bg = _scene([])
    top = _square(80, 60, 14, angle)
    shift = np.array([5.0, 3.0])  # the side faces: the top square swept towards the image edge
    sides = np.concatenate([top, top + shift])
    import cv2

    hull = cv2.convexHull(sides.astype(np.float32)).reshape(-1, 2)
    out, found = align_object(_scene([((200, 40, 30), hull)]), bg, min_area=20, channels="chroma")
    assert found
    sil = out[0] > 0.5
    vs, us = np.nonzero(sil)
    fill = sil.sum() / ((np.ptp(us) + 1) * (np.ptp(vs) + 1))
    assert fill > 0.8, fill
