"""Recognise a block on the table with the wrist camera (the practical's ObjIden, section 4.2.2).

Given a table position found by the overhead localisation, :func:`recognize_at` moves the wrist camera
straight above it (tool pointing down, ``height`` above the table, gripper open: the practical's
MoveStraight to a height above the object), grabs a ``katana_wrist`` image at the size the PCA model
was trained on and classifies it with :class:`lfd.perception.recognition.Recognition`. Nothing here
reads a body pose: the motion uses the IK and the joint sensors, the decision the image only, so it
runs inside :meth:`lfd.sim.cell.Cell.ground_truth_fence`.

The move is a collision-checked joint-space move to the top-down IK solution of the view pose
(:func:`lfd.robots.katana.solve_top_down`, :func:`lfd.control.motion.move_to_joints`). When the tool
is below the view height it first rises vertically (:func:`lfd.control.motion.move_straight`), so
it never sweeps low over the table. The tool yaw at the view is the bearing of the point seen from
the base (:func:`lfd.sim.katana_scene.radial_yaw`): the arm then always enters the image from the
same side, as on the capture cross (bearing 0).

Frames: world [m], yaw [rad] about the vertical.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from lfd.control.motion import Observer
from lfd.perception.recognition import UNKNOWN_NAME, Recognition
from lfd.sim.katana_scene import CAPTURE_HEIGHT
from lfd.tasks.katana.setup import WRIST_CAMERA
from lfd.validation import check_array

#: Default tool height above the table for a recognition view [m] (the capture height of the images).
VIEW_HEIGHT = CAPTURE_HEIGHT


@dataclass(frozen=True)
class BlockView:
    """One recognition view.

    Attributes:
        label: recognised block name, or ``"unknown"`` (rejected, nothing segmented, or no view).
        distance: PCA distance to the nearest class centre (nan without a view).
        image: the wrist RGB image (H, W, 3) uint8, None when the view could not be reached.
        tool_position: commanded tool position (3,) [m, world] of the view.
        tool_yaw: tool yaw [rad, world] of the view.
        reason: empty when an image was taken and classified, else why the view failed.
        residual: reconstruction residual of the PCA input (nan without a view).
        camera_pose: ``cam2world`` (4, 4) of the wrist camera when the image was taken (None without).
    """

    label: str
    distance: float
    image: np.ndarray | None
    tool_position: np.ndarray
    tool_yaw: float
    reason: str = ""
    residual: float = float("nan")
    camera_pose: np.ndarray | None = None

    @property
    def ok(self) -> bool:
        """An image was taken and classified (the label may still be ``"unknown"``)."""
        return not self.reason

    @property
    def known(self) -> bool:
        """The view gave a trained block's name."""
        return self.ok and self.label != UNKNOWN_NAME


def load_recognition(folder: str | Path) -> Recognition:
    """The PCA model written by ``lfd train-pca`` (``pca_model.h5`` + ``preprocessing.h5`` in ``folder``);
    :class:`~lfd.errors.DataFileError` if missing or corrupt."""
    return Recognition.load(folder)


def view_pose(cell, xy_world: npt.ArrayLike, height: float | None = None) -> tuple[np.ndarray, float]:  # noqa: ANN001
    """Tool position (3,) [m, world] and yaw [rad] of the recognition view above ``xy_world``."""
    from lfd.sim.katana_scene import radial_yaw

    xy = check_array(xy_world, "xy_world")
    if xy.shape not in ((2,), (3,)):
        raise ValueError(f"xy_world: expected (2,) or (3,), got {xy.shape}")
    h = VIEW_HEIGHT if height is None else float(height)
    pos = np.array([xy[0], xy[1], h])
    return pos, radial_yaw(cell, pos)


def move_to_view(cell, arm, ik, position: np.ndarray, yaw: float, *,  # noqa: ANN001
                 observer: Observer | None = None, speed_scale: float = 0.8,
                 clear_height: float | None = None) -> str:
    """Bring the tool top-down to ``position`` / ``yaw`` with the gripper open; '' or the failure reason.

    The tool first rises vertically to the view height if it is below it. With ``clear_height`` [m,
    world] it rises to that height instead, makes the joint move there (above the view point) and then
    goes straight down to the view: for leaving a tower taller than the view height.
    """
    from lfd.control.motion import move_straight, move_to_joints
    from lfd.robots.katana import solve_top_down

    p_now = arm.tool_pose()[0]
    via_z = position[2] if clear_height is None else max(float(clear_height), position[2])
    if p_now[2] < via_z - 0.01:  # rise vertically first: never sweep low over blocks or the tower
        up = move_straight(arm, ik, np.array([p_now[0], p_now[1], via_z]), speed=0.1, observer=observer,
                           settle_time=0.1)
        if not up.success:
            return f"reach/IK: could not rise to {via_z:.3f} m before the view: {up.reason}"
    via = np.array([position[0], position[1], via_z])
    res = solve_top_down(ik, via, yaw, cell=cell, q0=arm.q)
    if not res.success:
        return f"reach/IK: no top-down view pose above ({position[0]:.3f}, {position[1]:.3f}): {res.reason}"
    if arm.gripper_id is not None:
        arm.set_gripper(arm.spec.gripper_open)
    motion = move_to_joints(arm, res.q, speed_scale=speed_scale, observer=observer)
    if not motion.success:
        return f"motion: could not reach the view pose: {motion.reason}"
    if via_z > position[2] + 1e-4:
        down = move_straight(arm, ik, position, speed=0.1, observer=observer, settle_time=0.2)
        if not down.success:
            return f"reach/IK: could not descend to the view height: {down.reason}"
    return ""


def recognize_at(
    cell,  # noqa: ANN001  (Cell)
    arm,  # noqa: ANN001  (Arm)
    ik,  # noqa: ANN001  (IKSolver)
    recognition: Recognition,
    xy_world: npt.ArrayLike,
    *,
    height: float | None = None,
    observer: Observer | None = None,
    camera: str = WRIST_CAMERA,
    clear_height: float | None = None,
) -> BlockView:
    """Move the wrist camera above ``xy_world`` [m, world] (table point of a detection), grab an image
    and classify it.

    Args:
        cell, arm, ik: the Katana set-up (:class:`lfd.tasks.katana.setup.KatanaSetup` fields).
        recognition: the PCA model (:func:`load_recognition`).
        xy_world: detected block position (2,) or (3,) [m, world]; z is ignored.
        height: tool height above the table for the view [m] (default :data:`VIEW_HEIGHT`, the height
            the training images were taken at).
        observer: called after every control step of the motion (video, logging).
        camera: the camera to grab from (the wrist camera the model was trained on).
        clear_height: optional travel height [m, world]: rise to it, move above the point, then go
            straight down to the view (see :func:`move_to_view`); default: move at the view height.

    Returns:
        A :class:`BlockView`; ``reason`` says why when the view could not be reached (no image then).
    """
    pos, yaw = view_pose(cell, xy_world, height)
    reason = move_to_view(cell, arm, ik, pos, yaw, observer=observer, clear_height=clear_height)
    if reason:
        return BlockView(UNKNOWN_NAME, float("nan"), None, pos, yaw, reason)
    bg = recognition.background
    h_px, w_px = (480, 640) if bg is None else bg.shape[:2]
    from lfd.tasks.katana.images import VIEW_POINT_Z, project_point

    image = cell.render_rgb(camera, w_px, h_px)
    uv = project_point(cell, camera, np.array([pos[0], pos[1], VIEW_POINT_Z]), w_px, h_px)
    pred = recognition.predict(image[None], target_uv=uv)
    return BlockView(pred.names[0], float(pred.distances[0]), image, pos, yaw, "",
                     float(pred.residuals[0]), arm.camera_pose(camera))


__all__ = ["VIEW_HEIGHT", "BlockView", "load_recognition", "move_to_view", "recognize_at", "view_pose"]
