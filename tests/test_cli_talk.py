"""The command line talks: --version and help pages without placeholders on flags.
(reproduce saying when it compiles and how far the map has got: tests/test_core_cache.py.)"""

import pytest
from typer.testing import CliRunner

from bimodal import __version__
from bimodal.cli.app import app

runner = CliRunner()


def test_version():
    res = runner.invoke(app, ["--version"])
    assert res.exit_code == 0 and res.stdout.strip() == f"bimodal {__version__}"


def _commands(group=app, prefix=()):
    import typer.main

    cmd = typer.main.get_command(group)
    out = [prefix]

    def walk(c, path):
        for name, sub in getattr(c, "commands", {}).items():
            out.append((*path, name))
            walk(sub, (*path, name))

    walk(cmd, prefix)
    return out


@pytest.mark.parametrize("path", _commands(), ids=lambda p: " ".join(p) or "bimodal")
def test_help_pages_have_no_type_on_flags(path):
    res = runner.invoke(app, [*path, "--help"], terminal_width=120)
    assert res.exit_code == 0, res.output
    assert "<bool>" not in res.output
    assert "--help" in res.output


def test_options_with_values_keep_their_type():
    out = runner.invoke(app, ["simulate", "--help"], terminal_width=120).output
    line = next(x for x in out.splitlines() if "--json" in x)
    assert "print one JSON object" in line and "<" not in line
    assert "<float>" in next(x for x in out.splitlines() if "--torque" in x)


def test_plot_run_help_lists_every_variable_it_accepts():
    # issue 23, item 8: the help page omitted about 15 of them
    from bimodal.simulation.result import BODY_VARS, ROD_VARS

    out = runner.invoke(app, ["plot", "run", "--help"], terminal_width=200).output
    words = set(out.replace(",", " ").replace(".", " ").split())
    missing = [v for v in [*BODY_VARS, *ROD_VARS] if v not in words]
    assert not missing, missing
