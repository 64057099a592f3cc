"""Progress in a log: one plain line per finished item when the output is not a terminal; one ``wrote:`` line."""

import io

from rich.console import Console
from typer.testing import CliRunner

from lfd.cli import app
from lfd.cli.progress import print_wrote, progress


def test_a_log_gets_one_line_per_finished_item():
    buf = io.StringIO()
    console = Console(file=buf, force_terminal=False)
    with progress("brick on wood", 3, console=console) as report:
        for done in (1, 1, 2, 3):  # a repeated count prints once
            report(done)
        report(3, text="done")  # the same count again: no line
    lines = buf.getvalue().splitlines()
    assert [line.split(" ")[0] for line in lines] == ["[1/3]", "[2/3]", "[3/3]"]
    assert "brick on wood" in lines[0] and "s left" in lines[0] and "s left" not in lines[-1]


def test_wrote_names_every_output():
    buf = io.StringIO()
    assert print_wrote(["a.h5", None, "b.png"], console=Console(file=buf)) == "wrote: a.h5, b.png"
    assert buf.getvalue().strip() == "wrote: a.h5, b.png"


def test_data_dir_moves_every_default_output(tmp_path, monkeypatch):
    monkeypatch.setenv("LFD_DATA", str(tmp_path / "unused"))
    res = CliRunner().invoke(app, ["--data-dir", str(tmp_path / "root"), "scene", "ur10", "--width", "64",
                                   "--height", "48"])
    assert res.exit_code == 0, res.output
    assert (tmp_path / "root" / "scenes" / "scene.png").is_file()
    assert res.output.strip().splitlines()[-1].startswith("wrote: ")


def test_a_command_knows_its_own_command_line():
    """What report pages print as "Made by": the command, its arguments and the options given non-default values."""
    import typer

    from lfd.cli.stages import command_line_of

    mini = typer.Typer()
    seen: list[str] = []

    @mini.command("push-to")
    def push_to(ctx: typer.Context, x: float = typer.Argument(0.0), seed: int = typer.Option(0, "--seed"),
                video: bool = typer.Option(False, "--video/--no-video"), goal: tuple[float, float] | None =
                typer.Option(None, "--goal")) -> None:
        seen.append(command_line_of(ctx))

    @mini.command("other")
    def other() -> None: ...

    res = CliRunner().invoke(mini, ["push-to", "0.5", "--seed", "3", "--video", "--goal", "-0.1", "0.2"])
    assert res.exit_code == 0, res.output
    assert seen == ["lfd push-to 0.5 --seed 3 --video --goal -0.1 0.2"]
