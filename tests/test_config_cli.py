"""bimodal config show / docs, the explicit auto/none values, body names in TOML and
suggestions for mistyped keys."""

import tomllib
from pathlib import Path

import pytest
from typer.testing import CliRunner

from bimodal.cli.app import app
from bimodal.model.config_doc import fields, markdown
from bimodal.model.config_io import from_toml, load_config
from bimodal.model.gravity import SMALL_BODIES
from bimodal.model.params import Config, ConfigError, config_keys, hopping_preset
from bimodal.simulation import pack

runner = CliRunner()
DOCS = Path(__file__).resolve().parents[1] / "docs" / "config.md"


@pytest.mark.parametrize("args", [[], ["--preset", "hopping"],
                                  ["--set", "ground.d_y=120", "--set", "command.t_brake=3.5",
                                   "--gravity", "itokawa", "--force", "0.3"]])
def test_config_show_round_trips_through_config(args, tmp_path):
    res = runner.invoke(app, ["config", "show", *args])
    assert res.exit_code == 0, res.output
    f = tmp_path / "shown.toml"
    f.write_text(res.stdout)
    from bimodal.cli.app import config_from_options

    # what the same options give directly
    opts = dict(zip(args[::2], args[1::2], strict=True))
    expected = config_from_options(opts.get("--preset", "vibration"), None,
                                   [v for k, v in zip(args[::2], args[1::2], strict=True)
                                    if k == "--set"],
                                   gravity=opts.get("--gravity"),
                                   force=float(opts["--force"]) if "--force" in opts else None)
    assert load_config(f) == expected
    # reading it back through --config (over a different preset) prints the same TOML
    again = runner.invoke(app, ["config", "show", "--preset", "hopping", "--config", str(f)])
    assert again.exit_code == 0, again.output
    assert again.stdout.splitlines()[1:] == res.stdout.splitlines()[1:]


def test_config_show_comments_every_key_with_its_unit():
    res = runner.invoke(app, ["config", "show"])
    lines = res.stdout.splitlines()
    data = tomllib.loads(res.stdout)
    assert data["ground"]["d_y"] == "auto" and data["command"]["t_brake"] == "none"
    for key, f in fields():
        name = key.split(".")[1]
        line = next(x for x in lines if x.startswith(f"{name} = ") or x.startswith(f"{name}="))
        assert "#" in line, key
        unit = f.metadata.get("unit")
        if unit and unit != "-":
            assert f"# {unit}; " in line, (key, line)
    assert any("F_Md = 0.219 N" in x for x in lines)


def test_config_show_refuses_bad_input_in_one_line(tmp_path):
    res = runner.invoke(app, ["config", "show", "--set", "body.mass=4"])
    assert res.exit_code == 2
    assert res.output.strip().count("\n") == 0
    assert "'body.mass'" in res.output and "did you mean 'body.M'?" in res.output
    res = runner.invoke(app, ["config", "show", "--out", str(tmp_path / "x.txt")])
    assert res.exit_code == 2 and ".toml" in res.output


def test_docs_config_md_is_in_sync_with_the_code():
    assert DOCS.read_text() == markdown(), ("docs/config.md is out of date: run"
                                            " 'bimodal config docs > docs/config.md'")
    text = DOCS.read_text()
    for key in config_keys():
        assert f"| `{key}` |" in text, key


def test_docs_list_unit_default_range_and_symbol():
    row = next(x for x in markdown().splitlines() if x.startswith("| `ground.d_y` |"))
    assert row.split(" | ")[1:5] == ["N s/m", '`"auto"`', "auto, or >= 0 and <= 1e+06",
                                     "d_y (Eq. 25)"]
    row = next(x for x in markdown().splitlines() if x.startswith("| `body.M` |"))
    assert row.split(" | ")[1:5] == ["kg", "`4.32`", ">= 0.001 and <= 10000", "M (Table 1)"]


@pytest.mark.parametrize("key,typo,hint", [("body.M", "body.mass", "body.M"),
                                           ("elastic.k1", "elastic.k_1", "elastic.k1"),
                                           ("sim.duration", "sim.durtion", "sim.duration"),
                                           ("environment.gravity", "sim.gravity",
                                            "environment.gravity")])
def test_unknown_key_suggests_the_nearest(key, typo, hint):
    with pytest.raises(ConfigError, match=f"did you mean '{hint}'"):
        Config().replace(**{typo: 1.0})
    res = runner.invoke(app, ["simulate", "--set", f"{typo}=1", "--duration", "0.01"])
    assert res.exit_code == 2 and f"did you mean '{hint}'" in res.output


def test_unknown_section_in_a_file_suggests_the_nearest(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text("[grund]\nk_y = 1e4\n")
    with pytest.raises(ConfigError, match="'grund' \\(did you mean 'ground'\\?\\)"):
        load_config(f)


def test_sentinels_are_words_that_toml_carries_and_keep_their_meaning():
    cfg = Config()
    assert (cfg.ground.d_y, cfg.command.t_brake, cfg.sim.stop_after_hop) == ("auto", "none",
                                                                             "none")
    p = pack(cfg).p
    from bimodal.core import layout as L

    assert p[L.P_TBRAKE] == -1.0 and p[L.P_STOPHOP] == -1.0
    assert p[L.P_DY] == pytest.approx(150.2, abs=0.05)  # Eq. 25 from R_ey
    given = cfg.replace(**{"ground.d_y": 120.0, "command.t_brake": 2.0,
                           "sim.stop_after_hop": 0.3})
    p = pack(given).p
    assert (p[L.P_DY], p[L.P_TBRAKE], p[L.P_STOPHOP]) == (120.0, 2.0, 0.3)
    # older files wrote -1: still read, as the word
    old = cfg.replace(**{"ground.d_y": -1, "command.t_brake": -1.0, "sim.stop_after_hop": -1})
    assert old == cfg
    text = "[ground]\nd_y = -1.0\n[command]\nt_brake = -1.0\n[sim]\nstop_after_hop = -1.0\n"
    assert from_toml(text) == cfg


@pytest.mark.parametrize("key,value,msg", [
    ("ground.d_y", "none", "ground.d_y = 'none' has the wrong type: expected a number (N s/m)"
                           " or 'auto'"),
    ("command.t_brake", -2.0, "command.t_brake = -2.0 is out of range: must be >= 0"),
    ("sim.stop_after_hop", "never", "or 'none'"),
])
def test_bad_sentinel_values_are_refused(key, value, msg):
    with pytest.raises(ConfigError) as exc:
        Config().replace(**{key: value})
    assert msg in str(exc.value)


def test_gravity_takes_a_body_name_in_toml(tmp_path):
    f = tmp_path / "g.toml"
    f.write_text('[environment]\ngravity = "Ryugu"\n')
    assert load_config(f, hopping_preset()).environment.gravity == SMALL_BODIES["ryugu"]
    f.write_text('[environment]\ngravity = "moon"\n')
    with pytest.raises(ConfigError, match=r"environment\.gravity = 'moon' is not a number in G"):
        load_config(f)


def test_config_docs_command_prints_the_reference():
    res = runner.invoke(app, ["config", "docs"])
    assert res.exit_code == 0 and res.stdout == markdown()
