"""Running other stages' commands from a command (a stage that produces the inputs it is missing, the demo).

Each step is printed as the command line a person would type, then run in this process with the same
option parsing and checks as when typed.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

from rich.console import Console

from lfd.errors import LfdError

#: A stage command: (title, argv without the leading ``lfd``).
Step = tuple[str, list[str]]


def command_line(argv: Sequence[str]) -> str:
    """``lfd ...`` as a person would type it (arguments with spaces quoted)."""
    import shlex

    return "lfd " + " ".join(shlex.quote(a) for a in argv)


def _given(ctx: Any) -> list[str]:
    """The parameters of one command level given values other than their defaults, as command-line words."""
    words: list[str] = []
    for param in ctx.command.params:
        value = ctx.params.get(param.name or "")
        if value is None or value == param.default or (isinstance(value, tuple) and not value):
            continue
        values = [str(v) for v in (value if isinstance(value, list | tuple) else [value])]
        if param.param_type_name == "argument":
            words += values
        elif isinstance(value, bool):
            off = getattr(param, "secondary_opts", [])
            if value:
                words.append(max(param.opts, key=len))
            elif off:
                words.append(max(off, key=len))
        else:
            words += [max(param.opts, key=len), *values]
    return words


def command_line_of(ctx: Any) -> str:
    """The running command as a command line, from its context (a ``typer.Context`` parameter of the command):
    each level's name (``lfd``, a group, the command) and the options given there with values other than their
    defaults (``lfd --data-dir D push-to ...``). It is rebuilt from the parsed parameters, so it is right when the
    command was run from another (the demo, a stage that makes its inputs)."""
    import shlex

    levels = []
    while ctx is not None:
        levels.append(ctx)
        ctx = ctx.parent
    parts = ["lfd"]
    for i, level in enumerate(reversed(levels)):
        if i:
            parts.append(level.info_name)
        parts += _given(level)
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


__all__ = ["Step", "command_line", "command_line_of", "run_steps"]
