"""``lfd collect calibration``: robot/pixel point pairs for the camera-to-robot calibration (practical 2.3.2).

As on the real robot, for each of N chosen table points:

1. the arm's tool is moved (top-down, joint-space motion, collision-checked) to just above the point
   and its position is read from forward kinematics (the practical's ``disp``), in the robot base frame;
2. the arm goes back home, out of the overhead camera's way;
3. a block is placed on the point (by the student: :meth:`Cell.set_object_pose`, with optional
   placement noise ``placement_noise_m``) and located in the overhead image by blob localisation
   against the clean-table background (the practical's ``tester``; optional extra ``pixel_noise_px``).

The pairs (robot x, y) <-> (pixel u, v) are written to a JSON file with a ``split`` per point: ``fit``
points for ``lfd calibrate`` and ``validate`` points (new, independent ones) for its RMS error. The
true block centres (robot frame) are stored for scoring only.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from lfd.errors import InvalidInputError
from lfd.io.calibration_points import CalibrationPoints
from lfd.perception.localization import LOCALIZATION_THRESHOLD, localize_blobs
from lfd.tasks.katana.setup import OVERHEAD_CAMERA, block_rest_z, load_katana_cell, park_blocks, setup_for
from lfd.validation import check_choice

#: Tool height above the table when pointing at a calibration point [m] (finger tips just clear it).
POINT_TOOL_HEIGHT = 0.03

Progress = Callable[[int, int], None]


def choose_points(rng: np.random.Generator, n: int, *, r_min: float = 0.17, r_max: float = 0.31,
                  angle_range: tuple[float, float] = (-1.9, 1.9), min_gap: float = 0.05,
                  table_z_base: float = -0.12) -> np.ndarray:
    """``n`` random table points (n, 3) in the base frame [m], inside the top-down reach annulus and at
    least ``min_gap`` apart (the gap is relaxed if they do not fit)."""
    pts: list[np.ndarray] = []
    gap = min_gap
    tries = 0
    while len(pts) < n:
        tries += 1
        if tries > 2000:
            gap *= 0.7
            tries = 0
        r = float(np.sqrt(rng.uniform(r_min**2, r_max**2)))
        a = float(rng.uniform(*angle_range))
        p = np.array([r * np.cos(a), r * np.sin(a), table_z_base])
        if all(np.linalg.norm(p[:2] - q[:2]) >= gap for q in pts):
            pts.append(p)
    return np.array(pts).reshape(-1, 3)


def collect_calibration_points(
    n_points: int = 8,
    n_validate: int = 10,
    *,
    seed: int = 0,
    block: str = "block_cube",
    pixel_noise_px: float = 0.5,
    placement_noise_m: float = 0.001,
    threshold: float = LOCALIZATION_THRESHOLD,
    width: int = 640,
    height: int = 480,
    image_dir: str | Path | None = None,
    progress: Progress | None = None,
    cell=None,  # noqa: ANN001
) -> CalibrationPoints:
    """Collect ``n_points`` fitting and ``n_validate`` validation pairs (see the module docstring).

    Args:
        seed: one generator for the points, the placement and the pixel noise.
        block: the block put on each point.
        pixel_noise_px: std of Gaussian noise added to each located centroid [px] (the real camera's
            jitter, beyond the renderer's pixel quantisation).
        placement_noise_m: std of the student's placement error [m] per axis.
        image_dir: if given, the background and each overhead image are saved there as PNG.
    """
    import cv2

    from lfd.control.motion import move_to_joints
    from lfd.robots.katana import KATANA, base_to_world, solve_top_down, world_to_base

    if n_points < 2:
        raise InvalidInputError(f"n_points: the model has 4 unknowns, 2 per point: need >= 2, got {n_points}")
    rng = np.random.default_rng(seed)
    cell = cell or load_katana_cell(with_unknown_block=False)
    setup = setup_for(cell)
    check_choice(block, setup.blocks, "block")
    arm, ik = setup.arm, setup.ik
    q_home = np.asarray(KATANA.home, dtype=float)
    table_z_base = float(world_to_base(cell, np.zeros(3))[2])
    pts_base = choose_points(rng, n_points + n_validate, table_z_base=table_z_base)
    split = np.array(["fit"] * n_points + ["validate"] * n_validate, dtype=object)
    background = cell.render_rgb(OVERHEAD_CAMERA, width, height)
    if image_dir is not None:
        Path(image_dir).mkdir(parents=True, exist_ok=True)
        cv2.imwrite(str(Path(image_dir) / "background.png"), cv2.cvtColor(background, cv2.COLOR_RGB2BGR))
    robot, pixels, truth, keep = [], [], [], []
    rest_z = block_rest_z(cell, block)
    for k, p in enumerate(pts_base):
        target_w = base_to_world(cell, p + np.array([0.0, 0.0, POINT_TOOL_HEIGHT]))
        res = solve_top_down(ik, target_w, 0.0, cell=cell, q0=arm.q)
        hover = solve_top_down(ik, target_w + np.array([0.0, 0.0, 0.08]), 0.0, cell=cell, q0=res.q)
        ok = res.success and hover.success
        if ok:
            for q in (hover.q, res.q):
                ok = ok and move_to_joints(arm, q, speed_scale=0.6).success
        if ok:
            tool_base = world_to_base(cell, arm.tool_pose()[0])  # FK of the measured joints ("disp")
            for q in (hover.q, q_home):
                move_to_joints(arm, q, speed_scale=0.6, check_collisions=False)
            place_base = tool_base[:2] + rng.normal(0.0, placement_noise_m, 2)
            place_w = base_to_world(cell, np.array([place_base[0], place_base[1], table_z_base]))
            place_w[2] = rest_z
            cell.set_object_pose(block, place_w, float(rng.uniform(-np.pi, np.pi)))
            img = cell.render_rgb(OVERHEAD_CAMERA, width, height)
            park_blocks(cell, [block])
            loc = localize_blobs(img, background, max_obj=1, threshold=threshold)
            if image_dir is not None:
                cv2.imwrite(str(Path(image_dir) / f"point_{k:02d}.png"), cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
            ok = bool(loc.blobs)
            if ok:
                uv = loc.blobs[0].centroid_px + rng.normal(0.0, pixel_noise_px, 2)
                robot.append(tool_base[:2])
                pixels.append(uv)
                truth.append(world_to_base(cell, place_w)[:2])
        else:
            move_to_joints(arm, q_home, speed_scale=0.6, check_collisions=False)
        keep.append(ok)
        if progress is not None:
            progress(k + 1, len(pts_base))
    keep_a = np.array(keep)
    meta = {"seed": seed, "block": block, "camera": OVERHEAD_CAMERA, "image_width": width, "image_height": height,
            "pixel_noise_px": pixel_noise_px, "placement_noise_m": placement_noise_m, "threshold": threshold,
            "robot_frame": KATANA.base_body, "table_z": table_z_base, "n_requested": int(len(pts_base)),
            "n_failed": int((~keep_a).sum())}
    return CalibrationPoints(np.array(robot).reshape(-1, 2), np.array(pixels).reshape(-1, 2), split[keep_a],
                             np.array(truth).reshape(-1, 2), meta)


__all__ = [
    "OVERHEAD_CAMERA",
    "choose_points",
    "collect_calibration_points",
]
