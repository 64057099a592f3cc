"""``lfd scene``: render a snapshot of a cell."""

from __future__ import annotations

from pathlib import Path

import typer

from lfd.cli.app import app
from lfd.validation import check_choice

#: Camera used when ``--camera`` is not given, per cell.
DEFAULT_CAMERA = {"katana": "front", "ur10": "side"}


def render_snapshot(cell_name: str, out: Path, camera: str | None, seed: int, width: int, height: int,
                    settle_s: float = 0.5, obstacles: int = 0) -> dict[str, object]:
    """Load a cell, scatter its objects from ``seed``, let them settle, render one camera to PNG. ``obstacles``:
    the UR-10 cell with that many fixed boxes from ``seed`` (:mod:`lfd.sim.obstacles`), listed in the result."""
    import numpy as np

    from lfd.errors import InvalidInputError
    from lfd.sim.cell import Cell
    from lfd.sim.layout import random_layout
    from lfd.viz.video import save_png

    boxes: list[dict[str, object]] = []
    if obstacles and cell_name != "ur10":
        raise InvalidInputError(f"--obstacles {obstacles}: obstacles go on the UR-10 push table; expected cell ur10")
    if obstacles:
        from lfd.sim import ur10_scene
        from lfd.sim.obstacles import draw_layout

        layout = draw_layout(seed, obstacles, max(o.radius for o in ur10_scene.OBJECTS.values()))
        loaded = ur10_scene.load_push_cell("ball", layout.boxes)
        boxes = [b.as_dict() for b in layout.boxes]
    else:
        loaded = Cell.load(cell_name)
    with loaded as cell:
        cam = camera or DEFAULT_CAMERA.get(cell_name) or cell.camera_names[0]
        random_layout(cell, np.random.default_rng(seed))
        cell.step(int(settle_s / cell.timestep))
        image = cell.render_rgb(cam, width, height)
        save_png(out, image)
        return {"cell": cell_name, "camera": cam, "png": str(out), "width": width, "height": height,
                "seed": seed, "mean_intensity": float(image.mean()), "obstacles": boxes}


@app.command("scene")
def scene(
    cell: str = typer.Argument(..., help="Cell to render: katana or ur10."),
    out: Path | None = typer.Option(None, "--out", help="PNG file to write [default: <data>/scenes/scene.png]."),
    camera: str | None = typer.Option(None, "--camera", help="Camera name (default: the cell's overview)."),
    seed: int = typer.Option(0, "--seed", help="Seed of the random object layout."),
    width: int = typer.Option(640, "--width", help="Image width [px], 16..1280."),
    height: int = typer.Option(480, "--height", help="Image height [px], 16..960."),
    obstacles: int = typer.Option(0, "--obstacles", help="ur10 only: this many fixed boxes on the push table "
                                  "from --seed (0 to 6; listed in the metrics file)."),
) -> None:
    """Render a snapshot of a cell (objects placed from --seed) to a PNG."""
    import numpy as np

    from lfd.cli.progress import print_wrote
    from lfd.io.metrics import write_metrics
    from lfd.paths import default_data_dir
    from lfd.sim.cell import CELL_FILES
    from lfd.validation import check_number, check_out_file

    check_choice(cell, sorted(CELL_FILES), "cell")
    check_number(width, "--width", minimum=16, maximum=1280, integer=True, unit="px")
    check_number(height, "--height", minimum=16, maximum=960, integer=True, unit="px")
    out = check_out_file(out or default_data_dir() / "scenes" / "scene.png", (".png",))
    check_number(obstacles, "--obstacles", minimum=0, maximum=6, integer=True)
    info = render_snapshot(cell, out, camera, seed, width, height, obstacles=obstacles)
    mpath = write_metrics(out.with_name(out.stem + "_metrics.json"), info)
    typer.echo(f"{cell}: camera '{info['camera']}' ({width}x{height})")
    for b in info["obstacles"]:  # type: ignore[attr-defined]
        typer.echo(f"  {b['name']}: centre ({b['centre'][0]:.3f}, {b['centre'][1]:.3f}) m, sides "
                   f"{2 * b['half'][0] * 100:.1f} x {2 * b['half'][1] * 100:.1f} cm, {b['height'] * 100:.1f} cm high, "
                   f"yaw {np.degrees(b['yaw']):.0f} deg")
    print_wrote([out, mpath])
