"""Default the MuJoCo OpenGL backend before MuJoCo is imported.

On a headless machine (no ``DISPLAY``) MuJoCo renders through EGL (Mesa). A value the user has
already set is left alone.
"""

from __future__ import annotations

import os


def default_mujoco_gl() -> str | None:
    """Set ``MUJOCO_GL=egl`` when unset and no display is configured; return the value in force."""
    if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
        os.environ["MUJOCO_GL"] = "egl"
    return os.environ.get("MUJOCO_GL")
