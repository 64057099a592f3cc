"""PCA recogniser: Gram route vs SVD, discarded energy, classification, rejection, storage, round trip."""

import numpy as np
import pytest

from lfd.errors import InvalidInputError
from lfd.learn import UNKNOWN, PCARecognizer


def _images(rng, n_per=10, shape=(12, 16)):
    protos = rng.uniform(0, 255, size=(3, *shape))
    imgs, labels = [], []
    for c, p in enumerate(protos):
        for _ in range(n_per):
            imgs.append(np.clip(p + rng.normal(0, 10, shape), 0, 255))
            labels.append(c)
    return np.array(imgs).astype(np.uint8), np.array(labels), protos


def test_reconstruction_error_equals_discarded_eigenvalue_energy():
    rng = np.random.default_rng(0)
    imgs, labels, _ = _images(rng)
    for energy in (0.5, 0.85, 0.99):
        r = PCARecognizer(energy=energy).fit(imgs, labels)
        err = ((imgs.astype(float) - r.reconstruct(imgs)) ** 2).sum()
        assert err == pytest.approx(r.eigenvalues_[r.n_components:].sum(), rel=1e-8)
        cum = np.cumsum(r.eigenvalues_) / r.eigenvalues_.sum()
        assert cum[r.n_components - 1] >= energy > (cum[r.n_components - 2] if r.n_components > 1 else 0)


def test_gram_route_matches_svd():
    rng = np.random.default_rng(1)
    imgs, labels, _ = _images(rng, 4)
    r = PCARecognizer(n_components=5).fit(imgs, labels)
    Xc = imgs.reshape(len(imgs), -1).astype(float)
    Xc -= Xc.mean(0)
    _, s, Vt = np.linalg.svd(Xc, full_matrices=False)
    np.testing.assert_allclose(r.eigenvalues_[:5], s[:5] ** 2, rtol=1e-8)
    np.testing.assert_allclose(np.abs(np.sum(r.components_ * Vt[:5], axis=1)), 1.0, atol=1e-8)


def test_classify_reject_and_storage(tmp_path):
    rng = np.random.default_rng(2)
    imgs, labels, protos = _images(rng)
    r = PCARecognizer().fit(imgs, labels, label_names=["bowl", "tissue", "stapler"])
    new = np.clip(protos + rng.normal(0, 10, protos.shape), 0, 255)
    pred, dist = r.predict(new)
    np.testing.assert_array_equal(pred, [0, 1, 2])
    assert np.all(dist <= r.reject_threshold)
    alien = rng.uniform(0, 255, size=(2, 12, 16))
    assert list(r.predict(alien)[0]) == [UNKNOWN, UNKNOWN]
    assert r.predict_names(np.concatenate([new[:1], alien[:1]])) == ["bowl", None]
    s = r.storage_saving()
    M, N, k = 30, 12 * 16, r.n_components
    assert (s.before, s.after) == (M * N, M * k + N * k)
    r.save(tmp_path / "pca.h5")
    r2 = PCARecognizer.load(tmp_path / "pca.h5")
    for a, b in zip(r.predict(new), r2.predict(new), strict=True):
        np.testing.assert_array_equal(a, b)
    assert r2.label_names == r.label_names and r2.n_components == r.n_components
    with pytest.raises(InvalidInputError, match="pixels"):
        r.predict(np.zeros((1, 5, 5)))


def test_eigen_image_png(tmp_path):
    from lfd.viz.learn_plots import save_eigen_images

    rng = np.random.default_rng(3)
    imgs, labels, _ = _images(rng, 3)
    r = PCARecognizer().fit(imgs, labels)
    p = save_eigen_images(r, tmp_path / "eig.png")
    assert p.stat().st_size > 1000
