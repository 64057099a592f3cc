"""Running other stages' commands from a command (a stage that produces the inputs it is missing, the demo).

Each step is printed as the command line a person would type, then run in this process with the same
option parsing and checks as when typed.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

from rich.console import Console

from lfd.errors import LfdError

#: A stage command: (title, argv without the leading ``lfd``).
Step = tuple[str, list[str]]


def command_line(argv: Sequence[str]) -> str:
    """``lfd ...`` as a person would type it (arguments with spaces quoted)."""
    import shlex

    return "lfd " + " ".join(shlex.quote(a) for a in argv)


def current_command_line() -> str:
    """The running command as a command line: its name and every option given a value other than its default
    (rebuilt from the parsed parameters, so it is right when the command was run from another, e.g. the demo)."""
    import click

    ctx = click.get_current_context(silent=True)
    if ctx is None:
        return "lfd"
    parts = ["lfd", *ctx.command_path.split()[1:]]
    for param in ctx.command.params:
        value = ctx.params.get(param.name or "")
        if value is None or value == param.default or (isinstance(value, tuple) and not value):
            continue
        if isinstance(param, click.Argument):
            parts += [str(v) for v in (value if isinstance(value, list | tuple) else [value])]
            continue
        flag = max(param.opts, key=len)
        if isinstance(value, bool):
            if param.secondary_opts and not value:  # type: ignore[attr-defined]
                parts.append(max(param.secondary_opts, key=len))  # type: ignore[attr-defined]
            elif value:
                parts.append(flag)
            continue
        parts += [flag, *(str(v) for v in (value if isinstance(value, list | tuple) else [value]))]
    import shlex

    return " ".join(shlex.quote(p) for p in parts)


def run_steps(steps: Sequence[Step], *, console: Console | None = None, label: str = "step") -> dict[str, float]:
    """Run ``steps`` in order, printing ``[i/n] title: lfd ...`` before each; returns each step's wall time [s].

    Raises:
        LfdError: a step failed (its own message was printed above).
    """
    import typer.main

    from lfd.cli.app import app

    console = console or Console()
    command = typer.main.get_command(app)
    timings: dict[str, float] = {}
    for i, (title, argv) in enumerate(steps, 1):
        console.print(f"[bold cyan][{i}/{len(steps)}] {title}: {command_line(argv)}[/]", highlight=False)
        t0 = time.perf_counter()
        code = command.main(list(argv), prog_name="lfd", standalone_mode=False)
        if code not in (None, 0):
            raise LfdError(f"{label} {i} ({title}) failed with exit code {code}; see its message above")
        timings[title] = round(time.perf_counter() - t0, 2)
    return timings


__all__ = ["Step", "command_line", "current_command_line", "run_steps"]
