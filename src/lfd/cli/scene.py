"""``lfd scene``: render a snapshot of a cell."""

from __future__ import annotations

from pathlib import Path

import typer

from lfd.cli.app import app
from lfd.validation import check_choice

#: Camera used when ``--camera`` is not given, per cell.
DEFAULT_CAMERA = {"katana": "front", "ur10": "side"}


def render_snapshot(cell_name: str, out: Path, camera: str | None, seed: int, width: int, height: int,
                    settle_s: float = 0.5) -> dict[str, object]:
    """Load a cell, scatter its objects from ``seed``, let them settle, render one camera to PNG."""
    import numpy as np

    from lfd.sim.cell import Cell
    from lfd.sim.layout import random_layout
    from lfd.viz.video import save_png

    with Cell.load(cell_name) as cell:
        cam = camera or DEFAULT_CAMERA.get(cell_name) or cell.camera_names[0]
        random_layout(cell, np.random.default_rng(seed))
        cell.step(int(settle_s / cell.timestep))
        image = cell.render_rgb(cam, width, height)
        save_png(out, image)
        return {"cell": cell_name, "camera": cam, "png": str(out), "width": width, "height": height,
                "seed": seed, "mean_intensity": float(image.mean())}


@app.command("scene")
def scene(
    cell: str = typer.Argument(..., help="Cell to render: katana or ur10."),
    out: Path | None = typer.Option(None, "--out", help="PNG file to write [default: <data>/scenes/scene.png]."),
    camera: str | None = typer.Option(None, "--camera", help="Camera name (default: the cell's overview)."),
    seed: int = typer.Option(0, "--seed", help="Seed of the random object layout."),
    width: int = typer.Option(640, "--width", help="Image width [px], 16..1280."),
    height: int = typer.Option(480, "--height", help="Image height [px], 16..960."),
) -> None:
    """Render a snapshot of a cell (objects placed from --seed) to a PNG."""
    from lfd.cli.progress import print_wrote
    from lfd.io.metrics import write_metrics
    from lfd.paths import default_data_dir
    from lfd.sim.cell import CELL_FILES
    from lfd.validation import check_number, check_out_file

    check_choice(cell, sorted(CELL_FILES), "cell")
    check_number(width, "--width", minimum=16, maximum=1280, integer=True, unit="px")
    check_number(height, "--height", minimum=16, maximum=960, integer=True, unit="px")
    out = check_out_file(out or default_data_dir() / "scenes" / "scene.png", (".png",))
    info = render_snapshot(cell, out, camera, seed, width, height)
    mpath = write_metrics(out.with_name(out.stem + "_metrics.json"), info)
    typer.echo(f"{cell}: camera '{info['camera']}' ({width}x{height})")
    print_wrote([out, mpath])
