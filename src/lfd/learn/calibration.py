"""Camera-to-robot calibration of a fixed overhead camera on the table plane (numpy/scipy only).

The practical's model (section 2.3) maps a point of the camera frame to the robot frame by a 2-D
similarity::

    X_robot = G * R(theta) * X_cam + P

with ``G`` a scale [m per pixel], ``R(theta)`` a planar rotation and ``P = (Px, Py)`` a translation [m].

Frames and units:

- ``uv``: pixel coordinates (N, 2) of the overhead image, ``u`` to the right, ``v`` *down*.
- ``X_cam``: the camera-plane coordinates the model uses. A camera looking down sees the table mirrored
  (pixel ``v`` grows down while the table's ``y`` grows "up" in the image), and a similarity cannot
  represent a mirror. So ``X_cam = (u, -v)`` when ``flip_v`` is true (the overhead camera's case) and
  ``(u, v)`` otherwise. Fits detect the handedness from the data (``flip_v=None``) when they can.
- ``xy_robot``: points (N, 2) in the robot base frame [m] (table plane).

Four fits, each returning a :class:`Calibration`:

- :func:`fit_two_stage`: the practical's two-stage nonlinear least squares (MATLAB ``fsolve`` there,
  :func:`scipy.optimize.least_squares` here). Stage 1 solves ``(G, Px, Py)`` with ``theta`` held at
  its initial guess; stage 2 refines all four ``(G, theta, Px, Py)`` from stage 1's answer.
- :func:`fit_umeyama`: the closed-form least-squares similarity (Umeyama 1991).
- :func:`fit_ransac`: RANSAC over 2-point minimal samples + Umeyama refit on the inliers; tolerant to
  wrong points.
- :func:`fit_soft_l1`: robust nonlinear least squares with a soft-L1 (pseudo-Huber) loss.

Two points are the minimum: each gives two equations, the model has four unknowns. Two points fit
exactly (zero residual, whatever the noise) and say nothing about the mirror; a third point is the first
that both averages noise and reveals a wrong measurement.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
import numpy.typing as npt
from scipy.optimize import least_squares

from lfd.errors import InvalidInputError, TrainingError
from lfd.validation import check_array, check_choice

#: The fitting methods, by name (CLI ``--method``).
METHODS = ("two-stage", "umeyama", "ransac", "soft-l1")


def rotation_2d(theta: float) -> np.ndarray:
    """Planar rotation matrix (2, 2) by ``theta`` [rad]."""
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s], [s, c]])


def pixel_to_camera_plane(uv: npt.ArrayLike, flip_v: bool) -> np.ndarray:
    """Pixel coordinates (N, 2) ``(u, v)`` to the model's camera-plane coordinates ``X_cam`` (N, 2)."""
    p = check_array(uv, "uv", (None, 2))
    return np.stack([p[:, 0], -p[:, 1]], axis=1) if flip_v else p.copy()


def _wrap(theta: float) -> float:
    return float((theta + np.pi) % (2.0 * np.pi) - np.pi)


@dataclass(frozen=True)
class Calibration:
    """A fitted camera-to-robot similarity ``X_robot = G R(theta) X_cam + P``.

    Attributes:
        scale: ``G`` [m per pixel], > 0.
        theta: rotation [rad] in (-pi, pi].
        translation: ``P = (Px, Py)`` (2,) [m], robot frame.
        flip_v: whether ``X_cam = (u, -v)`` (True) or ``(u, v)`` (False).
        method: which fit produced it (one of :data:`METHODS`).
        residuals_m: per fitting point, distance between the mapped pixel and the robot point (N,) [m].
        inliers: per fitting point, whether the fit used it (all True except for RANSAC).
        iterations: optimiser evaluations (two-stage / soft-l1), RANSAC trials, or 0 (closed form).
    """

    scale: float
    theta: float
    translation: np.ndarray
    flip_v: bool = True
    method: str = "umeyama"
    residuals_m: np.ndarray = field(default_factory=lambda: np.zeros(0))
    inliers: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))
    iterations: int = 0

    # ---------------------------------------------------------------- derived figures
    @property
    def rotation(self) -> np.ndarray:
        """``R(theta)`` (2, 2)."""
        return rotation_2d(self.theta)

    @property
    def rms_m(self) -> float:
        """Root-mean-square residual over the inlier fitting points [m] (NaN if none stored)."""
        r = self.residuals_m[self.inliers] if self.inliers.size == self.residuals_m.size else self.residuals_m
        return float(np.sqrt(np.mean(r**2))) if r.size else float("nan")

    @property
    def n_points(self) -> int:
        """Number of points the fit was given."""
        return int(self.residuals_m.size)

    def matrix(self) -> np.ndarray:
        """Homogeneous (3, 3) ``pixel2robot`` transform acting on ``(u, v, 1)``."""
        a = self.scale * self.rotation @ (np.diag([1.0, -1.0]) if self.flip_v else np.eye(2))
        m = np.eye(3)
        m[:2, :2] = a
        m[:2, 2] = self.translation
        return m

    # ---------------------------------------------------------------- mapping
    def pixel_to_robot(self, uv: npt.ArrayLike) -> np.ndarray:
        """Pixels (N, 2) or (2,) -> robot-frame table points [m], same leading shape."""
        arr = np.asarray(uv, dtype=float)
        single = arr.ndim == 1
        x_cam = pixel_to_camera_plane(arr.reshape(-1, 2), self.flip_v)
        out = self.scale * x_cam @ self.rotation.T + self.translation
        return out[0] if single else out

    def robot_to_pixel(self, xy_robot: npt.ArrayLike) -> np.ndarray:
        """Inverse map: robot-frame table points (N, 2) or (2,) [m] -> pixels."""
        arr = np.asarray(xy_robot, dtype=float)
        single = arr.ndim == 1
        pts = check_array(arr.reshape(-1, 2), "xy_robot", (None, 2))
        x_cam = (pts - self.translation) @ self.rotation / self.scale
        out = np.stack([x_cam[:, 0], -x_cam[:, 1]], axis=1) if self.flip_v else x_cam
        return out[0] if single else out

    def errors_m(self, uv: npt.ArrayLike, xy_robot: npt.ArrayLike) -> np.ndarray:
        """Distances (N,) [m] between mapped pixels and the given robot points (validation)."""
        uv_a, xy_a = _check_pairs(uv, xy_robot, minimum=1)
        return np.linalg.norm(self.pixel_to_robot(uv_a) - xy_a, axis=1)

    def rms_error_m(self, uv: npt.ArrayLike, xy_robot: npt.ArrayLike) -> float:
        """RMS distance [m] on a set of (validation) pairs."""
        return float(np.sqrt(np.mean(self.errors_m(uv, xy_robot) ** 2)))

    def params(self) -> np.ndarray:
        """``(G, theta, Px, Py)`` as the practical prints them."""
        return np.array([self.scale, self.theta, *self.translation])


# -------------------------------------------------------------------- helpers
#: Smallest extent of the calibration points, in the image [px] and on the table [m], below which the
#: fit is degenerate (two coincident pixels give any scale).
MIN_PIXEL_SPREAD_PX = 2.0
MIN_ROBOT_SPREAD_M = 0.005


def _check_pairs(uv: npt.ArrayLike, xy_robot: npt.ArrayLike, minimum: int = 2) -> tuple[np.ndarray, np.ndarray]:
    uv_a = check_array(uv, "uv", (None, 2))
    xy_a = check_array(xy_robot, "xy_robot", (None, 2))
    if uv_a.shape[0] != xy_a.shape[0]:
        raise InvalidInputError(f"uv and xy_robot must pair up: {uv_a.shape[0]} pixels vs {xy_a.shape[0]} points")
    if uv_a.shape[0] < minimum:
        raise InvalidInputError(
            f"calibration needs at least {minimum} point pairs (4 unknowns, 2 equations per point); "
            f"got {uv_a.shape[0]}")
    uv_spread = float(np.ptp(uv_a, axis=0).max())
    xy_spread = float(np.ptp(xy_a, axis=0).max())
    if uv_spread < MIN_PIXEL_SPREAD_PX or xy_spread < MIN_ROBOT_SPREAD_M:
        raise InvalidInputError(
            f"calibration points are degenerate: they span {uv_spread:.2f} px in the image and "
            f"{xy_spread * 1000:.2f} mm on the table (need >= {MIN_PIXEL_SPREAD_PX:g} px and "
            f">= {MIN_ROBOT_SPREAD_M * 1000:g} mm); use distinct, spread-out points")
    return uv_a, xy_a


def _finish(scale: float, theta: float, translation: np.ndarray, flip_v: bool, method: str,
            uv: np.ndarray, xy: np.ndarray, inliers: np.ndarray | None = None, iterations: int = 0) -> Calibration:
    if scale < 0:  # G R(theta) = (-G) R(theta + pi)
        scale, theta = -scale, theta + np.pi
    if not np.isfinite(scale) or scale <= 0:
        raise TrainingError(f"calibration ({method}) degenerate: scale {scale}; are the points distinct?")
    cal = Calibration(float(scale), _wrap(theta), np.asarray(translation, dtype=float).copy(), bool(flip_v),
                      method, np.zeros(uv.shape[0]), np.ones(uv.shape[0], dtype=bool), int(iterations))
    res = cal.errors_m(uv, xy)
    inl = np.ones(uv.shape[0], dtype=bool) if inliers is None else np.asarray(inliers, dtype=bool)
    return replace(cal, residuals_m=res, inliers=inl)


def _umeyama(x_cam: np.ndarray, xy: np.ndarray, allow_reflection: bool = False
             ) -> tuple[float, float, np.ndarray, float]:
    """Closed-form similarity; returns (G, theta, P, det sign of the cross-covariance)."""
    mu_c, mu_r = x_cam.mean(axis=0), xy.mean(axis=0)
    dc, dr = x_cam - mu_c, xy - mu_r
    var_c = float(np.mean(np.sum(dc**2, axis=1)))
    if var_c <= 1e-18:
        raise TrainingError("calibration degenerate: all camera points coincide")
    cov = dr.T @ dc / x_cam.shape[0]
    u, d, vt = np.linalg.svd(cov)
    # det(U) det(V) rather than sign(det(cov)): also right when cov has rank 1 (two points)
    det_sign = float(np.sign(np.linalg.det(u) * np.linalg.det(vt))) or 1.0
    s = np.diag([1.0, 1.0 if allow_reflection else det_sign])
    rot = u @ s @ vt
    scale = float(np.trace(np.diag(d) @ s) / var_c)
    theta = float(np.arctan2(rot[1, 0], rot[0, 0]))
    trans = mu_r - scale * rot @ mu_c
    return scale, theta, trans, det_sign


def detect_flip(uv: npt.ArrayLike, xy_robot: npt.ArrayLike) -> bool:
    """Whether the pixel->robot map mirrors (``X_cam = (u, -v)`` needed).

    Decided by the sign of the cross-covariance determinant; needs 3 non-collinear points. With 2 points
    (or collinear ones) the mirror is undetermined and the overhead-camera convention (True) is returned.
    """
    uv_a, xy_a = _check_pairs(uv, xy_robot)
    if uv_a.shape[0] < 3:
        return True
    dc = uv_a - uv_a.mean(axis=0)
    dr = xy_a - xy_a.mean(axis=0)
    cov = dr.T @ dc
    sv = np.linalg.svd(cov, compute_uv=False)
    if sv[1] < 1e-9 * max(sv[0], 1e-300):
        return True
    return bool(np.linalg.det(cov) < 0)


def _resolve_flip(uv: np.ndarray, xy: np.ndarray, flip_v: bool | None) -> bool:
    return detect_flip(uv, xy) if flip_v is None else bool(flip_v)


# -------------------------------------------------------------------- fits
def fit_umeyama(uv: npt.ArrayLike, xy_robot: npt.ArrayLike, *, flip_v: bool | None = None) -> Calibration:
    """Closed-form least-squares similarity (Umeyama) from pixel/robot pairs (N >= 2)."""
    uv_a, xy_a = _check_pairs(uv, xy_robot)
    flip = _resolve_flip(uv_a, xy_a, flip_v)
    g, th, p, _ = _umeyama(pixel_to_camera_plane(uv_a, flip), xy_a)
    return _finish(g, th, p, flip, "umeyama", uv_a, xy_a)


def _model_residuals(params: np.ndarray, x_cam: np.ndarray, xy: np.ndarray) -> np.ndarray:
    g, th, px, py = params
    pred = g * x_cam @ rotation_2d(th).T + np.array([px, py])
    return (pred - xy).ravel()


def fit_two_stage(uv: npt.ArrayLike, xy_robot: npt.ArrayLike, *, theta0: float | None = None,
                  flip_v: bool | None = None, max_nfev: int = 5000) -> Calibration:
    """The practical's two-stage least squares.

    Stage 1 solves ``(G, Px, Py)`` from ``(0, 0, 0)`` with ``theta`` held at ``theta0``; stage 2 solves
    all of ``(G, theta, Px, Py)`` from stage 1's answer. The practical starts stage 2 at
    ``theta = 1.57`` (its camera's mounting); with ``theta0=None`` stage 1 is run at eight headings
    (every 45 deg) and the best one seeds stage 2, so no prior knowledge of the mounting is needed.

    Args:
        uv: pixels (N, 2), N >= 2.
        xy_robot: robot-frame table points (N, 2) [m].
        theta0: the mounting angle guess [rad] (None: search).
        flip_v: camera-plane handedness (None: detect).
        max_nfev: evaluation budget of each stage (the practical's MaxFunEval order).
    """
    uv_a, xy_a = _check_pairs(uv, xy_robot)
    flip = _resolve_flip(uv_a, xy_a, flip_v)
    x_cam = pixel_to_camera_plane(uv_a, flip)
    # Pixel and metre scales differ by ~1e3; scale the camera coordinates for a well-conditioned solve.
    norm = float(np.max(np.abs(x_cam))) or 1.0
    xc = x_cam / norm
    nfev = 0
    headings = [float(theta0)] if theta0 is not None else list(np.arange(8) * np.pi / 4)
    best = None
    for th in headings:
        def stage1(p: np.ndarray, th: float = th) -> np.ndarray:
            return _model_residuals(np.array([p[0], th, p[1], p[2]]), xc, xy_a)

        r1 = least_squares(stage1, np.zeros(3), method="trf", max_nfev=max_nfev, x_scale="jac")
        nfev += int(r1.nfev)
        if best is None or r1.cost < best[0]:
            best = (float(r1.cost), th, r1.x)
    assert best is not None
    _, th, (g, px, py) = best
    r2 = least_squares(_model_residuals, np.array([g, th, px, py]), args=(xc, xy_a), method="trf",
                       max_nfev=max_nfev, x_scale="jac", xtol=1e-15, ftol=1e-15, gtol=1e-15)
    nfev += int(r2.nfev)
    if not r2.success:
        raise TrainingError(f"two-stage calibration did not converge: {r2.message}")
    g, th, px, py = r2.x
    return _finish(g / norm, th, np.array([px, py]), flip, "two-stage", uv_a, xy_a, iterations=nfev)


def fit_soft_l1(uv: npt.ArrayLike, xy_robot: npt.ArrayLike, *, f_scale_m: float = 0.005,
                flip_v: bool | None = None) -> Calibration:
    """Robust nonlinear least squares, soft-L1 loss with inlier scale ``f_scale_m`` [m], from Umeyama."""
    uv_a, xy_a = _check_pairs(uv, xy_robot)
    flip = _resolve_flip(uv_a, xy_a, flip_v)
    x_cam = pixel_to_camera_plane(uv_a, flip)
    norm = float(np.max(np.abs(x_cam))) or 1.0
    xc = x_cam / norm
    g, th, p, _ = _umeyama(xc, xy_a)
    res = least_squares(_model_residuals, np.array([g, th, *p]), args=(xc, xy_a), loss="soft_l1",
                        f_scale=f_scale_m, method="trf", x_scale="jac", max_nfev=5000)
    g, th, px, py = res.x
    return _finish(g / norm, th, np.array([px, py]), flip, "soft-l1", uv_a, xy_a, iterations=int(res.nfev))


def fit_ransac(uv: npt.ArrayLike, xy_robot: npt.ArrayLike, *, threshold_m: float = 0.005,
               trials: int = 200, flip_v: bool | None = None,
               rng: np.random.Generator | None = None) -> Calibration:
    """RANSAC: 2-point minimal similarity hypotheses, best consensus set refitted with Umeyama.

    Args:
        threshold_m: a point is an inlier when its residual is below this [m].
        trials: number of random hypotheses (all pairs are tried when there are fewer).
        rng: randomness for the sampling (``np.random.default_rng(0)`` if None).
    """
    uv_a, xy_a = _check_pairs(uv, xy_robot)
    n = uv_a.shape[0]
    if n < 4:  # not enough redundancy to outvote anything: plain least squares
        cal = fit_umeyama(uv_a, xy_a, flip_v=flip_v)
        return replace(cal, method="ransac")
    rng = np.random.default_rng(0) if rng is None else rng
    pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
    if len(pairs) > trials:
        pairs = [tuple(rng.choice(n, size=2, replace=False)) for _ in range(trials)]
    flips = [bool(flip_v)] if flip_v is not None else [True, False]
    best: tuple[int, float, np.ndarray, bool] | None = None
    for flip in flips:
        x_cam = pixel_to_camera_plane(uv_a, flip)
        for i, j in pairs:
            idx = np.array([i, j])
            if np.linalg.norm(x_cam[i] - x_cam[j]) < 1e-9:
                continue
            g, th, p, _ = _umeyama(x_cam[idx], xy_a[idx])
            err = np.linalg.norm(g * x_cam @ rotation_2d(th).T + p - xy_a, axis=1)
            inl = err < threshold_m
            score = (int(inl.sum()), -float(np.sum(np.minimum(err, threshold_m) ** 2)))
            if best is None or score > (best[0], best[1]):
                best = (score[0], score[1], inl, flip)
    if best is None or best[0] < 2:
        raise TrainingError(f"RANSAC found no consensus within {threshold_m * 1000:.1f} mm; "
                            "check the point pairs or raise the threshold")
    _, _, inl, flip = best
    # Refit on the consensus and re-collect inliers once.
    for _ in range(2):
        x_cam = pixel_to_camera_plane(uv_a, flip)
        g, th, p, _ = _umeyama(x_cam[inl], xy_a[inl])
        err = np.linalg.norm(g * x_cam @ rotation_2d(th).T + p - xy_a, axis=1)
        new_inl = err < threshold_m
        if new_inl.sum() < 2 or np.array_equal(new_inl, inl):
            break
        inl = new_inl
    return _finish(g, th, p, flip, "ransac", uv_a, xy_a, inliers=inl, iterations=len(pairs) * len(flips))


def fit_calibration(uv: npt.ArrayLike, xy_robot: npt.ArrayLike, method: str = "two-stage", *,
                    flip_v: bool | None = None, rng: np.random.Generator | None = None,
                    threshold_m: float = 0.005) -> Calibration:
    """Fit by method name (one of :data:`METHODS`)."""
    method = check_choice(method, METHODS, "calibration method", plural="methods")
    if method == "two-stage":
        return fit_two_stage(uv, xy_robot, flip_v=flip_v)
    if method == "umeyama":
        return fit_umeyama(uv, xy_robot, flip_v=flip_v)
    if method == "ransac":
        return fit_ransac(uv, xy_robot, flip_v=flip_v, rng=rng, threshold_m=threshold_m)
    return fit_soft_l1(uv, xy_robot, flip_v=flip_v, f_scale_m=threshold_m)


__all__ = [
    "METHODS",
    "Calibration",
    "detect_flip",
    "fit_calibration",
    "fit_ransac",
    "fit_soft_l1",
    "fit_two_stage",
    "fit_umeyama",
    "pixel_to_camera_plane",
    "rotation_2d",
]
