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
