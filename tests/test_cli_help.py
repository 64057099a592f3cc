"""Help texts keep their units: ``[m]``, ``[Hz]`` are text, not rich style tags that vanish."""

import pytest
from typer.testing import CliRunner

from lfd.cli import app


@pytest.mark.parametrize(("args", "unit"), [
    (["push-to", "--help"], "Goal tolerance [m]"),
    (["collect", "pushes", "--help"], "[Hz]"),
    (["run-ds", "--help"], "[s]"),
])
def test_units_survive_in_help(args, unit):
    result = CliRunner().invoke(app, args, terminal_width=200)
    assert result.exit_code == 0, result.output
    assert unit in result.output
