"""The ``lfd`` command line. Each stage lives in its own module and registers itself on import."""

from __future__ import annotations

import importlib

from lfd.cli.app import app, collect_app

# Stage modules; each registers its commands on `app` or `collect_app`.
_STAGE_MODULES = ("demo", "scene", "seds", "perception", "teaching", "pushing", "push_models", "push_planning",
                  "push_learning", "push_floor", "tower", "info")
for _name in _STAGE_MODULES:
    try:
        importlib.import_module(f"lfd.cli.{_name}")
    except ModuleNotFoundError as _exc:  # a stage not written yet
        if _exc.name != f"lfd.cli.{_name}":
            raise


def main() -> None:
    """Entry point of the ``lfd`` console script."""
    app()


__all__ = ["app", "collect_app", "main"]
