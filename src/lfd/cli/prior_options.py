"""The ``--prior`` / ``--prior-data`` / ``--own-pushes`` options, one definition for ``lfd push-to --learn`` and
``lfd learn-pushing`` (read by :func:`lfd.tasks.ur10.prior_sources.starting_point`)."""

from __future__ import annotations

from typing import Any

import typer


def prior_option() -> Any:
    """``--prior``: where learning starts when there is no ``--model``."""
    return typer.Option("travel", "--prior", help="Where learning starts without --model: travel (no "
                        "experience: the object travels the commanded length), shape (the other objects' pushes "
                        "in --prior-data, mapped through the shape the cameras measure) or own (the object's own "
                        "first --own-pushes pushes of --prior-data, counted as experience).")


def prior_data_option() -> Any:
    """``--prior-data``: the datasets a ``shape`` or ``own`` prior learns from."""
    return typer.Option([], "--prior-data", help="Push datasets for --prior shape (other objects, same surface; "
                        "repeat) or --prior own (this object's).")


def own_pushes_option() -> Any:
    """``--own-pushes``: how many of the object's first pushes an ``own`` prior learns."""
    return typer.Option(10, "--own-pushes", help="--prior own: how many of the object's first pushes.")


__all__ = ["own_pushes_option", "prior_data_option", "prior_option"]
