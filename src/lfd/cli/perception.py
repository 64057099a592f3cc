"""Perception commands: ``lfd collect images``, ``lfd collect calibration``, ``lfd train-pca``,
``lfd calibrate`` and ``lfd localize`` (Katana study, practical section 2 and 4.2.1)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from lfd.cli.app import app, collect_app
from lfd.cli.progress import print_wrote, progress
from lfd.errors import InvalidInputError
from lfd.validation import check_choice, check_number

_ALL_BLOCKS = "the five catalogue blocks, lfd.sim.katana_scene.BLOCKS"


def _data(*parts: str) -> Path:
    from lfd.paths import default_data_dir

    return default_data_dir().joinpath(*parts)


def _at_least(minimum: int, **counts: int) -> None:
    """Refuse a count option below ``minimum`` (named as the command-line option)."""
    for name, value in counts.items():
        check_number(value, f"--{name.replace('_', '-')}", minimum=minimum, integer=True)


def _names(text: str) -> list[str]:
    out = [t.strip() for t in text.split(",") if t.strip()]
    return out


def _blocks(text: str | None) -> list[str]:
    """Comma-separated block names, or (None) every catalogue block."""
    if text is None:
        from lfd.tasks.katana.setup import KATANA_BLOCKS

        return list(KATANA_BLOCKS)
    return _names(text)


# ---------------------------------------------------------------- collect images
@collect_app.command("images")
def collect_images_cmd(
    output: Annotated[Path | None, typer.Option(
        "--out", "--output", help="HDF5 image set (default data/images/image_set.h5)")] = None,
    objects: Annotated[str | None, typer.Option(
        help=f"comma-separated blocks to photograph (default: {_ALL_BLOCKS})")] = None,
    images_per_object: Annotated[int, typer.Option(help="training images per object")] = 10,
    test_per_object: Annotated[int, typer.Option(help="test images per object")] = 5,
    test_fraction: Annotated[float | None, typer.Option(
        help="instead: fraction of images-per-object moved to the test set")] = None,
    unknown_objects: Annotated[str, typer.Option(help="untrained blocks, test set only ('' for none)")] = \
        "block_unknown",
    unknown_images: Annotated[int, typer.Option(help="test images per untrained block")] = 5,
    empty_images: Annotated[int, typer.Option(help="test images of an empty spot (cross or table)")] = 5,
    jitter_test: Annotated[bool, typer.Option(help="lighting jitter on the test images")] = True,
    jitter_train: Annotated[bool, typer.Option(help="lighting jitter on the training images")] = True,
    table_images_per_object: Annotated[int, typer.Option(
        help="extra training images per object at random table spots among the other blocks, arm above")] = 20,
    test_placement: Annotated[str, typer.Option(
        help="where test images are taken: table (random spots among the other blocks) or cross")] = "table",
    view_noise: Annotated[float, typer.Option(
        help="std of the error of the point the camera is sent above, table shots [m]")] = 0.002,
    distractors: Annotated[bool, typer.Option(help="other blocks on the table around a table shot")] = True,
    width: Annotated[int, typer.Option(help="image width [px]")] = 640,
    height: Annotated[int, typer.Option(help="image height [px]")] = 480,
    png: Annotated[bool, typer.Option(help="also write training/ and testing/ PNG folders")] = False,
    resume: Annotated[bool, typer.Option(help="continue an interrupted collection with the same plan")] = True,
    overwrite: Annotated[bool, typer.Option(help="replace an image set collected with other settings")] = False,
    seed: Annotated[int, typer.Option(help="seed of yaw, offset, table spots and lighting draws")] = 0,
) -> None:
    """Photograph each block with the wrist camera: on the capture cross (the practical's pca/grab) and at
    random table spots, the arm above them as when it recognises a block on the table."""
    from lfd.io.image_sets import PLACEMENTS, check_target, export_pngs, load_image_set
    from lfd.io.metrics import write_metrics
    from lfd.tasks.katana.images import collect_images, load_katana_cell, plan_image_collection

    check_choice(test_placement, PLACEMENTS, "--test-placement", plural="placements")
    check_number(view_noise, "--view-noise", minimum=0, unit="m")
    _at_least(1, images_per_object=images_per_object)
    _at_least(0, test_per_object=test_per_object, unknown_images=unknown_images, empty_images=empty_images,
              table_images_per_object=table_images_per_object)
    _at_least(16, width=width, height=height)
    if test_fraction is not None:
        check_number(test_fraction, "--test-fraction", minimum=0, maximum=1, min_open=True, max_open=True)
    output = output or _data("images", "image_set.h5")
    check_target(output, "", overwrite=True)  # a folder or another kind of file: refused before the cell loads
    unknown = _names(unknown_objects)
    cell = load_katana_cell(with_unknown_block="block_unknown" in unknown)
    plan = plan_image_collection(cell.model, _blocks(objects), images_per_object=images_per_object,
                                 test_per_object=test_per_object, test_fraction=test_fraction,
                                 unknown_objects=unknown, unknown_images=unknown_images, empty_images=empty_images,
                                 seed=seed, jitter_train=jitter_train, jitter_test=jitter_test, width=width,
                                 height=height, table_images_per_object=table_images_per_object,
                                 test_placement=test_placement, view_noise_m=view_noise, distractors=distractors,
                                 cell=cell)
    check_target(output, plan.hash(), overwrite=overwrite or not resume)
    with progress("grabbing wrist images", len(plan.shots)) as cb:
        res = collect_images(plan, output, cell=cell, resume=resume, progress=cb)
    if png:
        export_pngs(load_image_set(output), Path(output).parent)
    n_train = sum(res.counts.get("train", {}).values())
    n_test = sum(res.counts.get("test", {}).values())
    mpath = write_metrics(Path(output).parent, {"command": "collect images", "n_images": res.n_images,
                                                "n_train": n_train, "n_test": n_test, "counts": res.counts,
                                                "seed": seed, "resumed": res.resumed, "options": plan.options})
    typer.echo(f"{res.n_images} images ({n_train} train, {n_test} test; {res.n_new} new"
               f"{', resumed' if res.resumed else ''}) of {width}x{height}")
    print_wrote([output, mpath])


# ---------------------------------------------------------------- train-pca
@app.command("train-pca")
def train_pca_cmd(
    images: Annotated[Path | None, typer.Option(help="HDF5 image set (default data/images/image_set.h5)")] = None,
    output: Annotated[Path | None, typer.Option(
        "--out", "--output", help="output folder (default data/pca)")] = None,
    objects: Annotated[str | None, typer.Option(
        help="comma-separated objects to train (default: the set's objects)")] = None,
    energy: Annotated[float, typer.Option(help="PCA energy threshold")] = 0.85,
    n_components: Annotated[int | None, typer.Option(help="fix the number of eigen-images instead")] = None,
    width: Annotated[int, typer.Option(help="resized width [px]")] = 128,
    height: Annotated[int, typer.Option(help="resized height [px]")] = 96,
    subtract_background: Annotated[bool, typer.Option(help="subtract the empty-cross image")] = True,
    align: Annotated[bool, typer.Option(help="segment the object and turn it to its principal axis")] = True,
    normalize: Annotated[str, typer.Option(help="grey channel: none, unit or table")] = "table",
    channels: Annotated[str, typer.Option(
        help="chroma (silhouette + chromaticity: shadow-invariant) or grey (the practical's grey image)")] = "chroma",
    reject_factor: Annotated[float, typer.Option(help="rejection distance / largest training distance")] = 2.0,
    per_class: Annotated[bool, typer.Option(
        "--per-class/--global-threshold", help="one rejection threshold per object, or one for all")] = True,
    seed: Annotated[int, typer.Option(help="unused by the deterministic PCA; recorded")] = 0,
) -> None:
    """Train the PCA recogniser on the training split; evaluate accuracy and rejection on the test split."""
    from lfd.io.image_sets import load_image_set
    from lfd.io.metrics import write_metrics
    from lfd.perception.recognition import Preprocessing
    from lfd.tasks.katana.pca_training import TrainSettings, evaluate_on_image_set, train_on_image_set

    check_number(reject_factor, "--reject-factor", minimum=0, min_open=True)
    if n_components is not None:
        _at_least(1, n_components=n_components)
    check_number(energy, "--energy", minimum=0, maximum=1, min_open=True)
    _at_least(8, width=width, height=height)
    from lfd.validation import check_out_folder

    if output is not None:
        check_out_folder(output)
    prep = Preprocessing(width, height, subtract_background, normalize, align, channels=channels if align else "grey")
    images = images or _data("images", "image_set.h5")
    output = output or _data("pca")
    s = load_image_set(images)
    trained = _names(objects) if objects else s.object_names
    settings = TrainSettings(prep, energy, n_components, reject_factor, per_class)
    with progress("training PCA", 1) as cb:
        rec = train_on_image_set(s, trained, settings)
        cb(1, 1)
    rec.save(output)
    classes = rec.label_names
    n_train = int(s.mask("train", trained).sum())
    metrics: dict = {"command": "train-pca", "images": str(images), "objects": classes, "energy": energy,
                     "n_components": rec.recognizer.n_components, "n_train": n_train,
                     "preprocessing": prep.__dict__, "reject_threshold": rec.recognizer.reject_threshold,
                     "reject_factor": reject_factor, "per_class": per_class,
                     "class_thresholds": rec.recognizer.class_thresholds_.tolist(), "seed": seed}
    sc = evaluate_on_image_set(rec, s, trained)
    acc, rej = sc.accuracy, sc.reject_rate
    if sc.n_test:
        metrics.update({k: v for k, v in sc.as_dict().items() if k not in ("reject_rate", "n_reject_test",
                                                                            "reject_rate_by_label")})
        from lfd.viz.katana_plots import plot_confusion

        plot_confusion(sc.confusion, classes, Path(output) / "confusion_matrix.png")
    if sc.n_reject_test:
        metrics.update({"reject_rate": rej, "n_reject_test": sc.n_reject_test,
                        "reject_rate_by_label": sc.reject_rate_by_label})
    saving = rec.recognizer.storage_saving()
    metrics["storage"] = {"before": saving.before, "after": saving.after, "saving": saving.saving,
                          "bytes_before_int32": 4 * saving.before, "bytes_after_int32": 4 * saving.after}
    from lfd.viz.katana_plots import plot_pca

    plot_pca(rec, Path(output))
    mpath = write_metrics(output, metrics)
    typer.echo(f"PCA: {rec.recognizer.n_components} eigen-images for {energy:.0%} energy, {n_train} training "
               f"images; accuracy {acc:.1%} on {sc.n_test} test images; rejected {rej:.1%} of "
               f"{sc.n_reject_test} untrained/empty; memory saved {saving.saving:.0%}")
    print_wrote([output, mpath])


# ---------------------------------------------------------------- calibration
def _check_json_target(path: Path, fmt: str, kind: str) -> None:
    """An output JSON must end in .json, not be a folder, and if it exists be an lfd ``kind`` (``fmt``)."""
    from lfd.io.json_document import json_format
    from lfd.validation import check_out_file

    check_out_file(path, (".json",))
    found = json_format(path)
    if found is not None and found != fmt:
        raise InvalidInputError(f"--out '{path}' exists and is not an lfd {kind} (format {found or 'none'!r}); "
                                "refusing to overwrite it")


@collect_app.command("calibration")
def collect_calibration_cmd(
    output: Annotated[Path | None, typer.Option(
        "--out", "--output", help="points JSON (default data/calibration/points.json)")] = None,
    points: Annotated[int, typer.Option(help="points used for fitting")] = 8,
    validate: Annotated[int, typer.Option(help="new points for validation")] = 10,
    block: Annotated[str, typer.Option(help="block placed on each point")] = "block_cube",
    pixel_noise: Annotated[float, typer.Option(help="std of centroid noise [px]")] = 0.5,
    placement_noise: Annotated[float, typer.Option(help="std of placement error [m]")] = 0.001,
    save_images: Annotated[bool, typer.Option(help="write the overhead images as PNG")] = False,
    seed: Annotated[int, typer.Option(help="seed of points and noise")] = 0,
) -> None:
    """Move the tool to table points (FK) and locate a block there in the overhead image."""
    from lfd.io.calibration_points import FORMAT as POINTS_FORMAT
    from lfd.io.calibration_points import save_points
    from lfd.io.metrics import write_metrics
    from lfd.tasks.katana.calibration import collect_calibration_points

    _at_least(2, points=points)
    _at_least(0, validate=validate)
    check_number(pixel_noise, "--pixel-noise", minimum=0, unit="px")
    check_number(placement_noise, "--placement-noise", minimum=0, unit="m")
    output = output or _data("calibration", "points.json")
    _check_json_target(output, POINTS_FORMAT, "calibration-points file")
    with progress("calibration points", points + validate) as cb:
        pts = collect_calibration_points(points, validate, seed=seed, block=block, pixel_noise_px=pixel_noise,
                                         placement_noise_m=placement_noise, progress=cb,
                                         image_dir=Path(output).parent / "images" if save_images else None)
    save_points(output, pts)
    n_fit = int((pts.split == "fit").sum())
    mpath = write_metrics(Path(output).parent / "collect_metrics.json",
                  {"command": "collect calibration", "n_fit": n_fit, "n_validate": int(len(pts.split) - n_fit),
                   **pts.meta})
    typer.echo(f"{len(pts.split)} point pairs ({n_fit} fit, {len(pts.split) - n_fit} validate; "
               f"{pts.meta['n_failed']} failed)")
    print_wrote([output, mpath])


@app.command("calibrate")
def calibrate_cmd(
    points: Annotated[Path | None, typer.Option(help="points JSON (default data/calibration/points.json)")] = None,
    output: Annotated[Path | None, typer.Option(
        "--out", "--output", help="calibration file (default data/calibration/calibration.json)")]
    = None,
    method: Annotated[str, typer.Option(help="two-stage, umeyama, ransac or soft-l1")] = "two-stage",
    threshold_mm: Annotated[float, typer.Option(help="inlier threshold of ransac / soft-l1 scale [mm]")] = 5.0,
    seed: Annotated[int, typer.Option(help="seed of RANSAC sampling")] = 0,
) -> None:
    """Fit X_robot = G R(theta) X_cam + P to the fit points; validate on the new points (RMS mm)."""
    import numpy as np

    from lfd.io.calibration_file import FORMAT as CALIBRATION_FORMAT
    from lfd.io.calibration_file import save_calibration
    from lfd.io.calibration_points import load_points
    from lfd.io.metrics import write_metrics
    from lfd.learn.calibration import METHODS, fit_calibration

    check_choice(method, METHODS, "method")
    check_number(threshold_mm, "--threshold-mm", minimum=0, min_open=True, unit="mm")
    points = points or _data("calibration", "points.json")
    output = output or _data("calibration", "calibration.json")
    _check_json_target(output, CALIBRATION_FORMAT, "calibration file")
    pts = load_points(points)
    uv, xy = pts.select("fit")
    cal = fit_calibration(uv, xy, method, rng=np.random.default_rng(seed), threshold_m=threshold_mm / 1000)
    vuv, vxy = pts.select("validate")
    val = float(cal.rms_error_m(vuv, vxy) * 1000) if len(vuv) else float("nan")
    others = {m: float(fit_calibration(uv, xy, m, rng=np.random.default_rng(seed)).rms_error_m(vuv, vxy) * 1000)
              for m in METHODS} if len(vuv) else {}
    save_calibration(output, cal, camera=pts.meta.get("camera", "overhead"),
                     image_size=(pts.meta.get("image_width", 640), pts.meta.get("image_height", 480)),
                     table_z=pts.meta.get("table_z", float("nan")))
    mpath = write_metrics(Path(output).parent, {
        "command": "calibrate", "method": method, "G": cal.scale, "theta": cal.theta,
        "P": cal.translation.tolist(), "flip_v": cal.flip_v, "n_fit": len(uv), "n_validate": len(vuv),
        "fit_rms_mm": cal.rms_m * 1000, "residuals_mm": (cal.residuals_m * 1000).tolist(),
        "inliers": cal.inliers.tolist(), "validation_rms_mm": val,
        "validation_max_mm": float(cal.errors_m(vuv, vxy).max() * 1000) if len(vuv) else float("nan"),
        "validation_rms_mm_by_method": others, "seed": seed})
    typer.echo(f"{method}: G = {cal.scale * 1000:.4f} mm/px, theta = {np.degrees(cal.theta):.2f} deg, "
               f"P = ({cal.translation[0]:.4f}, {cal.translation[1]:.4f}) m; fit RMS {cal.rms_m * 1000:.2f} mm on "
               f"{len(uv)} points, validation RMS {val:.2f} mm on {len(vuv)} new points")
    print_wrote([output, mpath])


@app.command("localize")
def localize_cmd(
    calibration: Annotated[Path | None, typer.Option(help="calibration file")] = None,
    output: Annotated[Path | None, typer.Option(
        "--out", "--output", help="output folder (default data/localize)")] = None,
    blocks: Annotated[str | None, typer.Option(help=f"blocks scattered at random (default: {_ALL_BLOCKS})")] = None,
    max_obj: Annotated[int, typer.Option(help="MAX_OBJ")] = 10,
    threshold: Annotated[float, typer.Option(help="LOCALIZATION_THRESHOLD")] = 20.0,
    mode: Annotated[str, typer.Option(help="chroma (shadow-invariant) or grey (the practical's)")] = "chroma",
    seed: Annotated[int, typer.Option(help="seed of the random layout")] = 0,
) -> None:
    """Scatter blocks at random, locate them in the overhead image, report robot-frame errors (truth for scoring)."""
    import cv2
    import numpy as np

    from lfd.io.calibration_file import load_calibration
    from lfd.io.metrics import write_metrics
    from lfd.perception.localization import MODES, draw_overlay, localize_blobs, match_to_truth
    from lfd.robots.katana import world_to_base
    from lfd.sim.katana_scene import apply_layout, block_info, random_block_layout
    from lfd.tasks.katana.setup import OVERHEAD_CAMERA, katana_cell
    from lfd.validation import check_out_folder

    _at_least(1, max_obj=max_obj)
    check_number(threshold, "--threshold", minimum=0, maximum=255, min_open=True, max_open=True,
                 unit="difference-image grey level")
    check_choice(mode, MODES, "--mode", plural="modes")
    calibration = calibration or _data("calibration", "calibration.json")
    output = check_out_folder(output or _data("localize"))
    cf = load_calibration(calibration)
    names = _blocks(blocks)
    for name in names:
        block_info(name)  # a typo is refused naming the valid blocks, before the cell loads
    cell = katana_cell(with_unknown_block=False).cell
    w, h = cf.image_size
    with progress("localising", 2) as cb:
        background = cell.render_rgb(OVERHEAD_CAMERA, w, h)
        layout = random_block_layout(np.random.default_rng(seed), cell, names)
        apply_layout(cell, layout)
        img = cell.render_rgb(OVERHEAD_CAMERA, w, h)
        cb(1, 2)
        loc = localize_blobs(img, background, max_obj=max_obj, threshold=threshold, mode=mode,
                             calibration=cf.calibration)
        cb(2, 2)
    true_xy = np.array([world_to_base(cell, layout[n][0])[:2] for n in names])
    found = loc.positions_robot if loc.positions_robot is not None else np.zeros((0, 2))
    idx, dist = match_to_truth(found, true_xy)
    labels = ["?"] * len(loc.blobs)
    for n, i in zip(names, idx, strict=True):
        if i >= 0:
            labels[i] = n.replace("block_", "")
    Path(output).mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(Path(output) / "overlay.png"), cv2.cvtColor(draw_overlay(img, loc, labels), cv2.COLOR_RGB2BGR))
    err_mm = dist * 1000
    missed = [n for n, i in zip(names, idx, strict=True) if i < 0]
    # a missed block has no error to average, so it fails the figures instead of vanishing from them:
    # max/mean are over every block (NaN as soon as one is missed), n_missed says how many
    found_err = err_mm[np.isfinite(err_mm)]
    max_err = float(err_mm.max()) if len(err_mm) and not missed else float("nan")
    mean_err = float(err_mm.mean()) if len(err_mm) and not missed else float("nan")
    mpath = write_metrics(output, {"command": "localize", "n_blocks": len(names), "n_found": len(loc.blobs),
                           "n_missed": len(missed), "missed": missed,
                           "errors_mm": {n: e for n, e in zip(names, err_mm.tolist(), strict=True)},
                           "max_error_mm": max_err, "mean_error_mm": mean_err,
                           "max_error_found_mm": float(found_err.max()) if len(found_err) else float("nan"),
                           "positions_robot": found.tolist(), "mode": mode, "seed": seed})
    typer.echo(f"found {len(loc.blobs)} of {len(names)} blocks"
               + (f"; MISSED {', '.join(missed)} (max/mean error undefined: NaN)" if missed else "")
               + f"; error mean {mean_err:.2f} mm, max {max_err:.2f} mm (robot frame)")
    print_wrote([output, mpath])
