"""``lfd collect images``: wrist-camera images of each block, on the capture cross (practical 2.2.3) and
where the blocks really lie.

As on the real robot: the arm goes to the image-capture pose above the marked cross (the practical's
``pca`` command: tool straight down, ``capture_height`` above the cross, gripper open so the fingers
stay out of the view), then each block is put on the cross in turn, at a random yaw and a few mm off
the centre (that is the student placing it: :meth:`Cell.set_object_pose`; the other blocks wait off
the table), and the wrist camera grabs a 640 x 480 RGB image (``grab``). One image of the empty cross
is the background (``bknd``). Test images get lighting jitter (every light's position moved and its
intensity scaled) unless told otherwise, so the test set has lighting the training set never saw.

*Table shots* (:class:`Shot` ``place="table"``) photograph a block where the tower finds it: at a random
spot and yaw inside the reach annulus, the other blocks scattered around, and the arm sent above it as
:func:`lfd.tasks.katana.recognition.recognize_at` sends it (the commanded point carries the overhead
localisation's error), so its shadow and the neighbours are in view. Each image records ``view_uv``, the
pixel where the commanded point appears (the pixel the object should be at).

The collection is first *planned* (:func:`plan_image_collection`: every shot's object, yaw, offset and
lighting drawn from one seeded generator) and then *executed* (:func:`collect_images`), which appends
each image to the HDF5 file (:mod:`lfd.io.image_sets`) and flushes; rerunning the same command resumes
after the last saved image.

The scene has five blocks; ``UNKNOWN_BLOCK`` is an extra, untrained-looking block (an orange hexagonal
nut-like prism) added to the cell by :mod:`lfd.tasks.katana.setup` so that rejection of an untrained
object can be measured while all five catalogue blocks are trained.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from lfd.errors import InvalidInputError, MotionError, SceneError
from lfd.io.image_sets import EMPTY_LABEL, PLACEMENTS, ImageRecord, ImageSetWriter
from lfd.tasks.katana.setup import (  # noqa: F401  (re-exported: the long-standing import path)
    CAPTURE_HEIGHT,
    KATANA_BLOCKS,
    UNKNOWN_BLOCK,
    WRIST_CAMERA,
    block_rest_z,
    load_katana_cell,
    park_blocks,
    park_position,
    scene_blocks,
    set_home,
    setup_for,
)
from lfd.validation import check_choice

Progress = Callable[[int, int], None]


# ---------------------------------------------------------------- lighting
@dataclass(frozen=True)
class Lighting:
    """Light parameters for one shot: every light's position [m] and diffuse colour (L, 3)."""

    pos: np.ndarray
    diffuse: np.ndarray


def nominal_lighting(model) -> Lighting:  # noqa: ANN001
    return Lighting(model.light_pos.copy(), model.light_diffuse.copy())


def jitter_lighting(nominal: Lighting, rng: np.random.Generator, *, pos_jitter_m: float = 0.3,
                    intensity_range: tuple[float, float] = (0.7, 1.3)) -> Lighting:
    """Random lighting: each light moved uniformly within +-``pos_jitter_m`` per axis, its diffuse
    intensity scaled by a factor drawn from ``intensity_range``."""
    n = nominal.pos.shape[0]
    pos = nominal.pos + rng.uniform(-pos_jitter_m, pos_jitter_m, (n, 3))
    scale = rng.uniform(*intensity_range, (n, 1))
    return Lighting(pos, np.clip(nominal.diffuse * scale, 0.0, 1.0))


def apply_lighting(model, light: Lighting) -> None:  # noqa: ANN001
    model.light_pos[:] = light.pos
    model.light_diffuse[:] = light.diffuse


# ---------------------------------------------------------------- table scenes
#: Footprint radius [m] of what is not in the block catalogue (the unknown block; an empty spot).
_OTHER_FOOTPRINT = 0.03


def _footprint(name: str) -> float:
    from lfd.sim.katana_scene import BLOCKS

    return BLOCKS[name].footprint_radius if name in BLOCKS else _OTHER_FOOTPRINT


def sample_table_scene(rng: np.random.Generator, cell, target: str, others: list[str] | tuple[str, ...], *,  # noqa: ANN001
                       view_height: float = CAPTURE_HEIGHT, gap: float = 0.02, spot_clearance: float = 0.06,
                       angle_range: tuple[float, float] = (-1.9, 1.9),
                       max_tries: int = 400) -> dict[str, tuple[float, float, float]]:
    """Random resting spots ``{name: (x, y, yaw)}`` [m, rad, world] inside the top-down reach annulus for
    ``target`` (a block, the unknown block or ``"empty"``: a free spot) and as many of ``others`` as fit,
    ``gap`` apart and off the capture cross and the tower spot; the target's view pose (tool down,
    ``view_height`` above it) and every catalogue block's top-down grasp are reachable."""
    from lfd.robots.katana import base_to_world
    from lfd.sim.katana_scene import (
        BLOCKS,
        REACH_R_MAX,
        REACH_R_MIN,
        block_reachable,
        capture_cross_position,
        top_down_reachable,
        tower_spot_position,
    )

    spots = [capture_cross_position(cell)[:2], tower_spot_position(cell)[:2]]
    placed: dict[str, tuple[float, float, float]] = {}
    for k, name in enumerate([target, *others]):
        rad = _footprint(name)
        for _ in range(max_tries):
            r = float(np.sqrt(rng.uniform(REACH_R_MIN ** 2, REACH_R_MAX ** 2)))
            a = float(rng.uniform(*angle_range))
            pos = base_to_world(cell, np.array([r * np.cos(a), r * np.sin(a), 0.0]))
            yaw = float(rng.uniform(-np.pi, np.pi))
            if any(np.linalg.norm(pos[:2] - sp) < rad + spot_clearance for sp in spots):
                continue
            if any(np.hypot(pos[0] - x, pos[1] - y) < rad + _footprint(m) + gap for m, (x, y, _) in placed.items()):
                continue
            if name in BLOCKS and not block_reachable(cell, name, pos, yaw):
                continue
            if k == 0 and not top_down_reachable(cell, np.array([pos[0], pos[1], view_height]), None, 0.0):
                continue
            placed[name] = (float(pos[0]), float(pos[1]), yaw)
            break
        else:
            if k == 0:
                raise InvalidInputError(f"no free, reachable table spot for {target} in {max_tries} tries")
    return placed


def project_point(cell, camera: str, point_world: np.ndarray, width: int, height: int) -> np.ndarray:  # noqa: ANN001
    """Pixel (u, v) of a world point (3,) [m] in ``camera`` rendered at ``width`` x ``height``."""
    from lfd.sim.transforms import invert_transform, transform_points

    p_cam = transform_points(invert_transform(cell.camera_pose(camera)), np.asarray(point_world, float)[None])
    return np.asarray(cell.camera_intrinsics(camera, width, height).project(p_cam), dtype=float).reshape(2)


#: Height [m] above the table of the point whose pixel is recorded as ``view_uv`` (about a block's middle).
VIEW_POINT_Z = 0.02


# ---------------------------------------------------------------- plan
@dataclass(frozen=True)
class Shot:
    """One planned image: ``label`` (object name or ``"empty"``), ``split``, yaw [rad], offset (2,) [m],
    and the lighting (None = nominal).

    ``place`` is ``"cross"`` (object on the capture cross, ``offset`` from its centre, camera at the
    capture pose) or ``"table"``: the object at ``position`` (x, y) [m, world] among the ``others``
    (``(name, x, y, yaw)`` each, on the table too), and the camera sent above ``view`` (x, y) [m,
    world], the object's position as the overhead localisation would report it (with its error)."""

    label: str
    split: str
    yaw: float
    offset: tuple[float, float]
    light_pos: tuple | None = None
    light_diffuse: tuple | None = None
    place: str = "cross"
    position: tuple[float, float] | None = None
    view: tuple[float, float] | None = None
    others: tuple[tuple[str, float, float, float], ...] = ()

    def as_doc(self) -> dict:
        """The shot as a dict without the fields still at their defaults (keeps old plan hashes)."""
        doc = asdict(self)
        for k, default in (("place", "cross"), ("position", None), ("view", None), ("others", ())):
            if doc[k] == default or (k == "others" and not doc[k]):
                del doc[k]
        return doc


@dataclass(frozen=True)
class CollectionPlan:
    """Every shot of a collection, in order, plus the options that produced it."""

    shots: tuple[Shot, ...]
    objects: tuple[str, ...]
    unknown_objects: tuple[str, ...]
    width: int
    height: int
    seed: int
    capture_height: float
    options: dict = field(default_factory=dict)

    def hash(self) -> str:
        """Identifies the plan (resume only into a file written by the same plan)."""
        doc = {"shots": [s.as_doc() for s in self.shots], "w": self.width, "h": self.height,
               "capture_height": self.capture_height}
        return hashlib.sha1(json.dumps(doc, sort_keys=True, default=float).encode()).hexdigest()


def plan_image_collection(
    model,  # noqa: ANN001  (MjModel: for the nominal lights)
    objects: list[str] | tuple[str, ...] = KATANA_BLOCKS,
    *,
    images_per_object: int = 10,
    test_per_object: int | None = 5,
    test_fraction: float | None = None,
    unknown_objects: list[str] | tuple[str, ...] = (UNKNOWN_BLOCK,),
    unknown_images: int = 5,
    empty_images: int = 5,
    seed: int = 0,
    max_offset_m: float = 0.005,
    jitter_train: bool = False,
    jitter_test: bool = True,
    pos_jitter_m: float = 0.3,
    intensity_range: tuple[float, float] = (0.7, 1.3),
    width: int = 640,
    height: int = 480,
    capture_height: float = CAPTURE_HEIGHT,
    table_images_per_object: int = 0,
    test_placement: str = "cross",
    view_noise_m: float = 0.002,
    distractors: bool = True,
    cell=None,  # noqa: ANN001  (Cell: for table scenes; default: built from ``model``)
) -> CollectionPlan:
    """Draw every shot from ``np.random.default_rng(seed)``.

    ``images_per_object`` training images per object on the capture cross, plus
    ``table_images_per_object`` at random table spots (see :class:`Shot`); test images per object either
    ``test_per_object`` or (``test_fraction`` given) a fraction of ``images_per_object`` moved from
    training to testing, as in the practical, taken at ``test_placement`` (``"cross"`` or ``"table"``).
    ``unknown_objects`` (``unknown_images`` each) and the empty cross or an empty table spot
    (``empty_images``) go to the test split only, for the rejection rate.

    A table shot puts the object at a random position and yaw inside the top-down reach annulus
    (:data:`lfd.sim.katana_scene.REACH_R_MIN`-``REACH_R_MAX``), with the other catalogue blocks scattered
    around it (``distractors``), and sends the camera above the object's position plus Gaussian noise of
    ``view_noise_m`` [m] per axis (the overhead localisation's error).
    """
    check_choice(test_placement, PLACEMENTS, "test placement")
    if table_images_per_object < 0:
        raise InvalidInputError(f"table_images_per_object: expected >= 0, got {table_images_per_object}")
    if images_per_object < 1:
        raise InvalidInputError(f"images_per_object: expected >= 1, got {images_per_object}")
    if not objects:
        raise InvalidInputError("objects: give at least one object")
    if test_fraction is not None:
        if not 0.0 <= test_fraction < 1.0:
            raise InvalidInputError(f"test_fraction: expected in [0, 1), got {test_fraction}")
        n_test = int(round(test_fraction * images_per_object))
        n_train = images_per_object - n_test
    else:
        n_train, n_test = images_per_object, int(test_per_object or 0)
    rng = np.random.default_rng(seed)
    nominal = nominal_lighting(model)

    scene_cell = None
    if table_images_per_object > 0 or test_placement == "table":
        from lfd.sim.cell import Cell

        scene_cell = cell if cell is not None else Cell(model, None, "katana")

    def shot(label: str, split: str, jitter: bool, place: str = "cross") -> Shot:
        extra: dict = {}
        if place == "table":
            others = [b for b in KATANA_BLOCKS if b != label] if distractors else []
            scene = sample_table_scene(rng, scene_cell, label, others, view_height=capture_height)
            (x, y, yaw), rest = scene[label], scene
            view = (x + float(rng.normal(0.0, view_noise_m)), y + float(rng.normal(0.0, view_noise_m)))
            off = (0.0, 0.0)
            extra = {"place": "table", "position": (x, y), "view": view,
                     "others": tuple((n, *p) for n, p in rest.items() if n != label)}
            if label == EMPTY_LABEL:
                yaw = 0.0
        elif label == EMPTY_LABEL:
            yaw, off = 0.0, (0.0, 0.0)
        else:
            yaw = float(rng.uniform(-np.pi, np.pi))
            r = max_offset_m * np.sqrt(rng.uniform())
            a = rng.uniform(0, 2 * np.pi)
            off = (float(r * np.cos(a)), float(r * np.sin(a)))
        if jitter:
            li = jitter_lighting(nominal, rng, pos_jitter_m=pos_jitter_m, intensity_range=intensity_range)
            return Shot(label, split, yaw, off, tuple(li.pos.ravel().tolist()), tuple(li.diffuse.ravel().tolist()),
                        **extra)
        return Shot(label, split, yaw, off, **extra)

    shots = []
    for obj in objects:
        shots += [shot(obj, "train", jitter_train) for _ in range(n_train)]
        shots += [shot(obj, "train", jitter_train, "table") for _ in range(table_images_per_object)]
        shots += [shot(obj, "test", jitter_test, test_placement) for _ in range(n_test)]
    for obj in unknown_objects:
        shots += [shot(obj, "test", jitter_test, test_placement) for _ in range(unknown_images)]
    shots += [shot(EMPTY_LABEL, "test", jitter_test, test_placement) for _ in range(empty_images)]
    opts = {"images_per_object": images_per_object, "n_train": n_train, "n_test": n_test,
            "unknown_images": unknown_images, "empty_images": empty_images, "max_offset_m": max_offset_m,
            "jitter_train": jitter_train, "jitter_test": jitter_test, "pos_jitter_m": pos_jitter_m,
            "intensity_range": list(intensity_range), "table_images_per_object": table_images_per_object,
            "test_placement": test_placement, "view_noise_m": view_noise_m, "distractors": distractors}
    return CollectionPlan(tuple(shots), tuple(objects), tuple(unknown_objects), int(width), int(height),
                          int(seed), float(capture_height), opts)


# ---------------------------------------------------------------- execute
@dataclass(frozen=True)
class CollectionResult:
    """Outcome of :func:`collect_images`."""

    path: Path
    n_images: int
    n_new: int
    resumed: bool
    capture_q: np.ndarray
    camera_pose: np.ndarray
    counts: dict[str, dict[str, int]]


def move_to_capture_pose(cell, arm, ik, height: float = CAPTURE_HEIGHT):  # noqa: ANN001
    """Send the arm (through joint space, collision-checked) to the tool pose straight down
    ``height`` [m] above the capture cross, gripper open; returns the joint vector."""
    from lfd.control.motion import actuate_gripper, move_to_joints
    from lfd.robots.katana import solve_top_down
    from lfd.sim.katana_scene import capture_cross_position

    target = capture_cross_position(cell) + np.array([0.0, 0.0, height])
    res = solve_top_down(ik, target, 0.0, cell=cell, q0=arm.q)
    res.raise_if_failed()
    motion = move_to_joints(arm, res.q, speed_scale=0.5)
    if not motion.success:
        raise MotionError(f"could not reach the image-capture pose: {motion.reason}")
    actuate_gripper(arm, arm.spec.gripper_open, 0.5)
    return res.q


def collect_images(
    plan: CollectionPlan,
    output: str | Path,
    *,
    cell=None,  # noqa: ANN001
    resume: bool = True,
    progress: Progress | None = None,
) -> CollectionResult:
    """Execute ``plan`` in the Katana cell and write the HDF5 image set ``output``."""
    from lfd.sim.katana_scene import capture_cross_position

    needs_unknown = any(s.label == UNKNOWN_BLOCK for s in plan.shots)
    cell = cell or load_katana_cell(with_unknown_block=needs_unknown)
    setup = setup_for(cell)
    blocks = list(setup.blocks)
    missing = sorted({s.label for s in plan.shots} - set(blocks) - {EMPTY_LABEL})
    if missing:
        raise SceneError(f"objects {missing} are not in the cell. Available objects: {blocks}")
    from lfd.control.motion import move_to_joints
    from lfd.sim.katana_scene import radial_yaw
    from lfd.tasks.katana.recognition import move_to_view

    arm, ik = setup.arm, setup.ik
    q = move_to_capture_pose(cell, arm, ik, plan.capture_height)
    at_capture = True
    cross = capture_cross_position(cell)
    nominal = nominal_lighting(cell.model)
    cam_pose = cell.camera_pose(WRIST_CAMERA)
    attrs = {"camera": WRIST_CAMERA, "seed": plan.seed, "object_names": list(plan.objects),
             "unknown_objects": list(plan.unknown_objects), "capture_height": plan.capture_height,
             "capture_q": q.tolist(), "options": plan.options,
             "notes": "lfd collect images: Katana wrist camera over the capture cross"}
    w, h = plan.width, plan.height
    counts: dict[str, dict[str, int]] = {}
    with ImageSetWriter(output, width=w, height=h, n_lights=cell.model.nlight, plan_hash=plan.hash(),
                        n_planned=len(plan.shots), attrs=attrs, resume=resume) as writer:
        start = writer.count
        if not writer.has_background:
            apply_lighting(cell.model, nominal)
            writer.set_background(cell.render_rgb(WRIST_CAMERA, w, h), cam_pose)
        try:
            for i, s in enumerate(plan.shots):
                counts.setdefault(s.split, {}).setdefault(s.label, 0)
                counts[s.split][s.label] += 1
                # a resumed collection replays the arm's motions and the placements of the shots already
                # taken (without rendering them), so its next shots start from the state an uninterrupted
                # run has there: the image set is the same whether or not it was interrupted
                replay = i < start
                light = nominal if s.light_pos is None else Lighting(
                    np.array(s.light_pos).reshape(-1, 3), np.array(s.light_diffuse).reshape(-1, 3))
                apply_lighting(cell.model, light)
                obj_pos = np.full(3, np.nan)
                if s.place == "table":
                    view = np.array([s.view[0], s.view[1], plan.capture_height])  # type: ignore[index]
                    reason = move_to_view(cell, arm, ik, view, radial_yaw(cell, view))
                    if reason:
                        raise MotionError(f"image {i}: {reason}")
                    at_capture = False
                    for name, x, y, yaw in s.others:
                        cell.set_object_pose(name, np.array([x, y, block_rest_z(cell, name)]), yaw)
                    if s.label != EMPTY_LABEL:
                        obj_pos = np.array([s.position[0], s.position[1], block_rest_z(cell, s.label)])  # type: ignore[index]
                    view_point = np.array([view[0], view[1], VIEW_POINT_Z])
                else:
                    if not at_capture:
                        back = move_to_joints(arm, q, speed_scale=0.8)
                        if not back.success:
                            raise MotionError(f"image {i}: could not return to the capture pose: {back.reason}")
                        at_capture = True
                    if s.label != EMPTY_LABEL:
                        obj_pos = np.array([cross[0] + s.offset[0], cross[1] + s.offset[1],
                                            block_rest_z(cell, s.label)])
                    view_point = np.array([cross[0], cross[1], VIEW_POINT_Z])
                if s.label != EMPTY_LABEL:
                    cell.set_object_pose(s.label, obj_pos, s.yaw)
                img = None if replay else cell.render_rgb(WRIST_CAMERA, w, h)
                uv = project_point(cell, WRIST_CAMERA, view_point, w, h)
                on_table = [n for n, *_ in s.others] + ([s.label] if s.label != EMPTY_LABEL else [])
                park_blocks(cell, on_table)
                if img is None:
                    continue
                writer.append(ImageRecord(img, s.label, s.split, s.yaw, np.array(s.offset), obj_pos,
                                          light.pos, light.diffuse, cell.camera_pose(WRIST_CAMERA), uv, s.place))
                if progress is not None:
                    progress(i + 1, len(plan.shots))
        finally:
            apply_lighting(cell.model, nominal)
        if writer.count >= len(plan.shots):
            writer.mark_complete()
        n = writer.count
        resumed = writer.resumed and start > 0
    return CollectionResult(Path(output), n, n - start, resumed, q, cam_pose, counts)


__all__ = [
    "CAPTURE_HEIGHT",
    "KATANA_BLOCKS",
    "UNKNOWN_BLOCK",
    "WRIST_CAMERA",
    "CollectionPlan",
    "CollectionResult",
    "Lighting",
    "Shot",
    "apply_lighting",
    "collect_images",
    "jitter_lighting",
    "load_katana_cell",
    "move_to_capture_pose",
    "nominal_lighting",
    "park_blocks",
    "plan_image_collection",
]
