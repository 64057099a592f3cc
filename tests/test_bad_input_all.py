"""Every command refuses bad input the same way: exit code 2, one message that names the problem, no
traceback, and every file that existed before is byte-identical afterwards (nothing written or overwritten).

Each case's regular expression asks for the offending value, option or file *and* what was expected (the
range, shape, choices or file kind), so a message that only echoes the input does not pass.

One parametrised test over all ``lfd`` commands. The workspace holds files of every kind a command reads
(demonstrations, DS models, calibration points and file, a push dataset) plus broken ones (truncated and
garbage HDF5, NaN values, text files with an HDF5 name); ``LFD_DATA`` points into it, so the commands'
default outputs would land there too and be caught by the byte-for-byte comparison.
Bad input must be refused before any simulation: the whole test runs in seconds.
"""

from __future__ import annotations

import json
import re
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
    shutil.copy(root / "demos.h5", root / "short.h5")
    with h5py.File(root / "short.h5", "a") as f:  # 2 samples: too short to learn from
        for key in ("t", "pos", "vel"):
            data = f["demo_000"][key][:2]
            del f["demo_000"][key]
            f["demo_000"][key] = data
    shutil.copy(root / "demos.h5", root / "backwards.h5")
    with h5py.File(root / "backwards.h5", "a") as f:  # time runs backwards once
        t_bad = f["demo_000"]["t"][()]
        t_bad[20] = t_bad[19] - 0.01
        f["demo_000"]["t"][...] = t_bad
    (root / "wide.csv").write_text("".join(f"{i * 0.1},{i},{i},{i},{i}\n" for i in range(20)))
    (root / "words.csv").write_text("time,a,b\n" + "".join(f"{i * 0.1},{i},{i}\n" for i in range(20)))
    (root / "notes.mat").write_text("not a MATLAB file\n")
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

#: (command line with {w} = workspace, regular expression the message must match). Each expression names the
#: offending value, option or file AND what was expected (a range, a shape, the choices, the file kind), so a
#: message that only echoes the input fails. Grouped by command.
CASES: list[tuple[list[str], str]] = [
    # ---- demo
    (["demo", "--out", "{w}/notes.txt"], r"--out '.*notes\.txt' is a file; give a folder"),
    (["demo", "--out", "{w}/demos.h5"], r"--out '.*demos\.h5' is a file; give a folder"),
    (["demo", "--seed", "-1", "--out", "{w}/d"], r"--seed: expected an integer >= 0, got -1"),
    # ---- scene
    (["scene", "katana", "--out", "{w}/snap"], r"--out '.*snap': expected a file ending in \.png"),
    (["scene", "katana", "--out", "{w}/snap.jpg"], r"--out '.*snap\.jpg': expected a file ending in \.png"),
    (["scene", "nowhere", "--out", "{w}/s.png"], r"unknown cell 'nowhere'\. Available cells: \['katana', 'ur10'\]"),
    (["scene", "katana", "--width", "8", "--out", "{w}/s.png"], r"--width: expected an integer in \[16, 1280\].*got 8"),
    (["scene", "katana", "--height", "4000", "--out", "{w}/s.png"],
     r"--height: expected an integer in \[16, 960\].*got 4000"),
    (["scene", "katana", "--seed", "-2", "--out", "{w}/s.png"], r"--seed: expected an integer >= 0, got -2"),
    (["scene", "ur10", "--camera", "nocam", "--out", "{w}/s.png"],
     r"camera 'nocam' does not exist\. Available camera names: \[.*'side'"),
    # ---- train-seds
    ([*TRAIN, "--step", "0"], r"--step: expected an integer >= 1.*got 0"),
    ([*TRAIN, "--max-iter", "-5"], r"--max-iter: expected an integer >= 1, got -5"),
    ([*TRAIN, "--margin", "nan"], r"--margin: expected a finite number > 0.*got nan"),
    ([*TRAIN, "--min-rate", "-1"], r"--min-rate: expected a finite number > 0 \[1/s\], got -1"),
    ([*TRAIN, "--trim-rest", "1.5"], r"--trim-rest: expected a finite number in \(0, 1\).*got 1\.5"),
    ([*TRAIN, "--trials", "0"], r"--trials: expected >= 1, got 0"),
    ([*TRAIN, "--K", "0"], r"--K: expected an integer >= 1.*got 0"),
    ([*TRAIN, "--K", "500"], r"K: expected 1\.\.50, got 500"),
    ([*TRAIN, "--seed", "-1"], r"--seed: expected an integer >= 0, got -1"),
    ([*TRAIN, "--method", "gmr"], r"unknown --method 'gmr'\. Available methods: \['seds', 'lpvds', 'clfds'\]"),
    ([*TRAIN, "--select-k", "magic"], r"unknown --select-k 'magic'\. Available criteria: \['bic', 'aic'\]"),
    ([*TRAIN, "--objective", "magic"], r"unknown --objective 'magic'\. Available objectives: \['mse', 'likelihood'\]"),
    ([*TRAIN, "--gating", "magic"], r"unknown --gating 'magic'\. Available gatings: \['pc', 'em', 'damm'\]"),
    ([*TRAIN, "--direction-weight", "nan"], r"--direction-weight: expected a finite number >= 0, got nan"),
    ([*TRAIN, "--method", "lpvds", "--max-rate", "-1"], r"--max-rate: expected a positive number, got -1"),
    ([*TRAIN, "--speed-factor", "nan"], r"--speed-factor: expected >= 0 \(0: no cap\), got nan"),
    ([*TRAIN, "--out", "{w}/demos.h5"], r"--out '.*demos\.h5' exists and is not a DS model file; refusing"),
    ([*TRAIN, "--out", "{w}/model.txt"], r"--out '.*model\.txt': expected a file ending in \.h5 or \.hdf5"),
    ([*TRAIN, "--out", "{w}/folder"], r"--out '.*folder' is a folder; give a file path, e\.g\. .*folder/out\.h5"),
    (["train-seds", "--demos", "{w}/missing.h5"], r"missing\.h5: file not found"),
    (["train-seds", "--demos", "{w}/truncated.h5"], r"truncated\.h5: not a readable HDF5 file \(.*truncated file"),
    (["train-seds", "--demos", "{w}/corrupt.h5"], r"corrupt\.h5: not a readable HDF5 file \("),
    (["train-seds", "--demos", "{w}/notes.h5"], r"notes\.h5: not a readable HDF5 file \(.*signature"),
    (["train-seds", "--demos", "{w}/notes.txt"],
     r"notes\.txt: unsupported file type '\.txt'; expected one of \['\.mat', '\.h5', '\.hdf5', '\.csv'\]"),
    (["train-seds", "--demos", "{w}/folder"], r"folder: folder holds no demonstration files \(\.mat, \.h5"),
    (["train-seds", "--demos", "{w}/nan_demos.h5"],
     r"nan_demos\.h5:demo_000: pos contains NaN .*first nan at index \(10, 0\)\); expected finite numbers"),
    (["train-seds", "--demos", "{w}/short.h5"], r"short\.h5:demo_000: too short \(2 samples; need at least 3\)"),
    (["train-seds", "--demos", "{w}/backwards.h5"],
     r"backwards\.h5:demo_000: t is not strictly increasing \(t\[\d+\] = .*\); expected increasing times"),
    (["train-seds", "--demos", "{w}/model2.h5"],
     r"model2\.h5: not a demonstration file \(attribute lfd_schema is None, expected 'lfd\.demos/1'"),
    (["train-seds", "--demos", "{w}/pushes/pushes.h5"],
     r"pushes\.h5: not a demonstration file .*expected 'lfd\.demos/1'"),
    (["train-seds", "--demos", "{w}/demos.h5", "--demos", "{w}/pick.h5"],
     r"different dimensions: demos\.h5:demo_000 is 2-D, pick\.h5:demo_000 is 3-D; expected .*same dimension"),
    (["train-seds", "--demos", "{w}/wide.csv"],
     r"wide\.csv: wrong columns: rows of \[5\] values; expected 3 or 4 per row: t, x, y"),
    (["train-seds", "--demos", "{w}/words.csv"], r"words\.csv: wrong columns \['time', 'a', 'b'\]; expected t, x, y"),
    (["train-seds", "--demos", "{w}/notes.mat"], r"notes\.mat: not a readable \.mat file"),
    # ---- eval-seds
    ([*EVAL, "--step", "0"], r"--step: expected an integer >= 1.*got 0"),
    ([*EVAL, "--n-random", "-3"], r"--n-random: expected an integer >= 0.*got -3"),
    ([*EVAL, "--arrive-tol", "2"], r"--arrive-tol: expected a finite number in \(0, 1\).*got 2"),
    ([*EVAL, "--dtw-tol", "nan"], r"--dtw-tol: expected a finite number in \(0, 1\).*got nan"),
    ([*EVAL, "--seed", "-1"], r"--seed: expected an integer >= 0, got -1"),
    (["eval-seds", "{w}/missing.h5", "--demos", "{w}/demos.h5"], r"missing\.h5: model file not found"),
    (["eval-seds", "{w}/demos.h5", "--demos", "{w}/demos.h5"],
     r"demos\.h5 is not a DS model file \(an HDF5 file without a DS model tag\); expected a SEDS, LPV-DS or CLF-DS"),
    (["eval-seds", "{w}/truncated.h5", "--demos", "{w}/demos.h5"],
     r"truncated\.h5 is not a DS model file \(not a readable HDF5 file: .*\); expected a SEDS"),
    (["eval-seds", "{w}/model2.h5", "--demos", "{w}/pick.h5"],
     r"--demos .*pick\.h5: the demonstrations are 3-D but the model .*model2\.h5 is 2-D; expected"),
    (["eval-seds", "{w}/model2.h5", "--demos", "{w}/nan_demos.h5"],
     r"nan_demos\.h5:demo_000: pos contains NaN.*expected finite"),
    # ---- collect images
    (["collect", "images", "--test-per-object", "-3"], r"--test-per-object: expected an integer >= 0, got -3"),
    (["collect", "images", "--images-per-object", "0"], r"--images-per-object: expected an integer >= 1, got 0"),
    (["collect", "images", "--test-fraction", "1.5"],
     r"--test-fraction: expected a finite number in \(0, 1\), got 1\.5"),
    (["collect", "images", "--width", "4"], r"--width: expected an integer >= 16, got 4"),
    (["collect", "images", "--unknown-images", "-1"], r"--unknown-images: expected an integer >= 0, got -1"),
    (["collect", "images", "--view-noise", "-1"], r"--view-noise: expected a finite number >= 0 \[m\], got -1"),
    (["collect", "images", "--view-noise", "nan"], r"--view-noise: expected a finite number >= 0 \[m\], got nan"),
    (["collect", "images", "--seed", "-1"], r"--seed: expected an integer >= 0, got -1"),
    (["collect", "images", "--test-placement", "moon"],
     r"unknown --test-placement 'moon'\. Available placements: \['cross', 'table'\]"),
    (["collect", "images", "--objects", "block_nope"],
     r"objects \['block_nope'\] are not in the cell\. Available objects: \['block_cube'"),
    (["collect", "images", "--out", "{w}/folder"], r"--out '.*folder' is a folder; give the image-set file"),
    (["collect", "images", "--out", "{w}/demos.h5"],
     r"--out '.*demos\.h5' exists and is not an lfd image set; refusing"),
    (["collect", "images", "--out", "{w}/truncated.h5"],
     r"--out '.*truncated\.h5' exists and is not an lfd image set; refusing"),
    # ---- train-pca
    (["train-pca", "--n-components", "0", "--images", "{w}/missing.h5"],
     r"--n-components: expected an integer >= 1, got 0"),
    (["train-pca", "--energy", "0"], r"--energy: expected a finite number in \(0, 1\], got 0"),
    (["train-pca", "--reject-factor", "-1"], r"--reject-factor: expected a finite number > 0, got -1"),
    (["train-pca", "--reject-factor", "nan"], r"--reject-factor: expected a finite number > 0, got nan"),
    (["train-pca", "--width", "2"], r"--width: expected an integer >= 8, got 2"),
    (["train-pca", "--normalize", "loud"],
     r"unknown normalize 'loud'\. Available normalize modes: \['none', 'unit', 'table'\]"),
    (["train-pca", "--channels", "rgbz"], r"unknown channels 'rgbz'\. Available channels: \['grey', 'chroma'\]"),
    (["train-pca", "--images", "{w}/missing.h5"],
     r"image set not found: .*missing\.h5 \(run `lfd collect images` first\)"),
    (["train-pca", "--images", "{w}/demos.h5"],
     r"demos\.h5 is not an lfd image set \(attribute format != 'lfd-image-set'\)"),
    (["train-pca", "--images", "{w}/corrupt.h5"], r"cannot read image set .*corrupt\.h5: "),
    (["train-pca", "--images", "{w}/missing.h5", "--out", "{w}/notes.txt"],
     r"--out '.*notes\.txt' is a file; give a folder"),
    # ---- collect calibration
    (["collect", "calibration", "--validate", "-1"], r"--validate: expected an integer >= 0, got -1"),
    (["collect", "calibration", "--points", "1"], r"--points: expected an integer >= 2, got 1"),
    (["collect", "calibration", "--pixel-noise", "-1"], r"--pixel-noise: expected a finite number >= 0 \[px\], got -1"),
    (["collect", "calibration", "--pixel-noise", "nan"],
     r"--pixel-noise: expected a finite number >= 0 \[px\], got nan"),
    (["collect", "calibration", "--placement-noise", "nan"],
     r"--placement-noise: expected a finite number >= 0 \[m\], got nan"),
    (["collect", "calibration", "--block", "block_nope"],
     r"unknown block 'block_nope'\. Available blocks: \['block_cube'"),
    (["collect", "calibration", "--out", "{w}/calibration.json"],
     r"--out '.*calibration\.json' exists and is not an lfd calibration-points file "
     r"\(format 'lfd-calibration'\); refusing"),
    (["collect", "calibration", "--out", "{w}/folder"], r"--out '.*folder' is a folder; give a file path"),
    # ---- calibrate
    (["calibrate", "--points", "{w}/missing.json"],
     r"calibration-points file not found: .*missing\.json \(run `lfd collect calibration`"),
    (["calibrate", "--points", "{w}/notes.txt"], r"calibration-points file .*notes\.txt is not valid JSON: "),
    (["calibrate", "--points", "{w}/calibration.json"],
     r"calibration\.json is not an lfd calibration-points file \(expected \"format\": \"lfd-calibration-points\"\)"),
    (["calibrate", "--points", "{w}/points_nan.json"],
     r"points_nan\.json: pixel_uv contains NaN .*first nan at index \(1, 0\)\); expected finite numbers"),
    (["calibrate", "--points", "{w}/points_same.json"],
     r"degenerate: they span 0\.00 px in the image .*\(need >= 2 px and >= 5 mm\)"),
    (["calibrate", "--points", "{w}/points.json", "--method", "magic"],
     r"unknown method 'magic'\. Available methods: \['two-stage', 'umeyama', 'ransac', 'soft-l1'\]"),
    (["calibrate", "--points", "{w}/points.json", "--threshold-mm", "-1"],
     r"--threshold-mm: expected a finite number > 0 \[mm\], got -1"),
    (["calibrate", "--points", "{w}/points.json", "--out", "{w}/demos.h5"],
     r"--out '.*demos\.h5': expected a file ending in \.json"),
    (["calibrate", "--points", "{w}/points.json", "--out", "{w}/points.json"],
     r"--out '.*points\.json' exists and is not an lfd calibration file \(format 'lfd-calibration-points'\)"),
    # ---- localize
    (["localize", "--calibration", "{w}/missing.json"],
     r"calibration file not found: .*missing\.json \(run `lfd calibrate` first\)"),
    (["localize", "--calibration", "{w}/points.json"],
     r"points\.json is not an lfd calibration file \(expected \"format\": \"lfd-calibration\"\)"),
    (["localize", "--calibration", "{w}/calibration_inf.json"],
     r"calibration_inf\.json is corrupt: invalid parameters G=inf.*expected a finite scale G > 0"),
    (["localize", "--calibration", "{w}/calibration.json", "--max-obj", "0"],
     r"--max-obj: expected an integer >= 1, got 0"),
    (["localize", "--calibration", "{w}/calibration.json", "--threshold", "-1"],
     r"--threshold: expected a finite number in \(0, 255\).*got -1"),
    (["localize", "--calibration", "{w}/calibration.json", "--seed", "-1"],
     r"--seed: expected an integer >= 0, got -1"),
    (["localize", "--calibration", "{w}/calibration.json", "--mode", "infrared"],
     r"unknown --mode 'infrared'\. Available modes: \['chroma', 'grey'\]"),
    (["localize", "--calibration", "{w}/calibration.json", "--blocks", "block_nope"],
     r"block 'block_nope' does not exist\. Available block names: \['block_brick'"),
    (["localize", "--calibration", "{w}/calibration.json", "--out", "{w}/notes.txt"],
     r"--out '.*notes\.txt' is a file; give a folder"),
    # ---- collect demos
    (["collect", "demos", "--task", "fly"], r"unknown task 'fly'\. Available tasks: \['pick', 'place'\]"),
    (["collect", "demos", "--task", "pick", "--n", "0"], r"--n: expected an integer >= 1, got 0"),
    (["collect", "demos", "--task", "pick", "--seed", "-1"], r"--seed: expected an integer >= 0, got -1"),
    (["collect", "demos", "--task", "pick", "--out", "{w}/model3.h5"],
     r"model3\.h5: not a demonstration file \(attribute lfd_schema is None, expected 'lfd\.demos/1'"),
    (["collect", "demos", "--task", "pick", "--out", "{w}/truncated.h5"], r"truncated\.h5: not a readable HDF5 file"),
    (["collect", "demos", "--task", "pick", "--out", "{w}/pick.h5"],
     r"pick\.h5 holds demonstrations with another lfd_seed, arm \(task='pick', seed=None, arm=None; this run: "
     r"task='pick', seed=0, arm='katana'\)"),
    (["collect", "demos", "--task", "pick", "--out", "{w}/notes.txt"],
     r"--out '.*notes\.txt': expected a file ending in \.h5"),
    (["collect", "demos", "--task", "pick", "--out", "{w}/folder"], r"--out '.*folder' is a folder; give a file path"),
    # ---- run-ds
    (["run-ds", "--task", "fly", "--target", "0.22", "0.05", "-0.095"],
     r"unknown task 'fly'\. Available tasks: \['pick', 'place'\]"),
    ([*PICK, "--max-time", "-1", "--model", "{w}/model3.h5"],
     r"--max-time: expected a finite number > 0 \[s\], got -1"),
    ([*PICK, "--frame", "moon", "--model", "{w}/model3.h5"],
     r"unknown --frame 'moon'\. Available frames: \['base', 'world'\]"),
    ([*PICK, "--move-target-at", "1", "--model", "{w}/model3.h5"],
     r"--move-target-at was given without --new-target: give both"),
    ([*PICK, "--move-target-at", "nan", "--new-target", "0.2", "0", "0", "--model", "{w}/model3.h5"],
     r"--move-target-at: expected a finite number in \[0, 20\) \[s\], got nan"),
    ([*PICK, "--move-target-at", "-1", "--new-target", "0.2", "0", "0", "--model", "{w}/model3.h5"],
     r"--move-target-at: expected a finite number in \[0, 20\) \[s\], got -1"),
    ([*PICK, "--yaw", "nan", "--model", "{w}/model3.h5"], r"--yaw: expected a finite number \[rad\], got nan"),
    ([*PICK, "--seed", "-1", "--model", "{w}/model3.h5"], r"--seed: expected an integer >= 0, got -1"),
    (["run-ds", "--task", "pick", "--target", "nan", "0.05", "-0.095", "--model", "{w}/model3.h5"],
     r"--target: expected three finite numbers X Y Z \[m\], got \(nan, 0\.05, -0\.095\)"),
    ([*PICK, "--new-target", "0.2", "inf", "0", "--move-target-at", "1", "--model", "{w}/model3.h5"],
     r"--new-target: expected three finite numbers X Y Z \[m\], got \(0\.2, inf, 0\.0\)"),
    (["run-ds", "--task", "pick", "--target", "5", "5", "5", "--no-video", "--model", "{w}/model3.h5", "--out",
      "{w}/run"],
     r"target \[5\.0, 5\.0, 5\.0\] m \(katana_base frame\) cannot be reached .*Refused before moving"),
    ([*PICK, "--model", "{w}/missing.h5", "--out", "{w}/run"],
     r"missing\.h5: DS model file not found; train one with `lfd train-seds"),
    ([*PICK, "--model", "{w}/demos.h5", "--out", "{w}/run"],
     r"--model .*demos\.h5 is not a DS model file \(.*\); expected a SEDS"),
    ([*PICK, "--model", "{w}/truncated.h5", "--out", "{w}/run"],
     r"--model .*truncated\.h5 is not a DS model file \(not a readable HDF5 file.*\); expected"),
    ([*PICK, "--model", "{w}/model2.h5", "--out", "{w}/run"],
     r"model2\.h5: the model is 2-D; run-ds needs a 3-D model"),
    ([*PICK, "--model", "{w}/model3.h5", "--demos", "{w}/nan_pick.h5", "--out", "{w}/run"],
     r"nan_pick\.h5:demo_000: target contains NaN .*first inf at index 1\); expected finite numbers"),
    ([*PICK, "--model", "{w}/model3.h5", "--demos", "{w}/demos.h5", "--out", "{w}/run"],
     r"demos\.h5: the demonstrations are 2-D but the model is 3-D"),
    ([*PICK, "--model", "{w}/model3.h5", "--out", "{w}/notes.txt"], r"--out '.*notes\.txt' is a file; give a folder"),
    (["build-tower", "--wait", "nan"], r"--wait nan, .*expected --wait >= 0 \[s\]"),
    # ---- push-floor
    (["push-floor", "--object", "cup", "--surface", "wood"], r"unknown object 'cup'\. Available objects: \['ball'"),
    (["push-floor", "--object", "brick", "--surface", "wood", "--distance", "0.5"],
     r"distances \[0\.5\] m: expected one or more push lengths in -0\.06 \.\. 0\.2 m"),
    # ---- train-push
    (["train-push", "{w}/missing.h5"], r"push dataset not found: .*missing\.h5"),
    (["train-push", "{w}/demos.h5"], r"demos\.h5 is an HDF5 file but not a push dataset \(no object/schema_version"),
    (["train-push", "{w}/truncated.h5"], r"truncated\.h5 is not a readable HDF5 push dataset \(corrupt or truncated"),
    (["train-push", "{w}/pushes/pushes.h5"], r"pushes\.h5: 0 usable pushes \(need 10\)"),
    (["train-push", "{w}/pushes/pushes.h5", "--features", "phi9"], r"--features: 'phi9' is not one of phi0, phi1"),
    (["train-push", "{w}/pushes/pushes.h5", "--model", "oracle"], r"--model: 'oracle' is not one of linear, knn"),
    (["train-push", "{w}/pushes/pushes.h5", "--folds", "1"], r"folds: expected 2\.\.20, got 1"),
    (["train-push", "{w}/pushes/pushes.h5", "--distance", "maybe"],
     r"--distance: expected auto, yes or no, got 'maybe'"),
    (["train-push", "{w}/pushes/pushes.h5", "--fit-on", "moon"],
     r"unknown --fit-on 'moon'\. Available choices: \['train', 'all'\]"),
    (["train-push", "{w}/pushes/pushes.h5", "--seed", "-1"], r"--seed: expected an integer >= 0, got -1"),
    (["train-push", "{w}/pushes/pushes.h5", "--out", "{w}/notes.txt"],
     r"--out '.*notes\.txt' is a file; give a folder"),
    # ---- push-to
    (["push-to", "0.0", "0.0", "--object", "cat", "--surface", "wood"],
     r"unknown object 'cat'\. Available objects: \['ball', 'duck', 'brick', 'can', 'slab'\]"),
    (["push-to", "0.0", "0.0", "--object", "ball", "--surface", "ice"],
     r"unknown surface 'ice'\. Available surfaces: \['wood'"),
    ([*PUSH_TO, "--tolerance", "0"], r"tolerance must be in \(0, 0\.2\] m, got 0\.0"),
    ([*PUSH_TO, "--tolerance", "nan"], r"tolerance must be in \(0, 0\.2\] m, got nan"),
    ([*PUSH_TO, "--max-pushes", "0"],
     r"max_pushes, max_first_tries and push_back_tries: expected integers >= 1, got 0,"),
    ([*PUSH_TO, "--planner", "oracle"], r"unknown planner 'oracle'\. Available planners: \['inverse', 'forward'\]"),
    ([*PUSH_TO, "--seed", "-1"], r"--seed: expected an integer >= 0, got -1"),
    ([*PUSH_TO, "--start", "nan", "0"],
     r"start \(nan, 0\.0\): expected two finite numbers X Y \[m\] inside the pushable region"),
    ([*PUSH_TO, "--goal", "0.3", "0.0"], r"give the goal once: --goal X Y or the arguments X Y, not both"),
    (["push-to", "--object", "ball", "--surface", "wood"], r"give the goal as --goal X Y"),
    (["push-to", "nan", "0.0", "--object", "ball", "--surface", "wood"],
     r"goal: expected two finite numbers X Y \[m\], got \(nan, 0\.0\)"),
    (["push-to", "5.0", "5.0", "--object", "ball", "--surface", "wood"],
     r"goal \(5\.000, 5\.000\) is outside the pushable region \(within 0\.6 m of the table centre"
     r".*nearest reachable goal"),
    ([*PUSH_TO, "--model", "{w}/missing.h5"], r"--model .*missing\.h5: push model not found"),
    ([*PUSH_TO, "--model", "{w}/demos.h5"],
     r"demos\.h5: not a push-model file \(format None, expected 'lfd\.push_model/1'\)"),
    ([*PUSH_TO, "--model", "{w}/truncated.h5"], r"truncated\.h5: not a readable HDF5 file \("),
    ([*PUSH_TO, "--out", "{w}/notes.txt"], r"--out '.*notes\.txt' is a file; give a folder"),
    # ---- reachability
    (["reachability", "--object", "cat"], r"unknown object 'cat'\. Available objects: \['ball'"),
    (["reachability", "--object", "ball", "--step", "0"], r"step must be in \[0\.01, 0\.5\] m, got 0\.0"),
    (["reachability", "--object", "ball", "--step", "nan"], r"step must be in \[0\.01, 0\.5\] m, got nan"),
    (["reachability", "--object", "ball", "--distance", "-0.1"], r"distance must be in \(0, 0\.2\] m, got -0\.1"),
    (["reachability", "--object", "ball", "--workers", "0"], r"--workers: expected an integer >= 1, got 0"),
    ([*PUSH_TO, "--reachability", "{w}/missing.h5"], r"missing\.h5"),
    ([*PUSH_TO, "--setup-workers", "0"], r"--setup-workers: expected an integer >= 1, got 0"),
    ([*PUSH_TO, "--learn", "{w}/notes.txt"], r"--learn '.*notes\.txt': expected a file ending in \.h5 or \.hdf5"),
    ([*PUSH_TO, "--learn", "{w}/new.h5", "--prior-strength", "nan"],
     r"--prior-strength: expected a finite number > 0, got nan"),
    (["learn-pushing", "--object", "cat", "--surface", "wood"], r"unknown object 'cat'\. Available objects: \['ball'"),
    (["learn-pushing", "--object", "ball", "--surface", "wood", "--goals", "0"],
     r"--goals 0: expected at least 1 goal"),
    (["learn-pushing", "--object", "ball", "--surface", "wood", "--prior-strength", "-1"],
     r"--prior-strength: expected a finite number > 0, got -1"),
    (["learn-pushing", "--object", "ball", "--surface", "wood", "--model", "{w}/demos.h5"],
     r"demos\.h5: not a push-model file"),
    (["learn-pushing", "--object", "duck", "--surface", "wood", "--learn", "{w}/pushes/pushes.h5"],
     r"pushes\.h5 holds a dataset with object='ball', not 'duck'"),
    (["learn-pushing", "--object", "ball", "--surface", "wood", "--seed", "-1"],
     r"--seed: expected an integer >= 0, got -1"),
    (["reachability", "--object", "ball", "--seed", "-1"], r"--seed: expected an integer >= 0, got -1"),
    (["reachability", "--object", "ball", "--backend", "magic"],
     r"unknown backend 'magic'\. Available backends: \['local', 'ray'\]"),
    (["reachability", "--object", "ball", "--out", "{w}/notes.txt"], r"--out '.*notes\.txt' is a file; give a folder"),
    # pack
    (["pack", "{w}/nowhere.h5", "--out", "{w}/packed.h5"], r"push dataset not found: .*nowhere\.h5"),
    (["pack", "{w}/demos.h5", "--out", "{w}/packed.h5"],
     r"demos\.h5 is an HDF5 file but not a push dataset \(no object/schema_version"),
    (["pack", "{w}/pushes.h5", "--out", "{w}/folder"], r"--out '.*folder' is a folder; give a file path"),
    (["pack", "{w}/pushes/pushes.h5", "--out", "{w}/pushes/pushes.h5"],
     r"--out '.*pushes\.h5' exists; choose a new file \(pack never overwrites\)"),
    # info
    (["info", "{w}/nowhere.h5"], r"nowhere\.h5: file not found"),
    (["info", "{w}/folder"], r"folder is a folder; give one of the files in it"),
    (["info", "{w}/truncated.h5"], r"truncated\.h5: an HDF5 file lfd cannot read \(.*truncated file"),
    # ---- build-tower
    (["build-tower", "--strategy", "tallest"],
     r"unknown strategy 'tallest'\. Available strategies: \['height', 'given', 'random'\]"),
    (["build-tower", "--objects", "block_nope"],
     r"unknown objects \['block_nope'\]\. Available objects: \['block_brick'"),
    (["build-tower", "--wait", "-1"], r"--wait -1\.0, .*: expected --wait >= 0 \[s\]"),
    (["build-tower", "--seed", "-1"], r"--seed: expected an integer >= 0, got -1"),
    (["build-tower", "--calibration", "{w}/missing.json"],
     r"missing\.json: no calibration model there \(expected an existing file\)"),
    (["build-tower", "--calibration", "{w}/points.json", "--pca", "{w}/folder", "--pick-model", "{w}/model3.h5",
      "--place-model", "{w}/model3.h5"],
     r"points\.json is not an lfd calibration file \(expected \"format\": \"lfd-calibration\"\)"),
    (["build-tower", "--calibration", "{w}/calibration.json", "--pca", "{w}/folder", "--pick-model",
      "{w}/model3.h5", "--place-model", "{w}/model3.h5"],
     r"folder: no pca model there \(expected a folder holding preprocessing\.h5"),
    (["build-tower", "--out", "{w}/notes.txt"], r"--out '.*notes\.txt' is a file; give a folder"),
    # ---- collect pushes
    (["collect", "pushes", "--object", "cat", "--surface", "wood"],
     r"unknown object 'cat'\. Available objects: \['ball'"),
    (["collect", "pushes", "--object", "ball", "--surface", "ice"],
     r"unknown surface 'ice'\. Available surfaces: \['wood', 'rubber'\]"),
    ([*PUSH, "--directions", "7"], r"unknown direction mode '7'\. Available modes: \['uniform', '32', 'obstacles'\]"),
    (["collect", "pushes", "--object", "ball", "--surface", "wood", "--n", "0"],
     r"--n: expected an integer >= 1, got 0"),
    ([*PUSH, "--workers", "0"], r"--workers: expected an integer >= 1, got 0"),
    ([*PUSH, "--episode-len", "0"], r"--episode-len: expected an integer >= 1, got 0"),
    ([*PUSH, "--image-hz", "-1"], r"--image-hz: expected a finite number >= 0 \[Hz\], got -1"),
    ([*PUSH, "--vision-hz", "0"], r"--vision-hz: expected a finite number >= 0\.5 \[Hz\], got 0"),
    ([*PUSH, "--depth-noise-mm", "nan"], r"--depth-noise-mm: expected a finite number >= 0 \[mm\], got nan"),
    ([*PUSH, "--drift-deg", "-1"], r"--drift-deg: expected a finite number >= 0 \[deg\], got -1"),
    ([*PUSH, "--distance-range", "0.2", "0.1"],
     r"distance range 0\.2 \.\. 0\.1 m: expected -0\.06 <= min <= max <= 0\.2 m"),
    ([*PUSH, "--distance-range", "nan", "0.1"], r"distance range nan \.\. 0\.1 m: expected -0\.06 <= min"),
    ([*PUSH, "--push-speed", "nan"], r"--push-speed: expected a finite number >= 0\.01 \[m/s\], got nan"),
    ([*PUSH, "--seed", "-1"], r"--seed: expected an integer >= 0, got -1"),
    ([*PUSH, "--backend", "magic"], r"unknown backend 'magic'\. Available backends: \['local', 'ray'\]"),
    ([*PUSH, "--ray-address", "foo"], r"--ray-address needs --backend ray"),
    ([*PUSH, "--out", "{w}/demos.h5"], r"demos\.h5 is an HDF5 file but not a push dataset \(no object/schema_version"),
    ([*PUSH, "--out", "{w}/truncated.h5"], r"truncated\.h5 is not a readable HDF5 push dataset \(corrupt or truncated"),
    ([*PUSH, "--out", "{w}/folder"], r"folder is a folder, not a push dataset file"),
    ([*PUSH, "--out", "{w}/pushes/pushes.h5", "--push-speed", "0.1"],
     r"pushes\.h5 was collected with push_speed=0\.25, not 0\.1; resume it with the same setting"),
    ([*PUSH, "--out", "{w}/pushes/pushes.h5", "--drift-mm", "3"],
     r"pushes\.h5 was collected with drift_mm=0\.0, not 3\.0"),
    ([*PUSH, "--out", "{w}/pushes/pushes.h5", "--object", "duck"],
     r"pushes\.h5 holds a dataset with object='ball', not 'duck'; choose another --out"),
    ([*PUSH, "--out", "{w}/bad_metrics/pushes.h5"], r"bad_metrics/metrics\.json: not valid JSON \(.*\); move it away"),
    ([*PUSH, "--metrics", "{w}/notes.txt"], r"notes\.txt: not valid JSON \("),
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
    assert re.search(needle, out), f"the message does not match {needle!r}:\n{out}"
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
