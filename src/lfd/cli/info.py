"""``lfd info FILE``: name any file lfd writes (its kind, schema, shapes and key attributes) and say which command
reads it."""

from __future__ import annotations

from pathlib import Path

import typer

from lfd.cli.app import app


@app.command("info")
def info_cmd(
    path: Path = typer.Argument(..., help="A file lfd wrote: HDF5 (models, datasets, demos, image sets), JSON "
                                "(calibration, points, metrics) or MP4."),
) -> None:
    """Name a file lfd wrote: its kind and schema tag, the command that writes it, the commands that read it, its
    key attributes and its datasets with their shapes."""
    from lfd.io.file_kinds import VIDEO, FileInfo, describe_file

    if path.suffix.lower() == ".mp4" and path.is_file():
        from lfd.viz.mp4 import probe_video

        v = probe_video(path)
        info = FileInfo(path, VIDEO, v.codec, {"codec": v.codec, "frames": str(v.frames),
                                               "size": f"{v.width}x{v.height}", "fps": f"{v.fps:g}"})
    else:
        info = describe_file(path)
    if info.kind is None:
        typer.echo(f"{path}: not a file lfd writes" + (f" (tag {info.schema!r})" if info.schema else ""))
        raise typer.Exit(code=1)
    typer.echo(f"{path}: {info.kind.name}" + (f" [{info.schema}]" if info.schema else ""))
    typer.echo(f"  written by: {info.kind.written_by}")
    typer.echo(f"  read by:    {', '.join(info.kind.read_by)}")
    if info.attrs:
        typer.echo("  attributes:")
        for k, text in info.attrs.items():
            typer.echo(f"    {k}: {text}")
    if info.datasets:
        typer.echo("  contents:")
        for k, text in info.datasets.items():
            typer.echo(f"    {k}: {text}")
