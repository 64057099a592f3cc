"""An overhead view of the UR-10 push cell with the goal drawn in (the Gymnasium env's ``rgb_array``)."""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np
import numpy.typing as npt

#: the free camera above the table: look-at [m, world], distance [m], azimuth and elevation [deg]
OVERHEAD_CAMERA = ((0.0, 0.0, 0.0), 3.2, 90.0, -89.0)


class OverheadView:
    """Renders ``cell`` from above through the ceiling (H, W, 3) uint8; one renderer, kept between frames."""

    def __init__(self, cell: Any, width: int, height: int) -> None:
        self.cell = cell
        self.renderer = mujoco.Renderer(cell.model, height=height, width=width)

    def render(self, goal_xy: npt.ArrayLike, radius: float) -> np.ndarray:
        """The current scene, with the goal (x, y) [m, world] as a green disc of ``radius`` [m]."""
        goal = np.asarray(goal_xy, dtype=float).reshape(2)
        cam = mujoco.MjvCamera()
        cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        lookat, distance, azimuth, elevation = OVERHEAD_CAMERA
        cam.lookat[:] = lookat
        cam.distance, cam.azimuth, cam.elevation = distance, azimuth, elevation
        r = self.renderer
        r.update_scene(self.cell.data, camera=cam)
        scn = r.scene
        ceiling = mujoco.mj_name2id(self.cell.model, mujoco.mjtObj.mjOBJ_GEOM, "ceiling")
        for i in range(scn.ngeom):  # look through the ceiling
            g = scn.geoms[i]
            if g.objtype == mujoco.mjtObj.mjOBJ_GEOM and g.objid == ceiling:
                g.rgba[3] = 0.0
        if scn.ngeom < scn.maxgeom:
            mujoco.mjv_initGeom(scn.geoms[scn.ngeom], mujoco.mjtGeom.mjGEOM_CYLINDER,
                                np.array([radius, radius, 0.002]), np.array([goal[0], goal[1], 0.002]),
                                np.eye(3).ravel(), np.array([0.1, 0.9, 0.2, 0.6], dtype=np.float32))
            scn.ngeom += 1
        return np.asarray(r.render(), dtype=np.uint8).copy()

    def close(self) -> None:
        self.renderer.close()


__all__ = ["OVERHEAD_CAMERA", "OverheadView"]
