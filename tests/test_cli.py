"""The command line, run as a user runs it (a real subprocess; the table of bad inputs also
through the console script's main() in-process, tests/inprocess.py)."""

import json
import subprocess
import sys

import pytest

from bimodal.simulation.result import load_result
from inprocess import run_main


def bimodal(*args, check=True):
    proc = subprocess.run([sys.executable, "-m", "bimodal", *args], capture_output=True,
                          text=True, timeout=300)
    if check:
        assert proc.returncode == 0, proc.stderr
    return proc


def test_simulate_json_vibration():
    out = bimodal("simulate", "--preset", "vibration", "--duration", "6", "--json").stdout
    d = json.loads(out)
    assert set(d) >= {"mode", "velocity_x", "max_tip_height", "contact_fraction", "stick_slip_hz",
                      "hop", "config"}
    assert d["hop"] is None
    assert d["mode"] in ("crawling", "micro-hopping")
    assert d["velocity_x"] > 0
    assert d["config"]["command"]["T_Md"] == 0.002
    assert d["warnings"] == []


def test_a_step_above_the_tested_range_warns_on_stderr_and_in_json():
    proc = bimodal("simulate", "--preset", "vibration", "--duration", "2", "--dt", "1e-3", "--json")
    d = json.loads(proc.stdout)
    assert len(d["warnings"]) == 1 and "sim.dt = 0.001 s" in d["warnings"][0]
    lines = [ln for ln in proc.stderr.splitlines() if ln.startswith("warning:")]
    assert len(lines) == 1 and "sim.dt = 0.001 s" in lines[0] and "0.0001" in lines[0]


def test_simulate_json_hopping_reports_the_hop():
    d = json.loads(bimodal("simulate", "--preset", "hopping", "--torque", "0.132", "--duration",
                           "1.5", "--json").stdout)
    assert d["mode"] == "rotational-hopping"
    hop = d["hop"]
    for k in ("contact_time", "time", "velocity", "vx", "vy", "angle_deg", "contact_angle_deg",
              "apex_height"):
        assert isinstance(hop[k], float), k
    assert 0.2 < hop["contact_time"] < hop["time"]


def test_options_reach_the_config(tmp_path):
    f = tmp_path / "run.nc"
    bimodal("simulate", "--force", "0.164", "--gravity", "1e-3", "--dt", "5e-5", "--duration",
            "0.5", "--set", "elastic.mu_s=0.6", "--motor", "pid", "--out", str(f))
    cfg = load_result(f).config
    assert cfg.F_Md == pytest.approx(0.164)
    assert cfg.motor.r_e == 2.16e-3  # set through m_e in the vibration preset
    assert cfg.environment.gravity == 1e-3 and cfg.sim.dt == 5e-5
    assert cfg.elastic.mu_s == 0.6 and cfg.motor.model == "pid"


def test_config_file_and_csv(tmp_path):
    c = tmp_path / "c.toml"
    c.write_text("[body]\nM = 4.0\n[sim]\nduration = 0.3\n")
    f = tmp_path / "run.csv"
    bimodal("simulate", "--config", str(c), "--out", str(f))
    r = load_result(f)
    assert r.config.body.M == 4.0 and r.time[-1] == pytest.approx(0.3)


BAD_INPUT = [
    (["--set", "body.M=-2"], ["body.M", "-2", ">= 0.001"]),
    (["--set", "sim.dt=0"], ["sim.dt"]),
    (["--set", "elastic.phi0=2"], ["elastic.phi0", "1.5708"]),
    (["--set", "body.weight=3"], ["unknown key", "body.weight"]),
    (["--gravity", "moon-ish"], ["gravity", "moon-ish"]),
    (["--preset", "flying"], ["preset", "flying"]),
    (["--motor", "steam"], ["motor.model", "steam"]),
    (["--out", "x.txt"], ["--out", ".nc or .csv"]),
]


def _one_line_naming(status, stdout, stderr, words):
    assert status == 2
    assert "Traceback" not in stderr + stdout
    msg = stderr.strip()
    assert len(msg.splitlines()) == 1, msg
    for w in words:
        assert w in msg


def test_bad_input_exits_2_with_one_line_from_a_real_process():
    args, words = BAD_INPUT[0]
    p = bimodal("simulate", *args, check=False)
    _one_line_naming(p.returncode, p.stdout, p.stderr, words)


@pytest.mark.parametrize("args,words", BAD_INPUT)
def test_bad_input_exits_2_with_one_line(args, words):
    # the console script's main() in this process: the same status and stderr as the
    # process above (a subprocess per row cost a second each, issue 21)
    _one_line_naming(*run_main(["simulate", *args]), words)


def test_animate_command(tmp_path):
    f = tmp_path / "run.nc"
    bimodal("simulate", "--preset", "hopping", "--duration", "0.4", "--out", str(f))
    gif = tmp_path / "a.gif"
    bimodal("animate", str(f), "--out", str(gif), "--speed", "2")
    import imageio.v2 as iio

    frames = iio.mimread(gif)
    assert len(frames) == 7  # 0.4 s at 2x speed and 30 fps, plus the first frame
    assert frames[0].shape[0] % 16 == 0 and frames[0].shape[1] % 16 == 0
