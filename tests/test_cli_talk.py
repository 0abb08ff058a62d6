"""The command line talks: --version, help pages without placeholders on flags, and
reproduce saying when it compiles and how far the map has got."""

import os
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from bimodal import __version__
from bimodal.cli.app import app

runner = CliRunner()
SRC = str(Path(__file__).resolve().parents[1] / "src")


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


def test_reproduce_says_when_it_compiles_and_counts_the_map_cells(tmp_path):
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache"), "PYTHONPATH": SRC}
    cmd = [sys.executable, "-m", "bimodal", "reproduce", "--quick", "--only", "fig17",
           "--phases", "2", "--out", str(tmp_path / "out")]
    first = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600)
    assert first.returncode == 0, first.stderr[-2000:]
    err = first.stderr.replace("\r", "\n")
    assert "compiling the simulator core with numba" in err and "compiled in" in err
    assert err.index("compiling") < err.index("reproduce:")
    # the map step has its own bar, cell by cell (the quick map is 6 x 9 cells, 2 phases each)
    assert "sweep: 100%" in err and "108/108" in err
    again = subprocess.run([*cmd[:-4], "--only", "eq25", "--out", str(tmp_path / "out2")],
                           capture_output=True, text=True, env=env, timeout=600)
    assert again.returncode == 0, again.stderr[-2000:]
    assert "compiling" not in again.stderr  # cached now: nothing to say
