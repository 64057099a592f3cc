"""A simulated cell: a MuJoCo model and its state, with named objects and cameras.

All positions are in the world frame [m], orientations as (w, x, y, z) quaternions or 3 x 3
matrices, angles in radians. The cell does not know about arms: see :mod:`lfd.robots`.
"""

from __future__ import annotations

import copy
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import numpy.typing as npt

import lfd._gl  # noqa: F401  (MUJOCO_GL default is set by the package import)
from lfd.errors import GroundTruthAccessError, SceneError
from lfd.paths import assets_dir
from lfd.sim.camera import MUJOCO_TO_OPENCV, CameraIntrinsics
from lfd.sim.transforms import make_transform, quat_to_yaw, yaw_to_quat
from lfd.validation import check_array

#: The scenes lfd ships, by short name (files in ``assets/mjcf``).
CELL_FILES = {"katana": "katana_tabletop.xml", "ur10": "ur10_push_cell.xml"}


@dataclass(frozen=True)
class BodyPose:
    """Pose of a body in the world frame: position (3,) [m] and quaternion (w, x, y, z)."""

    position: np.ndarray
    quat: np.ndarray

    @property
    def yaw(self) -> float:
        """Heading about the world z axis [rad]."""
        return quat_to_yaw(self.quat)


def _name_error(kind: str, name: str, available: list[str]) -> SceneError:
    return SceneError(f"{kind} '{name}' does not exist. Available {kind} names: {available}")


#: Signs of a box's eight corners about its centre, in units of its half sizes.
_BOX_SIGNS = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)

class Cell:
    """A loaded MuJoCo scene. Build with :meth:`load` (shipped cells) or :meth:`from_file`."""

    def __init__(self, model: mujoco.MjModel, path: Path | None = None, name: str = "cell",
                 xml: str | None = None) -> None:
        self.model = model
        self.xml = xml
        self.data = mujoco.MjData(model)
        self.path = path
        self.name = name
        self._renderers: dict[tuple[int, int], mujoco.Renderer] = {}
        self._fence_depth = 0
        self._scoring_depth = 0
        self.reset()

    # ---------------------------------------------------------------- construction
    @classmethod
    def from_file(cls, path: str | Path, name: str | None = None) -> Cell:
        """Load an MJCF file; raises :class:`SceneError` if it is missing or does not compile."""
        path = Path(path)
        if not path.is_file():
            raise SceneError(f"scene file not found: {path}")
        try:
            model = mujoco.MjModel.from_xml_path(str(path))
        except ValueError as exc:
            raise SceneError(f"scene {path} does not compile: {exc}") from exc
        return cls(model, path, name or path.stem)

    @classmethod
    def from_xml_string(cls, xml: str, name: str = "inline") -> Cell:
        """Compile an MJCF string (tests use tiny inline scenes)."""
        try:
            model = mujoco.MjModel.from_xml_string(xml)
        except ValueError as exc:
            raise SceneError(f"scene '{name}' does not compile: {exc}") from exc
        return cls(model, None, name, xml=xml)

    @classmethod
    def load(cls, name: str) -> Cell:
        """Load a shipped cell by short name (``katana`` or ``ur10``)."""
        if name not in CELL_FILES:
            raise SceneError(f"unknown cell '{name}'. Available cells: {sorted(CELL_FILES)}")
        return cls.from_file(assets_dir() / CELL_FILES[name], name)

    def spec(self) -> mujoco.MjSpec:
        """A fresh, editable :class:`mujoco.MjSpec` of this scene (e.g. to derive an IK model)."""
        if self.path is not None:
            return mujoco.MjSpec.from_file(str(self.path))
        if self.xml is not None:
            return mujoco.MjSpec.from_string(self.xml)
        raise SceneError(f"cell '{self.name}' was built from a bare model; no MJCF source to re-read")

    # ---------------------------------------------------------------- names
    def _names(self, objtype: mujoco.mjtObj, count: int) -> list[str]:
        return [mujoco.mj_id2name(self.model, objtype, i) or "" for i in range(count)]

    def _id(self, objtype: mujoco.mjtObj, name: str, kind: str, count: int) -> int:
        idx = mujoco.mj_name2id(self.model, objtype, name)
        if idx < 0:
            raise _name_error(kind, name, [n for n in self._names(objtype, count) if n])
        return int(idx)

    def body_id(self, name: str) -> int:
        return self._id(mujoco.mjtObj.mjOBJ_BODY, name, "body", self.model.nbody)

    def site_id(self, name: str) -> int:
        return self._id(mujoco.mjtObj.mjOBJ_SITE, name, "site", self.model.nsite)

    def geom_id(self, name: str) -> int:
        return self._id(mujoco.mjtObj.mjOBJ_GEOM, name, "geom", self.model.ngeom)

    def joint_id(self, name: str) -> int:
        return self._id(mujoco.mjtObj.mjOBJ_JOINT, name, "joint", self.model.njnt)

    def actuator_id(self, name: str) -> int:
        return self._id(mujoco.mjtObj.mjOBJ_ACTUATOR, name, "actuator", self.model.nu)

    def camera_id(self, name: str) -> int:
        return self._id(mujoco.mjtObj.mjOBJ_CAMERA, name, "camera", self.model.ncam)

    @property
    def camera_names(self) -> list[str]:
        """Names of the cameras defined in the scene."""
        return self._names(mujoco.mjtObj.mjOBJ_CAMERA, self.model.ncam)

    @property
    def object_names(self) -> list[str]:
        """Bodies attached to the world by a free joint: the movable objects."""
        names = []
        for j in range(self.model.njnt):
            if self.model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE:
                names.append(mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_BODY, self.model.jnt_bodyid[j]))
        return names

    # ---------------------------------------------------------------- state
    @property
    def time(self) -> float:
        """Simulated time [s]."""
        return float(self.data.time)

    @property
    def timestep(self) -> float:
        """Physics timestep [s]."""
        return float(self.model.opt.timestep)

    def reset(self, keyframe: str | None = "home") -> None:
        """Reset the state; to ``keyframe`` if the scene defines it (ctrl too), else to ``qpos0``."""
        mujoco.mj_resetData(self.model, self.data)
        if keyframe is not None:
            key = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_KEY, keyframe)
            if key >= 0:
                mujoco.mj_resetDataKeyframe(self.model, self.data, key)
        mujoco.mj_forward(self.model, self.data)

    def step(self, n: int = 1) -> None:
        """Advance the physics by ``n`` timesteps."""
        mujoco.mj_step(self.model, self.data, nstep=int(n))

    def copy_state(self, into: mujoco.MjData | None = None) -> mujoco.MjData:
        """A copy of the live state (everything, derived quantities included), into ``into`` (an
        earlier copy, whose memory is reused) when given: e.g. to render this instant later."""
        if into is None:
            return copy.copy(self.data)
        mujoco.mj_copyData(into, self.model, self.data)
        return into

    def forward(self) -> None:
        """Recompute derived quantities (poses, contacts) without advancing time."""
        mujoco.mj_forward(self.model, self.data)

    def _free_joint_adr(self, name: str) -> tuple[int, int]:
        body = self.body_id(name)
        jnt = self.model.body_jntadr[body]
        if jnt < 0 or self.model.jnt_type[jnt] != mujoco.mjtJoint.mjJNT_FREE:
            raise SceneError(f"body '{name}' is not a free object. Free objects: {self.object_names}")
        return int(self.model.jnt_qposadr[jnt]), int(self.model.jnt_dofadr[jnt])

    def body_pose(self, name: str) -> BodyPose:
        """Current world pose of a body (after the last step/forward).

        Raises :class:`GroundTruthAccessError` for a free object while :meth:`ground_truth_fence` is up,
        unless the read is wrapped in :meth:`scoring`."""
        b = self.body_id(name)
        if self._fence_depth and not self._scoring_depth and self.model.body_jntadr[b] >= 0 \
                and self.model.jnt_type[self.model.body_jntadr[b]] == mujoco.mjtJoint.mjJNT_FREE:
            raise GroundTruthAccessError(
                f"the true pose of '{name}' was read for a decision while the ground-truth fence is up; "
                "decisions must use the robot's sensing (wrap scoring reads in `with cell.scoring():`)")
        return BodyPose(self.data.xpos[b].copy(), self.data.xquat[b].copy())

    @contextmanager
    def ground_truth_fence(self) -> Iterator[Cell]:
        """While active, reading a free object's true pose (:meth:`body_pose`) raises, except inside
        :meth:`scoring`. Pipelines put their decision loop under it; tests check that it holds."""
        self._fence_depth += 1
        try:
            yield self
        finally:
            self._fence_depth -= 1

    @contextmanager
    def scoring(self) -> Iterator[Cell]:
        """Allow true-pose reads inside a :meth:`ground_truth_fence`: for evaluation and logging only."""
        self._scoring_depth += 1
        try:
            yield self
        finally:
            self._scoring_depth -= 1

    @property
    def fenced(self) -> bool:
        """True while a :meth:`ground_truth_fence` is up and no :meth:`scoring` block is open."""
        return bool(self._fence_depth) and not self._scoring_depth

    def set_object_pose(self, name: str, position: npt.ArrayLike, yaw: float = 0.0,
                        quat: npt.ArrayLike | None = None) -> None:
        """Teleport a free object to ``position`` [m, world] with heading ``yaw`` [rad] (or ``quat``),
        at rest. For setting up a scene only; never used to move a grasped object."""
        pos = check_array(position, "position", (3,))
        q = yaw_to_quat(float(yaw)) if quat is None else check_array(quat, "quat", (4,))
        qadr, vadr = self._free_joint_adr(name)
        self.data.qpos[qadr:qadr + 3] = pos
        self.data.qpos[qadr + 3:qadr + 7] = q / np.linalg.norm(q)
        self.data.qvel[vadr:vadr + 6] = 0.0
        mujoco.mj_forward(self.model, self.data)

    def site_pose(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """World position (3,) and rotation matrix (3, 3) of a site."""
        s = self.site_id(name)
        return self.data.site_xpos[s].copy(), self.data.site_xmat[s].reshape(3, 3).copy()

    def sensor(self, name: str) -> np.ndarray:
        """Current reading of a named sensor."""
        s = self._id(mujoco.mjtObj.mjOBJ_SENSOR, name, "sensor", self.model.nsensor)
        adr, dim = self.model.sensor_adr[s], self.model.sensor_dim[s]
        return self.data.sensordata[adr:adr + dim].copy()

    # ---------------------------------------------------------------- contacts
    def geom_box_corners(self, g: int) -> np.ndarray:
        """World corners (8, 3) [m] of geom ``g``'s bounding box, from the poses of the last kinematics pass."""
        c, h = self.model.geom_aabb[g, :3], self.model.geom_aabb[g, 3:]
        return (c + h * _BOX_SIGNS) @ self.data.geom_xmat[g].reshape(3, 3).T + self.data.geom_xpos[g]

    def geoms_above(self, geoms: set[int], z: float) -> list[int]:
        """The geoms of ``geoms`` (sorted ids) whose bounding box reaches above world height ``z`` [m] at the
        current state: of an arm's fixed obstacles, those standing on a table top at ``z`` (a pedestal), not the
        table itself."""
        mujoco.mj_kinematics(self.model, self.data)
        return [g for g in sorted(geoms) if float(self.geom_box_corners(g)[:, 2].max()) > z + 1e-3]

    def body_geoms(self, body_names: list[str] | tuple[str, ...], subtree: bool = True) -> set[int]:
        """Ids of the geoms belonging to the given bodies (and their descendants if ``subtree``)."""
        roots = {self.body_id(n) for n in body_names}
        ids = set()
        for g in range(self.model.ngeom):
            b = int(self.model.geom_bodyid[g])
            if b in roots:
                ids.add(g)
                continue
            if subtree:
                while b > 0:
                    b = int(self.model.body_parentid[b])
                    if b in roots:
                        ids.add(g)
                        break
        return ids

    def contacts_between(self, geoms_a: set[int], geoms_b: set[int]) -> list[tuple[int, int, float]]:
        """Active contacts (geom_a, geom_b, penetration depth [m] >= 0) between two geom sets."""
        found = []
        for i in range(self.data.ncon):
            c = self.data.contact[i]
            g1, g2 = int(c.geom1), int(c.geom2)
            if c.dist > 0:
                continue
            if (g1 in geoms_a and g2 in geoms_b) or (g2 in geoms_a and g1 in geoms_b):
                found.append((g1, g2, float(-c.dist)))
        return found

    # ---------------------------------------------------------------- cameras
    def camera_intrinsics(self, camera: str, width: int, height: int) -> CameraIntrinsics:
        """Pinhole intrinsics of ``camera`` rendered at ``width`` x ``height``."""
        return CameraIntrinsics.from_fovy(float(self.model.cam_fovy[self.camera_id(camera)]), width, height)

    def camera_pose(self, camera: str) -> np.ndarray:
        """``cam2world`` (4, 4) of ``camera`` in the OpenCV convention (x right, y down, z forward)."""
        c = self.camera_id(camera)
        rot = self.data.cam_xmat[c].reshape(3, 3) @ MUJOCO_TO_OPENCV
        return make_transform(rot, self.data.cam_xpos[c])

    def _renderer(self, width: int, height: int) -> mujoco.Renderer:
        key = (int(width), int(height))
        if key not in self._renderers:
            if width > self.model.vis.global_.offwidth or height > self.model.vis.global_.offheight:
                raise SceneError(
                    f"render size {width}x{height} exceeds the scene's offscreen buffer "
                    f"{self.model.vis.global_.offwidth}x{self.model.vis.global_.offheight}")
            self._renderers[key] = mujoco.Renderer(self.model, height=key[1], width=key[0])
        return self._renderers[key]

    def render_rgb(self, camera: str, width: int = 640, height: int = 480) -> np.ndarray:
        """RGB image (H, W, 3) uint8 from a named camera."""
        self.camera_id(camera)
        r = self._renderer(width, height)
        r.disable_depth_rendering()
        r.update_scene(self.data, camera=camera)
        return r.render().copy()

    def render_depth(self, camera: str, width: int = 640, height: int = 480) -> np.ndarray:
        """Depth image (H, W) float32 [m along the optical axis] from a named camera."""
        self.camera_id(camera)
        r = self._renderer(width, height)
        r.enable_depth_rendering()
        r.update_scene(self.data, camera=camera)
        depth = r.render().astype(np.float32).copy()
        r.disable_depth_rendering()
        return depth

    def close(self) -> None:
        """Free the renderers (OpenGL contexts)."""
        for r in self._renderers.values():
            r.close()
        self._renderers.clear()

    def __enter__(self) -> Cell:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


__all__ = [
    "CELL_FILES",
    "BodyPose",
    "Cell",
]
