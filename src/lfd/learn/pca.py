"""PCA object recogniser (Appendix A.1): eigen-images, one cluster centre per object, nearest centre.

For M images of N pixels with N >> M the eigenvectors of the N x N covariance ``C = Xc^T Xc`` are
obtained from the M x M Gram matrix ``G = Xc Xc^T``: if ``G v = lam v`` then ``e = Xc^T v / sqrt(lam)``
is a unit eigenvector of C with the same eigenvalue ``lam``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from lfd.errors import InvalidInputError
from lfd.validation import check_array

UNKNOWN = -1


@dataclass(frozen=True)
class StorageSaving:
    """Numbers stored before/after PCA, as the practical counts them.

    Attributes:
        before: ``M * N`` (all images).
        after: ``M * k + N * k`` (coordinates + eigen-images).
        saving: ``1 - after / before`` (fraction of memory saved).
    """

    before: int
    after: int
    saving: float


def _as_matrix(images: npt.ArrayLike, name: str = "images") -> tuple[np.ndarray, tuple[int, ...]]:
    arr = check_array(images, name)
    if arr.ndim < 2:
        raise InvalidInputError(f"{name}: expected shape (M, H, W) or (M, N), got {arr.shape}")
    return arr.reshape(arr.shape[0], -1), tuple(arr.shape[1:])


class PCARecognizer:
    """Nearest-cluster-centre object recogniser in the PCA space of grey images.

    Args:
        energy: keep the first k components whose eigenvalues reach this fraction of the total (0, 1].
        n_components: fix k instead (overrides ``energy``).
        reject_factor: the fitted rejection threshold is ``reject_factor`` times the largest distance of
            a training image to its own cluster centre.
        reject_threshold: fixed rejection distance (overrides the fitted one); ``inf`` never rejects.
        per_class: fit one threshold per object, ``reject_factor`` times the largest distance of that
            object's own training images to its centre (a compact object then gets a tight threshold,
            a varied one a wide threshold); an image is rejected when it is farther from its nearest
            centre than that centre's threshold. Otherwise one threshold for all (the largest of them).
    """

    def __init__(
        self,
        energy: float = 0.85,
        n_components: int | None = None,
        reject_factor: float = 1.5,
        reject_threshold: float | None = None,
        per_class: bool = False,
    ) -> None:
        if not 0.0 < energy <= 1.0:
            raise InvalidInputError(f"energy: expected a fraction in (0, 1], got {energy}")
        self.energy = float(energy)
        self._fixed_k = n_components
        self.reject_factor = float(reject_factor)
        self._fixed_threshold = reject_threshold
        self.per_class = bool(per_class)
        self.class_thresholds_: np.ndarray = np.empty(0)  # (n_classes,) rejection distance per centre
        self.mean_: np.ndarray = np.empty(0)
        self.components_: np.ndarray = np.empty((0, 0))  # (k, N)
        self.eigenvalues_: np.ndarray = np.empty(0)  # all M eigenvalues of C, descending
        self.centres_: np.ndarray = np.empty((0, 0))  # (n_classes, k)
        self.classes_: np.ndarray = np.empty(0, dtype=int)
        self.label_names: list[str] = []
        self.image_shape: tuple[int, ...] = ()
        self.n_train = 0
        self.reject_threshold = float("inf")

    @property
    def n_components(self) -> int:
        """k, the number of eigen-images kept."""
        return int(self.components_.shape[0])

    def fit(
        self, images: npt.ArrayLike, labels: npt.ArrayLike, label_names: Sequence[str] | None = None
    ) -> PCARecognizer:
        """Fit on M images (M, H, W) (grey, float or uint8) with integer object labels (M,)."""
        X, shape = _as_matrix(images)
        M, N = X.shape
        y = np.asarray(labels).ravel()
        if y.shape != (M,):
            raise InvalidInputError(f"labels: expected shape ({M},), got {y.shape}")
        if not np.issubdtype(y.dtype, np.integer) or np.any(y < 0):
            raise InvalidInputError("labels: expected non-negative integers (object indices)")
        if M < 2:
            raise InvalidInputError(f"images: need at least 2 training images, got {M}")
        self.image_shape, self.n_train = shape, M
        self.mean_ = X.mean(axis=0)
        Xc = X - self.mean_
        if M <= N:
            lam, V = np.linalg.eigh(Xc @ Xc.T)  # M x M Gram matrix
            order = np.argsort(lam)[::-1]
            lam, V = np.maximum(lam[order], 0.0), V[:, order]
        else:
            _, s, Vt = np.linalg.svd(Xc, full_matrices=False)
            lam, V = s**2, None
        self.eigenvalues_ = lam
        total = lam.sum()
        if self._fixed_k is not None:
            k = int(self._fixed_k)
        else:
            k = int(np.searchsorted(np.cumsum(lam) / total, self.energy - 1e-12) + 1) if total > 0 else 1
        k = max(1, min(k, int((lam > 1e-10 * max(total, 1e-300)).sum()) or 1))
        if V is not None:
            comps = (Xc.T @ V[:, :k]) / np.sqrt(np.maximum(lam[:k], 1e-300))
            self.components_ = comps.T
        else:
            self.components_ = Vt[:k]
        G = Xc @ self.components_.T  # (M, k)
        self.classes_ = np.unique(y)
        self.centres_ = np.stack([G[y == c].mean(axis=0) for c in self.classes_])
        if label_names is not None:
            names = list(label_names)
            if len(names) <= int(self.classes_.max()):
                raise InvalidInputError(f"label_names: {len(names)} names for labels up to {self.classes_.max()}")
            self.label_names = [str(n) for n in names]
        own = np.linalg.norm(G - self.centres_[np.searchsorted(self.classes_, y)], axis=1)
        if self._fixed_threshold is not None:
            self.reject_threshold = float(self._fixed_threshold)
        else:
            self.reject_threshold = self.reject_factor * float(own.max()) if own.max() > 0 else float("inf")
        cls_idx = np.searchsorted(self.classes_, y)
        if self.per_class and self._fixed_threshold is None:
            per = np.array([own[cls_idx == c].max() for c in range(len(self.classes_))]) * self.reject_factor
            self.class_thresholds_ = np.where(per > 0, per, np.inf)
        else:
            self.class_thresholds_ = np.full(len(self.classes_), self.reject_threshold)
        return self

    def _check_fitted(self) -> None:
        if self.n_components == 0:
            raise InvalidInputError("PCARecognizer: not fitted; call fit() first")

    def project(self, images: npt.ArrayLike) -> np.ndarray:
        """PCA coordinates ``g = (x - mean)^T [e_1 .. e_k]``, shape (M, k)."""
        self._check_fitted()
        X, _ = _as_matrix(images)
        if X.shape[1] != self.mean_.size:
            raise InvalidInputError(f"images: expected {self.image_shape} pixels per image, got {X.shape[1:]}")
        return (X - self.mean_) @ self.components_.T

    def predict(self, images: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Nearest cluster centre per image.

        Returns:
            labels (M,) int, ``-1`` (UNKNOWN) where the distance exceeds ``reject_threshold``;
            distances (M,) to the nearest centre in PCA space.
        """
        G = self.project(images)
        D = np.linalg.norm(G[:, None, :] - self.centres_[None], axis=2)
        best = D.argmin(axis=1)
        dist = D[np.arange(len(G)), best]
        thr = self.class_thresholds_[best] if self.class_thresholds_.size == len(self.classes_) \
            else np.full(len(best), self.reject_threshold)
        labels = np.where(dist > thr, UNKNOWN, self.classes_[best])
        return labels, dist

    def predict_names(self, images: npt.ArrayLike) -> list[str | None]:
        """Object names (``label_names``) per image, None for unknown."""
        labels, _ = self.predict(images)
        return [None if lab == UNKNOWN else (self.label_names[lab] if self.label_names else str(lab))
                for lab in labels.tolist()]

    def reconstruct(self, images: npt.ArrayLike | None = None) -> np.ndarray:
        """Images rebuilt from their k coordinates, shape (M, *image_shape); default: the training mean only
        when ``images`` is None is meaningless, so ``images`` is required unless you want the mean image."""
        self._check_fitted()
        if images is None:
            return self.mean_.reshape(self.image_shape)
        G = self.project(images)
        return (G @ self.components_ + self.mean_).reshape((len(G), *self.image_shape))

    def eigen_images(self) -> np.ndarray:
        """The k eigen-images, shape (k, *image_shape)."""
        self._check_fitted()
        return self.components_.reshape((self.n_components, *self.image_shape))

    def storage_saving(self) -> StorageSaving:
        """Storage of the M training images before (M*N) and after PCA (M*k + N*k)."""
        self._check_fitted()
        M, N, k = self.n_train, self.mean_.size, self.n_components
        before, after = M * N, M * k + N * k
        return StorageSaving(before=before, after=after, saving=1.0 - after / before)

    def save(self, path: str | Path) -> Path:
        """Write the recogniser to HDF5 (datasets mean, components, eigenvalues, centres, classes)."""
        from lfd.model_files import write_model_h5

        self._check_fitted()
        data = {"mean": self.mean_, "components": self.components_, "eigenvalues": self.eigenvalues_,
                "centres": self.centres_, "classes": self.classes_, "class_thresholds": self.class_thresholds_}
        if self.label_names:
            data["label_names"] = np.array(self.label_names, dtype=object)
        attrs = {"model": "lfd.pca/1", "image_shape": np.array(self.image_shape), "energy": self.energy,
                 "reject_threshold": self.reject_threshold, "reject_factor": self.reject_factor,
                 "n_train": self.n_train, "per_class": self.per_class}
        return write_model_h5(path, data, attrs)

    @classmethod
    def load(cls, path: str | Path) -> PCARecognizer:
        """Read a recogniser written by :meth:`save`."""
        from lfd.model_files import read_model_h5

        data, attrs = read_model_h5(path, ("mean", "components", "eigenvalues", "centres", "classes"))
        r = cls(energy=float(attrs.get("energy", 0.85)), reject_factor=float(attrs.get("reject_factor", 1.5)),
                per_class=bool(attrs.get("per_class", False)))
        r.mean_, r.components_, r.eigenvalues_ = data["mean"], data["components"], data["eigenvalues"]
        r.centres_, r.classes_ = data["centres"], data["classes"].astype(int)
        r.label_names = [str(s) for s in data["label_names"]] if "label_names" in data else []
        r.image_shape = tuple(int(s) for s in np.atleast_1d(attrs["image_shape"]))
        r.reject_threshold = float(attrs["reject_threshold"])
        r.class_thresholds_ = np.asarray(data["class_thresholds"], dtype=float) if "class_thresholds" in data \
            else np.full(len(r.classes_), r.reject_threshold)
        r.n_train = int(attrs.get("n_train", 0))
        return r


__all__ = ["UNKNOWN", "PCARecognizer", "StorageSaving"]
