"""--viewer: refused with the reason when no window can open; under Xvfb the live viewer opens, follows a motion and
closes (skipped where Xvfb is not installed)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time

import pytest
from typer.testing import CliRunner

from lfd.cli import app

COMMANDS = (["build-tower", "--viewer"], ["push-to", "--goal", "0.3", "0.2", "--object", "brick", "--surface", "wood",
            "--viewer"], ["run-ds", "--task", "pick", "--target", "0.22", "0.05", "-0.095", "--viewer"])


@pytest.mark.parametrize("argv", COMMANDS, ids=lambda a: a[0])
def test_viewer_without_a_display_is_refused_before_any_work(argv, monkeypatch, tmp_path):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setenv("LFD_DATA", str(tmp_path / "data"))
    res = CliRunner().invoke(app, argv)
    assert res.exit_code == 2 and "needs a display" in res.output and "DISPLAY is not set" in res.output
    assert not (tmp_path / "data").exists()  # nothing was made


def test_an_offscreen_backend_is_named_as_the_reason(monkeypatch):
    from lfd.sim.viewer import viewer_unavailable

    monkeypatch.setenv("DISPLAY", ":0")
    monkeypatch.setenv("MUJOCO_GL", "egl")
    assert "MUJOCO_GL=egl" in viewer_unavailable()
    monkeypatch.setenv("MUJOCO_GL", "glfw")
    assert viewer_unavailable() is None


CHILD = """
import numpy as np
from lfd.control.motion import move_to_joints
from lfd.robots.arm import Arm
from lfd.robots.katana import KATANA
from lfd.sim.cell import Cell
from lfd.sim.viewer import LiveViewer
cell = Cell.load("katana")
arm = Arm(cell, KATANA)
arm.teleport(np.asarray(KATANA.home))
live = LiveViewer(cell, speed=20.0)
q = np.asarray(KATANA.home) + np.array([0.3, 0.0, 0.0, 0.0, 0.0])
res = move_to_joints(arm, q, speed_scale=1.0, observer=live)
assert live.running, "the viewer window closed"
live.close()
print("viewer ok", res.success)
"""


@pytest.mark.skipif(shutil.which("Xvfb") is None, reason="Xvfb not installed (apt-get install xvfb)")
def test_the_live_viewer_follows_a_motion_under_xvfb():
    display = f":{90 + os.getpid() % 500}"
    xvfb = subprocess.Popen(["Xvfb", display, "-screen", "0", "800x600x24", "+extension", "GLX", "-noreset"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        time.sleep(1.0)
        env = {**os.environ, "DISPLAY": display, "MUJOCO_GL": "glfw"}
        res = subprocess.run([sys.executable, "-c", CHILD], env=env, capture_output=True, text=True, timeout=120,
                             check=False)
        assert res.returncode == 0 and "viewer ok True" in res.stdout, res.stdout + res.stderr
    finally:
        xvfb.terminate()
        xvfb.wait(timeout=10)
