"""Every command refuses bad input the same way: exit code 2, one message that names the problem, no
traceback, and every file that existed before is byte-identical afterwards (nothing written or overwritten).

One parametrised test over all ``lfd`` commands. The workspace holds files of every kind a command reads
(demonstrations, DS models, calibration points and file, a push dataset) plus broken ones (truncated and
garbage HDF5, NaN values, text files with an HDF5 name); ``LFD_DATA`` points into it, so the commands'
default outputs would land there too and be caught by the byte-for-byte comparison.
Bad input must be refused before any simulation: the whole test runs in seconds.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

from lfd.cli import app

runner = CliRunner()


def _build_workspace(root: Path) -> None:
    """The files the cases point at (see the module docstring)."""
    from lfd.io.calibration_file import save_calibration
    from lfd.io.calibration_points import CalibrationPoints, save_points
    from lfd.io.demos import make_demo, write_demos
    from lfd.io.push_dataset import PushDataset
    from lfd.learn.calibration import fit_calibration
    from lfd.learn.seds import fit_seds
    from lfd.tasks.ur10.collection import CollectionConfig

    root.mkdir(parents=True, exist_ok=True)
    (root / "folder").mkdir()
    (root / "folder" / "keep.txt").write_text("keep me")
    (root / "notes.txt").write_text("not data\n")
    (root / "notes.h5").write_text("a text file with an HDF5 name\n")
    t = np.linspace(0.0, 1.0, 50)
    demos2 = [make_demo(t, np.stack([1 - t, (1 - t) ** 2 + k * 0.05], axis=1) * 0.1) for k in range(2)]
    write_demos(root / "demos.h5", demos2, task="test", frame="test")
    raw = (root / "demos.h5").read_bytes()
    (root / "truncated.h5").write_bytes(raw[: len(raw) // 3])
    bad = bytearray(raw)
    bad[8:520] = bytes(512)  # superblock and root group header zeroed
    (root / "corrupt.h5").write_bytes(bytes(bad))
    shutil.copy(root / "demos.h5", root / "nan_demos.h5")
    with h5py.File(root / "nan_demos.h5", "a") as f:
        pos = f["demo_000"]["pos"][()]
        pos[10, 0] = np.nan
        f["demo_000"]["pos"][...] = pos
    pos3 = np.stack([0.2 + 0.05 * (1 - t), 0.05 * (1 - t), -0.05 + 0.05 * (1 - t)], axis=1)
    write_demos(root / "pick.h5", [make_demo(t, pos3)], task="pick", frame="katana_base")
    shutil.copy(root / "pick.h5", root / "nan_pick.h5")
    with h5py.File(root / "nan_pick.h5", "a") as f:
        f["demo_000"].attrs["target"] = [0.2, np.inf, 0.0]
    x2 = np.linspace(0.1, 0.0, 40)[:, None] * np.ones((1, 2))
    fit_seds(x2, np.gradient(x2, 0.05, axis=0), 1, max_iter=3).model.save(root / "model2.h5")
    x3 = np.linspace(0.1, 0.0, 40)[:, None] * np.ones((1, 3))
    fit_seds(x3, np.gradient(x3, 0.05, axis=0), 1, max_iter=3).model.save(root / "model3.h5")
    # calibration points: a known pixel -> robot map, fit and validation points
    rng = np.random.default_rng(0)
    uv = rng.uniform([100, 80], [540, 400], size=(10, 2))
    xy = (uv - 320.0) * 0.0008 + [0.25, 0.0]
    split = np.array(["fit"] * 6 + ["validate"] * 4, dtype=object)
    save_points(root / "points.json", CalibrationPoints(xy, uv, split, xy, {"camera": "overhead"}))
    doc = json.loads((root / "points.json").read_text())
    doc["pixel_uv"][1] = [float("nan"), 3.0]
    (root / "points_nan.json").write_text(json.dumps(doc))
    doc = json.loads((root / "points.json").read_text())
    doc["pixel_uv"] = [[10.0, 10.0]] * len(doc["pixel_uv"])
    (root / "points_same.json").write_text(json.dumps(doc))
    save_calibration(root / "calibration.json", fit_calibration(uv[:6], xy[:6]), camera="overhead",
                     image_size=(640, 480))
    doc = json.loads((root / "calibration.json").read_text())
    doc["G"] = float("inf")
    (root / "calibration_inf.json").write_text(json.dumps(doc))
    cfg = CollectionConfig(object="ball", surface="wood", n=2, out=str(root / "pushes" / "pushes.h5"))
    PushDataset.open(cfg.out, create={"object": "ball", "surface": "wood", "seed": 0,
                                      "collection": cfg.file_attrs()})
    (root / "bad_metrics").mkdir()
    (root / "bad_metrics" / "metrics.json").write_text("{ not json")


@pytest.fixture(scope="module")
def template(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("bad_input") / "w"
    _build_workspace(root)
    return root


def _snapshot(root: Path) -> dict[str, bytes | None]:
    return {str(p.relative_to(root)): (p.read_bytes() if p.is_file() else None) for p in sorted(root.rglob("*"))}


PICK = ["run-ds", "--task", "pick", "--target", "0.22", "0.05", "-0.095", "--no-video"]
PUSH = ["collect", "pushes", "--object", "ball", "--surface", "wood", "--n", "1"]
PUSH_TO = ["push-to", "0.3", "0.0", "--object", "ball", "--surface", "wood"]
TRAIN = ["train-seds", "--demos", "{w}/demos.h5", "--K", "1", "--max-iter", "3"]
EVAL = ["eval-seds", "{w}/model2.h5", "--demos", "{w}/demos.h5"]

#: (command line with {w} = workspace, text the message must contain). Grouped by command.
CASES: list[tuple[list[str], str]] = [
    # ---- demo
    (["demo", "--out", "{w}/notes.txt"], "notes.txt"),
    (["demo", "--out", "{w}/demos.h5"], "is a file"),
    # ---- scene
    (["scene", "katana", "--out", "{w}/snap"], ".png"),
    (["scene", "katana", "--out", "{w}/snap.jpg"], ".png"),
    (["scene", "nowhere", "--out", "{w}/s.png"], "Available cells"),
    (["scene", "katana", "--width", "8", "--out", "{w}/s.png"], "--width"),
    (["scene", "ur10", "--camera", "nocam", "--out", "{w}/s.png"], "nocam"),
    # ---- train-seds
    ([*TRAIN, "--step", "0"], "--step"),
    ([*TRAIN, "--max-iter", "-5"], "--max-iter"),
    ([*TRAIN, "--margin", "nan"], "--margin"),
    ([*TRAIN, "--trials", "0"], "--trials"),
    ([*TRAIN, "--method", "gmr"], "--method"),
    ([*TRAIN, "--out", "{w}/demos.h5"], "not a DS model"),
    ([*TRAIN, "--out", "{w}/folder"], "folder"),
    (["train-seds", "--demos", "{w}/missing.h5"], "not found"),
    (["train-seds", "--demos", "{w}/truncated.h5"], "truncated.h5"),
    (["train-seds", "--demos", "{w}/corrupt.h5"], "corrupt.h5"),
    (["train-seds", "--demos", "{w}/notes.h5"], "not a readable HDF5"),
    (["train-seds", "--demos", "{w}/notes.txt"], "unsupported file type"),
    (["train-seds", "--demos", "{w}/nan_demos.h5"], "NaN"),
    (["train-seds", "--demos", "{w}/model2.h5"], "lfd_schema"),
    (["train-seds", "--demos", "{w}/pushes/pushes.h5"], "lfd_schema"),
    (["train-seds", "--demos", "{w}/demos.h5", "--demos", "{w}/pick.h5"], "different dimensions"),
    # ---- eval-seds
    ([*EVAL, "--step", "0"], "--step"),
    ([*EVAL, "--n-random", "-3"], "--n-random"),
    (["eval-seds", "{w}/missing.h5", "--demos", "{w}/demos.h5"], "not found"),
    (["eval-seds", "{w}/demos.h5", "--demos", "{w}/demos.h5"], "DS model"),
    (["eval-seds", "{w}/truncated.h5", "--demos", "{w}/demos.h5"], "truncated.h5"),
    (["eval-seds", "{w}/model2.h5", "--demos", "{w}/pick.h5"], "3-D"),
    (["eval-seds", "{w}/model2.h5", "--demos", "{w}/nan_demos.h5"], "NaN"),
    # ---- collect images
    (["collect", "images", "--test-per-object", "-3"], "--test-per-object"),
    (["collect", "images", "--images-per-object", "0"], "--images-per-object"),
    (["collect", "images", "--test-fraction", "1.5"], "--test-fraction"),
    (["collect", "images", "--width", "4"], "--width"),
    (["collect", "images", "--view-noise", "-1"], "--view-noise"),
    (["collect", "images", "--test-placement", "moon"], "--test-placement"),
    (["collect", "images", "--objects", "block_nope"], "block_nope"),
    (["collect", "images", "--out", "{w}/folder"], "folder"),
    (["collect", "images", "--out", "{w}/demos.h5"], "not an lfd image set"),
    (["collect", "images", "--out", "{w}/truncated.h5"], "not an lfd image set"),
    # ---- train-pca
    (["train-pca", "--n-components", "0", "--images", "{w}/missing.h5"], "--n-components"),
    (["train-pca", "--energy", "0"], "--energy"),
    (["train-pca", "--reject-factor", "-1"], "--reject-factor"),
    (["train-pca", "--normalize", "loud"], "loud"),
    (["train-pca", "--channels", "rgbz"], "rgbz"),
    (["train-pca", "--images", "{w}/missing.h5"], "not found"),
    (["train-pca", "--images", "{w}/demos.h5"], "not an lfd image set"),
    (["train-pca", "--images", "{w}/corrupt.h5"], "corrupt.h5"),
    (["train-pca", "--images", "{w}/missing.h5", "--out", "{w}/notes.txt"], "notes.txt"),
    # ---- collect calibration
    (["collect", "calibration", "--validate", "-1"], "--validate"),
    (["collect", "calibration", "--points", "1"], "--points"),
    (["collect", "calibration", "--pixel-noise", "-1"], "noise"),
    (["collect", "calibration", "--block", "block_nope"], "block_nope"),
    (["collect", "calibration", "--out", "{w}/calibration.json"], "not an lfd calibration-points file"),
    (["collect", "calibration", "--out", "{w}/folder"], "folder"),
    # ---- calibrate
    (["calibrate", "--points", "{w}/missing.json"], "not found"),
    (["calibrate", "--points", "{w}/notes.txt"], "not valid JSON"),
    (["calibrate", "--points", "{w}/calibration.json"], "not an lfd calibration-points file"),
    (["calibrate", "--points", "{w}/points_nan.json"], "NaN"),
    (["calibrate", "--points", "{w}/points_same.json"], "degenerate"),
    (["calibrate", "--points", "{w}/points.json", "--method", "magic"], "magic"),
    (["calibrate", "--points", "{w}/points.json", "--threshold-mm", "-1"], "--threshold-mm"),
    (["calibrate", "--points", "{w}/points.json", "--out", "{w}/demos.h5"], "demos.h5"),
    (["calibrate", "--points", "{w}/points.json", "--out", "{w}/points.json"], "points.json"),
    # ---- localize
    (["localize", "--calibration", "{w}/missing.json"], "not found"),
    (["localize", "--calibration", "{w}/points.json"], "not an lfd calibration file"),
    (["localize", "--calibration", "{w}/calibration_inf.json"], "corrupt"),
    (["localize", "--calibration", "{w}/calibration.json", "--max-obj", "0"], "--max-obj"),
    (["localize", "--calibration", "{w}/calibration.json", "--threshold", "-1"], "--threshold"),
    (["localize", "--calibration", "{w}/calibration.json", "--mode", "infrared"], "infrared"),
    (["localize", "--calibration", "{w}/calibration.json", "--blocks", "block_nope"], "block_nope"),
    (["localize", "--calibration", "{w}/calibration.json", "--out", "{w}/notes.txt"], "notes.txt"),
    # ---- collect demos
    (["collect", "demos", "--task", "fly"], "fly"),
    (["collect", "demos", "--task", "pick", "--n", "0"], "--n"),
    (["collect", "demos", "--task", "pick", "--out", "{w}/model3.h5"], "model3.h5"),
    (["collect", "demos", "--task", "pick", "--out", "{w}/truncated.h5"], "truncated.h5"),
    (["collect", "demos", "--task", "pick", "--out", "{w}/pick.h5"], "another"),
    (["collect", "demos", "--task", "pick", "--out", "{w}/notes.txt"], "expected a file ending in .h5"),
    (["collect", "demos", "--task", "pick", "--out", "{w}/folder"], "folder"),
    # ---- run-ds
    (["run-ds", "--task", "fly", "--target", "0.22", "0.05", "-0.095"], "fly"),
    ([*PICK, "--max-time", "-1", "--model", "{w}/model3.h5"], "--max-time"),
    ([*PICK, "--frame", "moon", "--model", "{w}/model3.h5"], "--frame"),
    ([*PICK, "--move-target-at", "1", "--model", "{w}/model3.h5"], "--new-target"),
    (["run-ds", "--task", "pick", "--target", "nan", "0.05", "-0.095", "--model", "{w}/model3.h5"], "--target"),
    ([*PICK, "--new-target", "0.2", "inf", "0", "--move-target-at", "1", "--model", "{w}/model3.h5"], "--new-target"),
    ([*PICK, "--model", "{w}/missing.h5", "--out", "{w}/run"], "no DS model"),
    ([*PICK, "--model", "{w}/demos.h5", "--out", "{w}/run"], "DS model"),
    ([*PICK, "--model", "{w}/truncated.h5", "--out", "{w}/run"], "truncated.h5"),
    ([*PICK, "--model", "{w}/model2.h5", "--out", "{w}/run"], "2-D"),
    ([*PICK, "--model", "{w}/model3.h5", "--demos", "{w}/nan_pick.h5", "--out", "{w}/run"], "NaN"),
    ([*PICK, "--model", "{w}/model3.h5", "--demos", "{w}/demos.h5", "--out", "{w}/run"], "2-D"),
    ([*PICK, "--model", "{w}/model3.h5", "--out", "{w}/notes.txt"], "is a file"),
    # ---- push-floor
    (["push-floor", "--object", "cup", "--surface", "wood"], "object"),
    (["push-floor", "--object", "brick", "--surface", "wood", "--distance", "0.5"], "push lengths"),
    # ---- train-push
    (["train-push", "{w}/missing.h5"], "not found"),
    (["train-push", "{w}/demos.h5"], "not a push dataset"),
    (["train-push", "{w}/truncated.h5"], "truncated.h5"),
    (["train-push", "{w}/pushes/pushes.h5"], "usable pushes"),
    (["train-push", "{w}/pushes/pushes.h5", "--features", "phi9"], "--features"),
    (["train-push", "{w}/pushes/pushes.h5", "--model", "oracle"], "--model"),
    (["train-push", "{w}/pushes/pushes.h5", "--folds", "1"], "folds"),
    (["train-push", "{w}/pushes/pushes.h5", "--distance", "maybe"], "--distance"),
    (["train-push", "{w}/pushes/pushes.h5", "--out", "{w}/notes.txt"], "notes.txt"),
    # ---- push-to
    (["push-to", "0.0", "0.0", "--object", "cat", "--surface", "wood"], "cat"),
    (["push-to", "0.0", "0.0", "--object", "ball", "--surface", "ice"], "ice"),
    ([*PUSH_TO, "--tolerance", "0"], "tolerance"),
    ([*PUSH_TO, "--max-pushes", "0"], "max_pushes"),
    ([*PUSH_TO, "--planner", "oracle"], "oracle"),
    (["push-to", "nan", "0.0", "--object", "ball", "--surface", "wood"], "goal"),
    (["push-to", "5.0", "5.0", "--object", "ball", "--surface", "wood"], "outside"),
    ([*PUSH_TO, "--model", "{w}/missing.h5"], "not found"),
    ([*PUSH_TO, "--model", "{w}/demos.h5"], "not a push-model file"),
    ([*PUSH_TO, "--model", "{w}/truncated.h5"], "truncated.h5"),
    ([*PUSH_TO, "--out", "{w}/notes.txt"], "notes.txt"),
    # ---- reachability
    (["reachability", "--object", "cat"], "cat"),
    (["reachability", "--object", "ball", "--step", "0"], "step"),
    (["reachability", "--object", "ball", "--distance", "-0.1"], "distance"),
    (["reachability", "--object", "ball", "--workers", "0"], "--workers"),
    (["reachability", "--object", "ball", "--out", "{w}/notes.txt"], "notes.txt"),
    # pack
    (["pack", "{w}/nowhere.h5", "--out", "{w}/packed.h5"], "not found"),
    (["pack", "{w}/demos.h5", "--out", "{w}/packed.h5"], "not a push dataset"),
    (["pack", "{w}/pushes.h5", "--out", "{w}/folder"], "folder"),
    # info
    (["info", "{w}/nowhere.h5"], "file not found"),
    (["info", "{w}/folder"], "is a folder"),
    (["info", "{w}/truncated.h5"], "truncated.h5"),
    # ---- build-tower
    (["build-tower", "--strategy", "tallest"], "tallest"),
    (["build-tower", "--objects", "block_nope"], "block_nope"),
    (["build-tower", "--wait", "-1"], "wait"),
    (["build-tower", "--calibration", "{w}/missing.json"], "missing.json"),
    (["build-tower", "--calibration", "{w}/points.json", "--pca", "{w}/folder", "--pick-model", "{w}/model3.h5",
      "--place-model", "{w}/model3.h5"], "points.json"),
    (["build-tower", "--calibration", "{w}/calibration.json", "--pca", "{w}/folder", "--pick-model",
      "{w}/model3.h5", "--place-model", "{w}/model3.h5"], "pca"),
    (["build-tower", "--out", "{w}/notes.txt"], "notes.txt"),
    # ---- collect pushes
    (["collect", "pushes", "--object", "cat", "--surface", "wood"], "cat"),
    (["collect", "pushes", "--object", "ball", "--surface", "ice"], "ice"),
    ([*PUSH, "--directions", "7"], "direction mode"),
    (["collect", "pushes", "--object", "ball", "--surface", "wood", "--n", "0"], "--n"),
    ([*PUSH, "--distance-range", "0.2", "0.1"], "distance"),
    ([*PUSH, "--push-speed", "nan"], "speed"),
    ([*PUSH, "--out", "{w}/demos.h5"], "not a push dataset"),
    ([*PUSH, "--out", "{w}/truncated.h5"], "truncated.h5"),
    ([*PUSH, "--out", "{w}/folder"], "folder"),
    ([*PUSH, "--out", "{w}/pushes/pushes.h5", "--push-speed", "0.1"], "push_speed"),
    ([*PUSH, "--out", "{w}/pushes/pushes.h5", "--drift-mm", "3"], "drift_mm"),
    ([*PUSH, "--out", "{w}/pushes/pushes.h5", "--object", "duck"], "object"),
    ([*PUSH, "--out", "{w}/bad_metrics/pushes.h5"], "not valid JSON"),
]


def _case_id(case: tuple[list[str], str]) -> str:
    args, needle = case
    return " ".join(args[:2]) + " | " + needle


@pytest.mark.parametrize(("args", "needle"), CASES, ids=[_case_id(c) for c in CASES])
def test_bad_input_is_refused_before_any_work(template: Path, tmp_path: Path, args: list[str], needle: str):
    w = tmp_path / "w"
    shutil.copytree(template, w)
    before = _snapshot(w)
    argv = [a.format(w=w) for a in args]
    result = runner.invoke(app, argv, env={"LFD_DATA": str(w / "data"), "COLUMNS": "200"})
    out = result.output
    assert result.exit_code == 2, f"exit {result.exit_code}: {out}\n{result.exception!r}"
    assert needle in out, out
    assert "Traceback" not in out
    assert _snapshot(w) == before, "a file was written, changed or removed"


def test_every_command_is_covered():
    """Each command of ``lfd --help`` (and of ``lfd collect``) has at least two bad-input cases."""
    import typer.main

    group = typer.main.get_command(app)
    commands = [n for n in group.commands if n != "collect"]  # type: ignore[attr-defined]
    commands += [f"collect {n}" for n in group.commands["collect"].commands]  # type: ignore[attr-defined]
    counts = {c: sum(1 for args, _ in CASES if " ".join(args[:len(c.split())]) == c) for c in commands}
    assert all(n >= 2 for n in counts.values()), counts
    assert len(CASES) >= 40
