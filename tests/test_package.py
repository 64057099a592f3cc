"""Package hygiene: every name in __all__ resolves; the CLI lists its stages; bad input exits 2."""

import importlib
import pkgutil

from typer.testing import CliRunner

import lfd
from lfd.cli import app


def test_every_exported_name_resolves():
    for info in pkgutil.walk_packages(lfd.__path__, "lfd."):
        module = importlib.import_module(info.name)
        for name in getattr(module, "__all__", []):
            assert hasattr(module, name), f"{info.name}.__all__ lists missing name {name}"


def test_mujoco_gl_defaults_to_egl_without_display(monkeypatch):
    from lfd._gl import default_mujoco_gl

    monkeypatch.delenv("MUJOCO_GL", raising=False)
    monkeypatch.delenv("DISPLAY", raising=False)
    assert default_mujoco_gl() == "egl"
    monkeypatch.setenv("MUJOCO_GL", "osmesa")
    assert default_mujoco_gl() == "osmesa"


def test_help_lists_the_stages():
    result = CliRunner().invoke(app, ["--help"])
    assert result.exit_code == 0
    for stage in ("scene", "demo", "collect"):
        assert stage in result.output


def test_unknown_cell_is_a_clear_error(tmp_path):
    result = CliRunner().invoke(app, ["scene", "kuka", "--out", str(tmp_path / "x.png")])
    assert result.exit_code == 2
    assert "unknown cell 'kuka'" in result.output
