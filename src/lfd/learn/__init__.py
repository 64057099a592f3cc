"""lfd.learn: the learning core (numpy/scipy only, no MuJoCo): PCA recogniser, GMM, GMR, SEDS, LPV-DS,
metrics, camera-to-robot calibration."""

from lfd.learn.calibration import Calibration, fit_calibration, fit_ransac, fit_soft_l1, fit_two_stage, fit_umeyama
from lfd.learn.dynamical_system import DynamicalSystem, load_ds
from lfd.learn.gmm import GaussianMixture, SelectKResult, select_k
from lfd.learn.gmr import GMR, gmr_predict
from lfd.learn.lpvds import LPVDSModel, LPVDSResult, fit_lpvds
from lfd.learn.metrics import (
    DSEvaluation,
    converged_fraction,
    dtw_distance,
    edot,
    evaluate_ds,
    random_starts,
    velocity_rmse,
)
from lfd.learn.pca import UNKNOWN, PCARecognizer, StorageSaving
from lfd.learn.seds import Rollout, SEDSModel, TrainResult, choose_k, fit_seds, fit_seds_trials

__all__ = [
    "GMR",
    "Calibration",
    "UNKNOWN",
    "DSEvaluation",
    "DynamicalSystem",
    "GaussianMixture",
    "LPVDSModel",
    "LPVDSResult",
    "PCARecognizer",
    "Rollout",
    "SEDSModel",
    "SelectKResult",
    "StorageSaving",
    "TrainResult",
    "choose_k",
    "converged_fraction",
    "dtw_distance",
    "edot",
    "evaluate_ds",
    "fit_calibration",
    "fit_lpvds",
    "fit_ransac",
    "fit_seds",
    "fit_seds_trials",
    "fit_soft_l1",
    "fit_two_stage",
    "fit_umeyama",
    "gmr_predict",
    "load_ds",
    "random_starts",
    "select_k",
    "velocity_rmse",
]
