"""The ``lfd`` Typer application and its command groups.

Stage modules (``lfd.cli.scene``, ``lfd.cli.seds``, ...) register their commands on :data:`app`
or on the :data:`collect_app` group. Commands import heavy modules (MuJoCo, scipy) inside their
bodies so ``lfd --help`` stays fast.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import typer

from lfd.errors import LfdError


def _guard(func: Callable[..., Any]) -> Callable[..., Any]:
    """Turn an :class:`LfdError` (or a refused file-system path) into a one-line red message and exit code 2;
    Ctrl-C into exit 130. Every command's ``--seed`` is checked here (an integer >= 0), before any work."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            if isinstance(kwargs.get("seed"), int):
                from lfd.validation import check_seed

                check_seed(kwargs["seed"])
            return func(*args, **kwargs)
        except LfdError as exc:
            typer.secho(f"error: {exc}", fg=typer.colors.RED, err=True)
            raise typer.Exit(code=2) from None
        except (FileExistsError, NotADirectoryError, IsADirectoryError, PermissionError) as exc:
            # a safety net: commands check their output paths first; a path the file system refuses later
            # (a folder where a file was expected, a file in the way of a folder) is still a clear error
            where = f" '{exc.filename}'" if exc.filename else ""
            hint = {FileExistsError: " (a file stands where a folder is needed)",
                    NotADirectoryError: " (a file stands where a folder is needed)",
                    IsADirectoryError: " (a folder stands where a file is needed)"}.get(type(exc), "")
            typer.secho(f"error: cannot write{where}: {exc.strerror or exc}{hint}", fg=typer.colors.RED, err=True)
            raise typer.Exit(code=2) from None
        except KeyboardInterrupt:
            typer.secho("interrupted: finished work was saved; rerun the same command to resume.",
                        fg=typer.colors.YELLOW, err=True)
            raise typer.Exit(code=130) from None

    return wrapper


class LfdTyper(typer.Typer):
    """A Typer whose commands report :class:`LfdError` as a clear message instead of a traceback."""

    def command(  # type: ignore[override]
        self, *args: Any, **kwargs: Any
    ) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
        register = super().command(*args, **kwargs)

        def decorator(func: Callable[..., Any]) -> Callable[..., Any]:
            register(_guard(func))
            return func

        return decorator


app = LfdTyper(
    name="lfd",
    help="Teach simulated robots (Katana tabletop, UR-10 push cell) from demonstration and experience.",
    no_args_is_help=True,
    add_completion=True,  # --install-completion / --show-completion for bash, zsh, fish, PowerShell
    pretty_exceptions_enable=False,
    rich_markup_mode=None,  # help texts are plain: units like [m] must not be read as rich style tags
)


def _print_version(value: bool) -> None:
    if value:
        from lfd import __version__

        typer.echo(f"lfd {__version__}")
        raise typer.Exit()


@app.callback()
def _main_options(
    version: bool = typer.Option(False, "--version", help="Print the lfd version and exit.", is_eager=True,
                                 callback=_print_version),
    data_dir: Path | None = typer.Option(
        None, "--data-dir", envvar="LFD_DATA", file_okay=False,
        help="Root of every default input and output (models, datasets, runs) [default: ./data]."),
) -> None:
    """Teach simulated robots (Katana tabletop, UR-10 push cell) from demonstration and experience."""
    if data_dir is not None:
        os.environ["LFD_DATA"] = str(data_dir)  # read by lfd.paths.default_data_dir in every command


collect_app = LfdTyper(help="Collect data in simulation: images, calibration points, demonstrations, pushes.",
                       no_args_is_help=True, rich_markup_mode=None)
app.add_typer(collect_app, name="collect")
