"""Bad input to the library's entry points (loaders, learners, fit functions, config ``validate()`` methods, IK)
raises an :class:`~lfd.errors.LfdError` subclass whose message names the offending value, field or file and what
was expected; never a bare ``ValueError``/``KeyError`` traceback from numpy, h5py or scipy, and never a silent
wrong answer (NaN in, NaN out).

The CLI's refusals are in ``test_bad_input_all.py``; these are the calls a script makes directly.
"""

from __future__ import annotations

import importlib
import re
import shutil
from collections.abc import Callable
from pathlib import Path

import h5py
import numpy as np
import pytest

from lfd.errors import DataFileError, InvalidInputError, LfdError, UnreachableError


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A demonstration file, a truncated copy, a garbage file with an HDF5 name, and an empty folder."""
    from lfd.io.demos import make_demo, write_demos

    root = tmp_path_factory.mktemp("lib_bad_input")
    t = np.linspace(0.0, 1.0, 50)
    write_demos(root / "demos.h5", [make_demo(t, np.stack([1 - t, (1 - t) ** 2], axis=1) * 0.1)], task="t",
                frame="test")
    raw = (root / "demos.h5").read_bytes()
    (root / "truncated.h5").write_bytes(raw[: len(raw) // 3])
    (root / "notes.h5").write_text("a text file with an HDF5 name\n")
    shutil.copy(root / "demos.h5", root / "no_target.h5")
    with h5py.File(root / "no_target.h5", "a") as f:
        del f["demo_000"].attrs["target"]
    (root / "empty").mkdir()
    return root


def fn(dotted: str) -> Callable[..., object]:
    """The function or class method named ``"package.module.name[.attr]"``, imported when a case runs."""
    parts = dotted.split(".")
    for i in range(len(parts) - 1, 0, -1):
        try:
            obj: object = importlib.import_module(".".join(parts[:i]))
        except ModuleNotFoundError:
            continue
        for name in parts[i:]:
            obj = getattr(obj, name)
        return obj  # type: ignore[return-value]
    raise AssertionError(dotted)


def _line(n: int = 40, d: int = 2, nan_at: tuple[int, int] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Positions on a straight line to the origin (n, d) [m] and their velocities [m/s]."""
    X = np.linspace(0.1, 0.0, n)[:, None] * np.ones((1, d))
    Xd = np.gradient(X, 0.05, axis=0)
    if nan_at is not None:
        X[nan_at] = np.nan
    return X, Xd


def _fit_seds(**kw: object) -> Callable[[Path], object]:
    from lfd.learn.seds import fit_seds

    X, Xd = _line(nan_at=kw.pop("nan_at", None))  # type: ignore[arg-type]
    Xd = kw.pop("Xd", Xd)  # type: ignore[assignment]
    return lambda _: fit_seds(X, Xd, kw.pop("K", 1), max_iter=3)  # type: ignore[arg-type]


NAN = float("nan")

# (label, call on the files folder, error type, pattern the message must match)
CASES: list[tuple[str, Callable[[Path], object], type[LfdError], str]] = [
    # ---- loaders
    ("read_h5 missing", lambda w: fn("lfd.io.demos.read_h5")(w / "nowhere.h5"), DataFileError,
     r"nowhere\.h5: demonstration file not found"),
    ("read_h5 truncated", lambda w: fn("lfd.io.demos.read_h5")(w / "truncated.h5"), DataFileError,
     r"truncated\.h5: not a readable HDF5 file \(.*truncated file"),
    ("read_h5 target required", lambda w: fn("lfd.io.demos.read_h5")(w / "no_target.h5", require_target=True),
     DataFileError, r"no_target\.h5:demo_000: lacks the attribute 'target' \(every demo_NNN needs it\)"),
    ("load_ds missing", lambda w: fn("lfd.learn.dynamical_system.load_ds")(w / "nowhere.h5"), DataFileError,
     r"nowhere\.h5: model file not found"),
    ("load_ds truncated", lambda w: fn("lfd.learn.dynamical_system.load_ds")(w / "truncated.h5"), DataFileError,
     r"truncated\.h5: not a readable HDF5 file"),
    ("load_ds demonstrations", lambda w: fn("lfd.learn.dynamical_system.load_ds")(w / "demos.h5"), DataFileError,
     r"demos\.h5: missing dataset\(s\) \['priors', 'means', 'covariances'\]"),
    ("load_reachability missing", lambda w: fn("lfd.io.reachability_map.load_reachability")(w / "nowhere.h5"),
     DataFileError, r"reachability map not found: .*nowhere\.h5 \(make it with `lfd reachability"),
    ("load_reachability truncated", lambda w: fn("lfd.io.reachability_map.load_reachability")(w / "truncated.h5"),
     DataFileError, r"truncated\.h5: unreadable reachability map \("),
    ("load_reachability other kind", lambda w: fn("lfd.io.reachability_map.load_reachability")(w / "demos.h5"),
     DataFileError, r"demos\.h5 is not a reachability map \(format None, expected 'lfd\.reachability/1'\)"),
    ("load_push_model missing", lambda w: fn("lfd.io.push_models.load_push_model")(w / "nowhere.h5"),
     DataFileError, r"nowhere\.h5: model file not found"),
    ("load_push_model garbage", lambda w: fn("lfd.io.push_models.load_push_model")(w / "notes.h5"),
     DataFileError, r"notes\.h5: not a readable HDF5 file \(.*signature"),
    ("load_push_model other kind", lambda w: fn("lfd.io.push_models.load_push_model")(w / "demos.h5"),
     DataFileError, r"demos\.h5: not a push-model file \(format None, expected 'lfd\.push_model/1'"),
    ("load_image_set other kind", lambda w: fn("lfd.io.image_sets.load_image_set")(w / "demos.h5"),
     DataFileError, r"demos\.h5 is not an lfd image set \(attribute format != 'lfd-image-set'\)"),
    ("lasa_files missing folder", lambda w: fn("lfd.io.lasa.lasa_files")(w / "nowhere"), DataFileError,
     r"nowhere: LASA folder not found; expected a folder of the LASA \.mat files"),
    ("lasa_files empty folder", lambda w: fn("lfd.io.lasa.lasa_files")(w / "empty"), DataFileError,
     r"empty: no LASA \.mat files; expected a folder of the LASA \.mat files"),
    ("Recognition.load missing", lambda w: fn("lfd.perception.recognition.Recognition.load")(w / "empty"),
     DataFileError, r"empty/preprocessing\.h5: not found \(train with `lfd train-pca`"),
    # ---- learners and fit functions
    ("fit_seds NaN", _fit_seds(nan_at=(5, 1)), InvalidInputError,
     r"X: contains NaN or infinite values \(1 of 80, first nan at index \(5, 1\)\); expected finite numbers"),
    ("fit_seds velocity shape", _fit_seds(Xd=np.zeros((40, 3))), InvalidInputError,
     r"Xd: expected shape \(40, 2\), got \(40, 3\)"),
    ("fit_seds too many Gaussians", _fit_seds(K=99), InvalidInputError, r"K: expected 1\.\.20, got 99"),
    ("fit_lpvds NaN", lambda _: fn("lfd.learn.lpvds.fit_lpvds")(*_line(nan_at=(3, 0)), K=1), InvalidInputError,
     r"X: contains NaN .*first nan at index \(3, 0\)\); expected finite numbers"),
    ("fit_lpvds 1-D positions", lambda _: fn("lfd.learn.lpvds.fit_lpvds")(np.zeros(40), np.zeros(40), K=1),
     InvalidInputError, r"X: expected shape \(\*, \*\), got \(40,\)"),
    ("fit_clfds velocity rows", lambda _: fn("lfd.learn.clfds.fit_clfds")(_line()[0], _line()[1][:30]),
     InvalidInputError, r"Xd: expected shape \(40, 2\), got \(30, 2\)"),
    ("GaussianMixture.fit NaN", lambda _: fn("lfd.learn.gmm.GaussianMixture")().fit(_line(nan_at=(0, 0))[0], 2),
     InvalidInputError, r"X: contains NaN .*expected finite numbers"),
    ("GaussianMixture.fit K > N", lambda _: fn("lfd.learn.gmm.GaussianMixture")().fit(_line(5)[0], 9),
     InvalidInputError, r"n_components: expected 1\.\.5 \(number of samples\), got 9"),
    ("fit_calibration NaN", lambda _: fn("lfd.learn.calibration.fit_calibration")(
        [[1, 2], [NAN, 3], [50, 5]], [[0, 0], [0.1, 0], [0, 0.1]]), InvalidInputError,
     r"uv: contains NaN .*first nan at index \(1, 0\)\); expected finite numbers"),
    ("fit_calibration unpaired", lambda _: fn("lfd.learn.calibration.fit_calibration")(
        [[1, 2], [30, 3], [5, 50]], [[0, 0], [0.1, 0]]), InvalidInputError,
     r"uv and xy_robot must pair up: 3 pixels vs 2 points"),
    ("fit_calibration shape", lambda _: fn("lfd.learn.calibration.fit_calibration")(
        [[1, 2, 3], [3, 3, 3]], [[0, 0], [0.1, 0]]), InvalidInputError,
     r"uv: expected shape \(\*, 2\), got \(2, 3\)"),
    ("PCARecognizer.fit labels", lambda _: fn("lfd.learn.pca.PCARecognizer")().fit(
        np.random.default_rng(0).random((4, 5, 5)), [0, 1]), InvalidInputError,
     r"labels: expected shape \(4,\), got \(2,\)"),
    ("PCARecognizer.fit NaN", lambda _: fn("lfd.learn.pca.PCARecognizer")().fit(
        np.full((4, 5, 5), np.nan), [0, 1, 0, 1]), InvalidInputError, r"images: contains NaN .*expected finite"),
    # ---- config validate()
    ("CollectionConfig n", lambda _: fn("lfd.tasks.ur10.collection.CollectionConfig")(
        "ball", "wood", 0, "p.h5").validate(), InvalidInputError,
     r"n, workers and episode_len: expected integers >= 1, got 0, 1, 10"),
    ("CollectionConfig distance range", lambda _: fn("lfd.tasks.ur10.collection.CollectionConfig")(
        "ball", "wood", 1, "p.h5", distance_range=(0.2, 0.1)).validate(), InvalidInputError,
     r"distance range 0\.2 \.\. 0\.1 m: expected -0\.06 <= min <= max <= 0\.2 m"),
    ("PushCellConfig depth noise", lambda _: fn("lfd.tasks.ur10.cell.PushCellConfig")(
        "ball", "wood", depth_noise_m=NAN).validate(), InvalidInputError,
     r"depth_noise_m: expected a finite number >= 0 \[m\], got nan"),
    ("PushCellConfig image size", lambda _: fn("lfd.tasks.ur10.cell.PushCellConfig")(
        "ball", "wood", track_width=4).validate(), InvalidInputError,
     r"track_width: expected an integer >= 16 \[px\], got 4"),
    ("ReachabilityConfig step", lambda _: fn("lfd.tasks.ur10.reachability.ReachabilityConfig")(
        "ball", step=NAN).validate(), InvalidInputError, r"step must be in \[0\.01, 0\.5\] m, got nan"),
    ("ReachabilityConfig directions", lambda _: fn("lfd.tasks.ur10.reachability.ReachabilityConfig")(
        "ball", n_directions=0).validate(), InvalidInputError,
     r"workers and n_directions: expected integers >= 1, got 1, 0"),
    ("TrainPushConfig test fraction", lambda w: fn("lfd.tasks.ur10.training.TrainPushConfig")(
        (str(w / "demos.h5"),), test_frac=0.9).validate(), InvalidInputError,
     r"test_frac: expected 0\.05\.\.0\.5, got 0\.9"),
    ("PushToConfig goal NaN", lambda _: fn("lfd.tasks.ur10.push_to_config.PushToConfig")(
        "ball", "wood", (NAN, 0.0)).validate(), InvalidInputError,
     r"goal: expected two finite numbers X Y \[m\], got \(nan, 0\.0\)"),
    ("PushToConfig unreachable goal", lambda _: fn("lfd.tasks.ur10.push_to_config.PushToConfig")(
        "ball", "wood", (2.0, 0.0)).validate(), UnreachableError,
     r"goal \(2\.000, 0\.000\) is outside the pushable region .*the nearest reachable goal is"),
    ("PushToConfig start outside", lambda _: fn("lfd.tasks.ur10.push_to_config.PushToConfig")(
        "ball", "wood", (0.3, 0.0), start=(3.0, 0.0)).validate(), InvalidInputError,
     r"start \(3\.0, 0\.0\): expected two finite numbers X Y \[m\] inside the pushable region"),
    ("DSRunConfig max time", lambda _: fn("lfd.tasks.katana.ds.session.DSRunConfig")(
        "pick", (0.2, 0.0, 0.0), max_time=float("inf")).validate(), InvalidInputError,
     r"--max-time: expected a finite number > 0 \[s\], got inf"),
    ("DSRunConfig moved target", lambda _: fn("lfd.tasks.katana.ds.session.DSRunConfig")(
        "pick", (0.2, 0.0, 0.0), new_target=(0.2, 0.1, 0.0)).validate(), InvalidInputError,
     r"--new-target was given without --move-target-at: give both"),
    ("TowerConfig duplicate block", lambda _: fn("lfd.tasks.katana.tower.config.TowerConfig")(
        objects=("block_cube", "block_cube")).validate(), InvalidInputError,
     r"--objects lists a block twice: \['block_cube', 'block_cube'\]"),
    ("BackendOptions workers", lambda _: fn("lfd.parallel.BackendOptions")("local", 0).validate(),
     InvalidInputError, r"workers must be >= 1, got 0"),
    ("BackendOptions backend", lambda _: fn("lfd.parallel.BackendOptions")("magic", 1).validate(),
     InvalidInputError, r"unknown backend 'magic'\. Available backends: \['local', 'ray'\]"),
]


@pytest.mark.parametrize(("call", "error", "pattern"), [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_library_entry_point_refuses_bad_input(files: Path, call: Callable[[Path], object], error: type[LfdError],
                                               pattern: str):
    with pytest.raises(error) as info:
        call(files)
    assert re.search(pattern, str(info.value)), f"{str(info.value)!r} does not match {pattern!r}"


def test_the_cli_gating_choices_are_the_learners():
    """``lfd train-seds`` checks ``--gating`` without importing the learners (scipy); the two lists agree."""
    from lfd.cli.seds import GATINGS as CLI_GATINGS
    from lfd.learn.lpvds import GATINGS

    assert tuple(CLI_GATINGS) == tuple(GATINGS)


def test_ik_failure_names_the_target_and_the_residual():
    """A target 5 m away: the solve reports failure with its residual; raise_if_failed turns it into an
    UnreachableError carrying that reason (the truth here: the Katana reaches well under 1 m)."""
    from lfd.robots.ik import IKSolver
    from lfd.robots.katana import KATANA
    from lfd.sim.cell import Cell

    cell = Cell.load("katana")
    res = IKSolver(cell, KATANA, restarts=0, max_iterations=30).solve([5.0, 5.0, 5.0])
    assert not res.success and res.position_error_m > 4.0
    with pytest.raises(UnreachableError) as info:
        res.raise_if_failed()
    assert re.search(r"unreachable for katana: residual \d+(\.\d+)? mm", str(info.value)), str(info.value)


@pytest.mark.slow  # about 3 s: it loads the UR-10 cell with its four depth cameras
def test_an_object_off_the_table_is_refused_before_the_arm_moves():
    """The ball fell off the table (moved below the floor, out of every camera's view): push-to refuses with
    the reason, and the arm has not moved."""
    from lfd.learn.push_baselines import MeanTravelBaseline
    from lfd.tasks.ur10.push_to import make_push_cell, run_push_to
    from lfd.tasks.ur10.push_to_config import PushToConfig

    config = PushToConfig("ball", "wood", (0.3, 0.0)).validate()
    ctx = make_push_cell(config)
    try:
        ctx.cell.set_object_pose("ball", (1.5, 1.5, -0.5))
        ctx.cell.forward()
        q0 = ctx.arm.q.copy()
        with pytest.raises(UnreachableError, match=r"the ball is not seen by the cameras \(off the table or hidden\): "
                           r"nothing to push; expected it on the table"):
            run_push_to(ctx, MeanTravelBaseline(0.1), config, np.random.default_rng(0))
        np.testing.assert_allclose(ctx.arm.q, q0, atol=1e-12)
    finally:
        ctx.close()
