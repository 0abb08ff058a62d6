"""`--config` takes a run or a map saved by bimodal and uses the configuration stored in it
(issue 23, item 4: `config show --config map.nc` answered "not UTF-8 text"); a FIFO or a
device is refused at once instead of blocking (issue 22, class 9)."""

import os

import pytest
from typer.testing import CliRunner

from bimodal.cli.app import app
from bimodal.errors import ConfigError
from bimodal.model.config_io import load_config
from bimodal.model.params import hopping_preset, vibration_preset

runner = CliRunner()


@pytest.mark.parametrize("suffix", [".nc", ".csv"])
def test_a_saved_run_is_a_config(tmp_path, suffix):
    from bimodal import simulate

    cfg = vibration_preset().replace(**{"sim.duration": 0.05, "command.T_Md": 0.004})
    path = tmp_path / f"run{suffix}"
    simulate(cfg).save(path)
    # over another base: every key comes from the file
    assert load_config(path, hopping_preset()) == cfg
    res = runner.invoke(app, ["config", "show", "--config", str(path)])
    assert res.exit_code == 0, res.output
    assert "T_Md = 0.004" in res.output


def test_a_saved_map_gives_its_base_config(tmp_path):
    from bimodal.sweep import save_map, sweep

    base = vibration_preset().replace(**{"command.T_Md": 0.005})
    path = tmp_path / "map.nc"
    save_map(sweep(base, {"force": [0.1, 0.2]}, "serial", duration=0.05), path)
    assert load_config(path).command.T_Md == 0.005


def test_a_foreign_netcdf_file_is_refused_in_one_line(tmp_path):
    import xarray as xr

    path = tmp_path / "other.nc"
    xr.Dataset({"a": ("x", [1.0, 2.0])}).to_netcdf(path, engine="h5netcdf")
    with pytest.raises(ConfigError, match="no stored configuration"):
        load_config(path)


def test_a_fifo_or_a_device_is_refused_not_read(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    for p in (fifo, "/dev/zero"):
        with pytest.raises(ConfigError, match="not a regular file"):
            load_config(p)


def test_a_huge_file_is_refused(tmp_path):
    p = tmp_path / "big.toml"
    p.write_bytes(b"#" * (2 << 20))
    with pytest.raises(ConfigError, match="at most"):
        load_config(p)
