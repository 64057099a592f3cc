"""``lfd --version`` names the installed distribution's version; completion can be shown for a shell."""

from importlib.metadata import version

from typer.testing import CliRunner

from lfd.cli import app


def test_version_matches_the_installed_distribution():
    res = CliRunner().invoke(app, ["--version"])
    assert res.exit_code == 0 and res.output.strip() == f"lfd {version('lfd')}"


def test_help_offers_shell_completion():
    res = CliRunner().invoke(app, ["--help"])
    assert res.exit_code == 0 and "--install-completion" in res.output
