"""MkDocs hook: write the ``lfd`` command reference from the Typer app at build time.

A page containing the marker ``<!-- lfd-cli -->`` gets it replaced by a table of every command and one
section per command (the app's own options first) holding its ``--help`` text (usage, arguments, options
and defaults). The commands are walked from ``lfd.cli.app`` and the help is produced by Typer itself
(``typer.testing.CliRunner``), so the reference cannot drift from the code.
"""

from __future__ import annotations

from typing import Any

MARKER = "<!-- lfd-cli -->"
WIDTH = 100  # terminal width the help text is wrapped to [characters]


def _walk(cmd: Any, path: list[str]) -> list[tuple[list[str], Any]]:
    """Every leaf command under ``cmd`` with its full name, sorted by name within each group."""
    commands = getattr(cmd, "commands", None)
    if commands:
        out: list[tuple[list[str], Any]] = []
        for name in sorted(commands):
            out.extend(_walk(commands[name], [*path, name]))
        return out
    return [(path, cmd)]


def _anchor(path: list[str]) -> str:
    return "-".join(path)


def cli_reference() -> str:
    """The whole reference as Markdown."""
    import typer.main
    from typer.testing import CliRunner

    from lfd.cli import app

    root = typer.main.get_command(app)
    runner = CliRunner()
    leaves = _walk(root, [])
    lines = ["| command | what it does |", "|---|---|"]
    for path, cmd in leaves:
        summary = (cmd.help or "").strip().split("\n\n")[0].replace("\n", " ").replace("|", "\\|")
        lines.append(f"| [`lfd {' '.join(path)}`](#{_anchor(path)}) | {summary} |")
    lines.append("")
    for path, _cmd in [([], root), *leaves]:
        result = runner.invoke(app, [*path, "--help"], terminal_width=WIDTH, env={"COLUMNS": str(WIDTH)})
        if result.exit_code != 0:
            raise RuntimeError(f"lfd {' '.join(path)} --help failed: {result.output}")
        text = "\n".join(line.rstrip() for line in result.output.strip().splitlines())
        title = " ".join(["lfd", *path])
        lines += [f"### `{title}` {{#{_anchor(path) or 'lfd'}}}", "", "```text", text, "```", ""]
    return "\n".join(lines)


def on_page_markdown(markdown: str, page: Any, config: Any, files: Any) -> str:
    if MARKER not in markdown:
        return markdown
    return markdown.replace(MARKER, cli_reference())
