"""Every public name of lfd.learn resolves, and lfd.learn does not import MuJoCo."""

import subprocess
import sys

import lfd.learn


def test_all_names_resolve():
    for name in lfd.learn.__all__:
        assert getattr(lfd.learn, name) is not None


def test_no_mujoco_import():
    code = "import sys, lfd.learn, lfd.io.demos; print('mujoco' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
