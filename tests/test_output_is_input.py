"""An output that is an input is refused (issue 22, class 5): `simulate --set
terrain.file=g.csv --out g.csv` used to overwrite the terrain it ran on. Every reader notes
its file while a command runs (``bimodal.util.outputs.note_input``); every output check and
every atomic write refuses a noted file, resolved through links and ``..``. A script using
the API is not tracked."""

import os

import pytest
from typer.testing import CliRunner

from bimodal.cli.app import app

runner = CliRunner()


@pytest.fixture
def ground(tmp_path):
    p = tmp_path / "g.csv"
    p.write_text("x,y\n-1,0\n0,0\n1,0.001\n")
    return p


def _unchanged(p, before):
    assert p.read_text() == before


@pytest.mark.parametrize("spell", ["g.csv", "./sub/../g.csv", "link.csv", "hard.csv"])
def test_simulate_refuses_an_output_that_is_its_terrain(ground, tmp_path, monkeypatch, spell):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "sub").mkdir()
    os.symlink(ground, tmp_path / "link.csv")
    os.link(ground, tmp_path / "hard.csv")  # another name of the same file (issue 22 rel4)
    before = ground.read_text()
    res = runner.invoke(app, ["simulate", "--duration", "0.05", "--set", "terrain.kind=profile",
                              "--set", "terrain.file=g.csv", "--out", spell])
    assert res.exit_code == 2, res.output
    assert "is an input of this command (terrain.file)" in res.output
    _unchanged(ground, before)


def test_sweep_refuses_a_map_over_its_config(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    # a config file named like a map: refused as an input, not parsed as a map later
    cfg = tmp_path / "c.nc"
    cfg.write_text("[sim]\nduration = 0.05\n")
    res = runner.invoke(app, ["sweep", "--config", "c.nc", "--grid", "force=1,2",
                              "--out", "c.nc"])
    assert res.exit_code == 2, res.output
    assert "is an input of this command (--config)" in res.output
    assert cfg.read_text() == "[sim]\nduration = 0.05\n"


def test_a_writer_refuses_a_file_the_command_read(ground, monkeypatch):
    # the last net: a writer refuses a file the current command read after its --out check
    from bimodal import simulate, vibration_preset
    from bimodal.errors import OutputError
    from bimodal.util import outputs

    monkeypatch.setattr(outputs, "_INPUTS", {})   # as the CLI starts every command

    cfg = vibration_preset().replace(**{"sim.duration": 0.05, "terrain.kind": "profile",
                                        "terrain.file": str(ground)})
    res = simulate(cfg)            # reads the terrain: an input now
    before = ground.read_text()
    with pytest.raises(OutputError, match="is an input of this command"):
        res.save(ground)
    _unchanged(ground, before)


def test_an_ordinary_output_is_still_written(ground, tmp_path):
    res = runner.invoke(app, ["simulate", "--duration", "0.05", "--set", "terrain.kind=profile",
                              "--set", f"terrain.file={ground}", "--out",
                              str(tmp_path / "run.csv")])
    assert res.exit_code == 0, res.output
    assert (tmp_path / "run.csv").exists()


def test_a_script_may_load_a_map_and_save_over_it(tmp_path):
    # outside a command nothing is tracked: load, change, save back is a script's right
    from bimodal import vibration_preset
    from bimodal.sweep import load_map, save_map, sweep

    p = tmp_path / "m.nc"
    save_map(sweep(vibration_preset(), {"force": [0.1]}, "serial", duration=0.05), p)
    ds = load_map(p)
    save_map(ds.assign_attrs(note="checked"), p)
    assert load_map(p).attrs["note"] == "checked"
