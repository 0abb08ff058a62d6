"""bimodal view: the self-contained run and map pages, checked in headless Chromium."""

import html
import json
import math
import re
import subprocess
from pathlib import Path

import imageio.v2 as imageio
import numpy as np
import pytest
from typer.testing import CliRunner

from bimodal.apps.viewer import map_payload, page, run_payload, write_view
from bimodal.cli.app import app
from bimodal.model.params import hopping_preset
from bimodal.simulation import simulate
from bimodal.simulation.result import load_result
from bimodal.sweep import load_map, save_map, sweep
from conftest import CHROMIUM_FLAGS


@pytest.fixture(scope="module")
def run_file(tmp_path_factory, vib):
    p = tmp_path_factory.mktemp("view") / "run.nc"
    simulate(vib.replace(**{"sim.duration": 4.0})).save(p)
    return p


@pytest.fixture(scope="module")
def map_file(tmp_path_factory):
    # gravity given unsorted and with a body name, as in the issue
    p = tmp_path_factory.mktemp("view") / "map.nc"
    base = hopping_preset().replace(**{"sim.dt": 2e-4})
    ds = sweep(base, {"gravity": "7.5e-4,1.25e-3,ryugu", "force": [2.0, 10.0],
                      "torque": [0.015, 0.0]}, "serial", duration=0.3)
    save_map(ds, p)
    return p


def selfcheck(browser, page_path, tmp_path, fragment="", window="1280,800"):
    proc = subprocess.run(
        [browser, *CHROMIUM_FLAGS, f"--user-data-dir={tmp_path / 'profile'}",
         "--virtual-time-budget=10000", f"--window-size={window}", "--hide-scrollbars",
         "--dump-dom", page_path.as_uri() + fragment],
        capture_output=True, text=True, timeout=120)
    m = re.search(r'<pre id="selfcheck" data-status="(\w+)"[^>]*>(.*?)</pre>', proc.stdout, re.S)
    assert m, proc.stderr[-2000:]
    report = json.loads(html.unescape(m.group(2)))
    assert report["status"] == m.group(1)
    return report


def test_run_page_passes_its_self_check_in_chromium(run_file, chromium, tmp_path):
    out = write_view(run_file, tmp_path / "run.html")
    rep = selfcheck(chromium, out, tmp_path)
    failed = [c for c in rep["checks"] if not c["ok"]]
    assert rep["status"] == "pass", failed or rep
    names = {c["name"] for c in rep["checks"]}
    assert {"scene drawn", "six panels drawn", "slider moves the frame",
            "cursor follows the slider", "clicking a panel seeks",
            "play advances at the chosen speed", "scale bar"} <= names
    # what the page shows is the run's data, not something else
    r = load_result(run_file)
    info = rep["info"]
    assert info["n"] == len(r.time) and info["rods"] == r.n_rods
    assert info["t_end"] == pytest.approx(r.time[-1])
    assert info["x_end"] == pytest.approx(r["x"].values[-1], rel=1e-6)
    m = r.metrics()
    assert info["mode"] == m.mode
    assert float(info["velocity_text"].split()[0]) == pytest.approx(m.velocity_x * 1e3, rel=1e-3)
    assert info["panels"] == ["x", "y", "theta", "tip_y", "N", "omega_M"]


def test_run_page_screenshot(run_file, chromium, tmp_path):
    out = write_view(run_file, tmp_path / "run.html")
    shot = tmp_path / "shot.png"
    subprocess.run([chromium, *CHROMIUM_FLAGS, f"--user-data-dir={tmp_path / 'profile'}",
                    "--virtual-time-budget=10000", "--window-size=1300,900", "--hide-scrollbars",
                    f"--screenshot={shot}", out.as_uri() + "#t=2.5"],
                   capture_output=True, timeout=120, check=True)
    img = imageio.imread(shot)
    assert img.shape[:2] == (900, 1300)
    # the scene's body fill colour (225, 232, 242) is on screen: the canvas was drawn
    body = np.all(np.abs(img[..., :3].astype(int) - (225, 232, 242)) <= 2, axis=-1)
    assert body.sum() > 5000


@pytest.fixture(scope="module")
def hop_run(tmp_path_factory):
    """A rotational hop that lands within the run: at 4e-3 G (the rods still carry the
    robot) it lifts off at about 0.7 s and lands at about 3.2 s."""
    p = tmp_path_factory.mktemp("view") / "hop.nc"
    cfg = hopping_preset().replace(**{"environment.gravity": 4e-3, "sim.duration": 4.0})
    r = simulate(cfg)
    r.save(p)
    hop = r.metrics().hop
    assert hop is not None and hop["landing_time"] is not None, hop
    t0 = cfg.command.t_start
    return p, {"lift-off": hop["time"] + t0,
               "mid-flight": t0 + 0.5 * (hop["time"] + hop["landing_time"]),
               "landing": hop["landing_time"] + t0}


def _overlaps(a, b):
    return a["x"] < b["x"] + b["w"] and b["x"] < a["x"] + a["w"] and \
        a["y"] < b["y"] + b["h"] and b["y"] < a["y"] + a["h"]


BODY_FILL = (225, 232, 242)


@pytest.mark.parametrize("moment", ["lift-off", "mid-flight", "landing"])
def test_the_robot_is_unobstructed_at_a_hops_moments(hop_run, moment, chromium, tmp_path):
    path, times = hop_run
    t = times[moment]
    out = write_view(path, tmp_path / "hop.html")
    rep = selfcheck(chromium, out, tmp_path, f"#t={t:.4f}")
    failed = [c for c in rep["checks"] if not c["ok"]]
    assert rep["status"] == "pass", failed or rep
    lay = rep["info"]["layout"]  # the page's own geometry of the frame it opened at
    assert lay["t"] == pytest.approx(t, abs=1.5e-3) and lay["follow"] and lay["zoom"] == 1
    robot, cw, ch = lay["robot"], lay["canvas"]["w"], lay["canvas"]["h"]
    assert robot["x"] >= 0 and robot["y"] >= 0, robot
    assert robot["x"] + robot["w"] <= cw and robot["y"] + robot["h"] <= ch, robot
    assert lay["readout"] is not None and len(lay["insets"]) == 2 and not lay["insets_hidden"]
    for box in [lay["readout"], *lay["insets"]]:
        assert not _overlaps(robot, box), (moment, robot, box)
        if lay["forces"]:
            assert not _overlaps(lay["forces"], box), (moment, lay["forces"], box)
    # the screenshot (the same window size) agrees with the geometry: the body's fill is
    # inside the robot's box and nowhere else (not under an inset or the readout)
    shot = tmp_path / f"{moment}.png"
    subprocess.run([chromium, *CHROMIUM_FLAGS, f"--user-data-dir={tmp_path / 'profile'}",
                    "--virtual-time-budget=10000", "--window-size=1280,800", "--hide-scrollbars",
                    f"--screenshot={shot}", out.as_uri() + f"#t={t:.4f}"],
                   capture_output=True, timeout=120, check=True)
    img = imageio.imread(shot)[..., :3].astype(int)
    ox, oy = round(lay["canvas"]["page_x"]), round(lay["canvas"]["page_y"])
    canvas = img[oy:oy + ch, ox:ox + cw]
    body = np.all(np.abs(canvas - BODY_FILL) <= 2, axis=-1)
    ys, xs = np.nonzero(body)
    assert len(xs) > 2000, len(xs)
    assert xs.min() >= robot["x"] - 2 and xs.max() <= robot["x"] + robot["w"] + 2
    assert ys.min() >= robot["y"] - 2 and ys.max() <= robot["y"] + robot["h"] + 2


def test_map_page_sorts_axes_and_a_click_shows_the_cell(map_file, chromium, tmp_path):
    out = write_view(map_file, tmp_path / "map.html")
    rep = selfcheck(chromium, out, tmp_path)
    assert rep["status"] == "pass", rep
    info = rep["info"]
    ds = load_map(map_file)
    assert info["cells"] == ds["velocity"].size
    assert info["x_axis"] == "force" and info["y_axis"] == "torque"
    order = next(c for c in rep["checks"] if c["name"] == "axes in increasing order")["detail"]
    assert order.startswith("ryugu (") and order.index("0.00075") < order.index("0.00125")
    # the clicked cell (C order over gravity, force, torque) shows that cell's numbers
    flat = info["clicked"]
    idx = np.unravel_index(flat, ds["velocity"].shape)
    v = float(ds["velocity"].values[idx]) * 1e3
    assert float(info["clicked_velocity_text"]) == pytest.approx(v, rel=1e-4)
    assert info["clicked_mode"] == str(map_payload(ds)["mode"][flat])
    # the first facet shown is the smallest gravity (ryugu), so the clicked cell is there
    assert ds["gravity"].values[idx[0]] == ds["gravity"].values.min()


def test_a_broken_page_reports_failure(run_file, chromium, tmp_path):
    payload = run_payload(load_result(run_file))
    payload["n"] += 1  # the page must notice that the data do not match their header
    out = tmp_path / "broken.html"
    out.write_text(page(payload, "broken"))
    rep = selfcheck(chromium, out, tmp_path)
    assert rep["status"] == "fail"
    assert not next(c for c in rep["checks"] if c["name"] == "data decoded")["ok"]


def test_page_is_self_contained(run_file, map_file, tmp_path):
    for src in (run_file, map_file):
        text = write_view(src, tmp_path / f"{src.stem}.html").read_text()
        assert not re.search(r'(src|href)\s*=\s*"(https?:)?//', text)
        assert "fetch(" not in text and "XMLHttpRequest" not in text
        assert text.count("<script") == 2  # the data and the code, both inline


def test_long_runs_are_decimated_but_span_the_whole_run(run_file):
    r = load_result(run_file)
    p = run_payload(r, max_samples=500)
    assert p["n"] <= 501 and p["n_full"] == len(r.time)
    t = np.frombuffer(__import__("base64").b64decode(p["series"]["t"]), "<f4")
    assert t[0] == 0.0 and t[-1] == pytest.approx(r.time[-1]) and math.isclose(len(t), p["n"])


def test_view_command(run_file, tmp_path):
    runner = CliRunner()
    res = runner.invoke(app, ["view", str(run_file), "--out", str(tmp_path / "v.html")])
    assert res.exit_code == 0, res.output
    assert "saved" in res.output and (tmp_path / "v.html").stat().st_size > 10_000
    res = runner.invoke(app, ["view", str(tmp_path / "missing.nc")])
    assert res.exit_code == 2 and "missing.nc" in res.output and "does not exist" in res.output
    res = runner.invoke(app, ["view", str(run_file), "--out", str(tmp_path / "v.png")])
    assert res.exit_code == 2 and ".html" in res.output


def test_view_explains_a_csv_that_is_not_a_saved_run(tmp_path):
    f = tmp_path / "mocap.csv"
    f.write_text("time,x,y,theta\n0,0,0.07,0\n0.1,0,0.07,0\n")
    res = CliRunner().invoke(app, ["view", str(f)])
    assert res.exit_code == 2 and "not a run saved by bimodal" in res.output
    assert "load_mocap" in res.output


def test_ensemble_map_opens_with_majority_mode_and_member_spread(chromium, tmp_path):
    base = hopping_preset().replace(**{"sim.dt": 2e-4})
    ds = sweep(base, {"force": [2.0, 10.0], "torque": [0.015]}, "serial", duration=0.3,
               phases=2)
    save_map(ds, tmp_path / "ens.nc")
    payload = map_payload(load_map(tmp_path / "ens.nc"))
    assert payload["members"] == 2 and payload["dims"] == ["force", "torque"]
    assert "velocity_sd" in payload["scalars"] and "velocity_mean" not in payload["scalars"]
    assert any(k.startswith("fraction_") for k in payload["scalars"])
    rep = selfcheck(chromium, write_view(tmp_path / "ens.nc"), tmp_path)
    assert rep["status"] == "pass", rep
    cmd = next(c for c in rep["checks"] if c["name"] == "cell command given")["detail"]
    assert "--from-map ens.nc --cell 0,0,0" in cmd  # member 0; the phase index last


def _dom(browser, page_path, tmp_path, fragment):
    return subprocess.run(
        [browser, *CHROMIUM_FLAGS, f"--user-data-dir={tmp_path / 'profile'}",
         "--virtual-time-budget=10000", "--dump-dom", page_path.as_uri() + fragment],
        capture_output=True, text=True, timeout=120, check=True).stdout


def _cell_rows(dom):
    table = re.search(r'<table id="cell-metrics">(.*?)</table>', dom, re.S).group(1)
    return [[html.unescape(c) for c in re.findall(r"<t[hd][^>]*>(.*?)</t[hd]>", row)]
            for row in re.findall(r"<tr[^>]*>(.*?)</tr>", table)]


@pytest.mark.parametrize("phases", [0, 2])
def test_a_cells_table_has_one_row_per_quantity_means_before_sd(phases, chromium, tmp_path):
    base = hopping_preset().replace(**{"sim.dt": 2e-4})
    ds = sweep(base, {"force": [2.0, 10.0], "torque": [0.015, 0.0]}, "serial", duration=0.3,
               phases=phases or None)
    save_map(ds, tmp_path / "m.nc")
    dom = _dom(chromium, write_view(tmp_path / "m.nc"), tmp_path, "#cell=1,0")
    rows = _cell_rows(dom)
    names = [r[0].split(" ")[0] for r in rows if r[0]]
    assert len(names) == len(set(names)), names          # no quantity twice
    assert sum(n in ("F_Md", "T_Md") for n in names) == 2  # the axes, once each
    assert not any(n.endswith("_sd") for n in names)     # the sd is a column, not a row
    order = [n for n in names if not n.startswith("fraction_")]
    assert order.index("velocity") < order.index("velocity_x") < order.index("max_tip_height")
    if phases:
        assert rows[0][1:] == [f"mean of {phases}", "sd"]
        vel = next(r for r in rows if r[0].startswith("velocity "))
        i = {"force": 1, "torque": 0}
        want = ds["velocity"].isel(**i).values
        assert float(vel[1]) == pytest.approx(float(np.mean(want)) * 1e3, rel=1e-4)
        assert float(vel[2]) == pytest.approx(float(np.std(want, ddof=1)) * 1e3, rel=1e-4)
    else:
        assert all(len(r) == 2 for r in rows)
    note = re.search(r'id="velocity-note">(.*?)</p>', dom).group(1)
    assert "velocity_x is the steady mean" in note and "hop_vx" in note


def test_colour_bar_prints_zero_not_round_off(map_file, chromium, tmp_path):
    payload = map_payload(load_map(map_file))
    v = np.frombuffer(__import__("base64").b64decode(payload["scalars"]["velocity"]["data"]),
                      "<f4").copy()
    v[:] = np.linspace(0.0, 2.5e-3, v.size)
    v[0] = -1.71e-17  # -1.71e-14 mm/s: the round-off of a stationary cell
    payload["scalars"]["velocity"]["data"] = __import__("base64").b64encode(v.tobytes()).decode()
    out = tmp_path / "snap.html"
    out.write_text(page(payload, "snap"))
    rep = selfcheck(chromium, out, tmp_path)
    assert rep["status"] == "pass", rep
    assert rep["info"]["colorbar_labels"] == ["0", "2.5"]


def test_the_cell_command_reruns_the_clicked_cell(map_file, chromium, tmp_path):
    import shlex

    rep = selfcheck(chromium, write_view(map_file, tmp_path / "map.html"), tmp_path)
    cmd = next(c for c in rep["checks"] if c["name"] == "cell command given")["detail"]
    ds = load_map(map_file)
    argv = shlex.split(cmd)[1:]
    assert argv[argv.index("--from-map") + 1] == Path(map_file).name
    argv[argv.index("--from-map") + 1] = str(map_file)
    argv[argv.index("--out") + 1] = str(tmp_path / "cell.nc")
    res = CliRunner().invoke(app, [*argv, "--json"])
    assert res.exit_code == 0, res.output
    got = json.loads(res.stdout.strip().splitlines()[-1])
    idx = np.unravel_index(rep["info"]["clicked"], ds["velocity"].shape)
    assert got["mode"] == rep["info"]["clicked_mode"]
    v = got["hop"]["vx"] if got["mode"] == "rotational-hopping" else got["velocity_x"]
    assert v == pytest.approx(float(ds["velocity"].values[idx]), rel=1e-9)


def test_serve_binds_loopback_and_stops_on_ctrl_c(run_file, tmp_path):
    import os
    import signal
    import sys
    import urllib.error
    import urllib.request
    from pathlib import Path

    import bimodal

    env = {**os.environ, "PYTHONPATH": str(Path(bimodal.__file__).resolve().parents[1])}

    def sigint_as_in_a_terminal():
        # a pytest-xdist worker ignores SIGINT and a child inherits that; the CLI keeps an
        # ignored signal ignored (nohup, background jobs), so give the child a terminal's
        signal.signal(signal.SIGINT, signal.SIG_DFL)

    proc = subprocess.Popen([sys.executable, "-m", "bimodal", "view", str(run_file), "--out",
                             str(tmp_path / "v.html"), "--serve"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env,
                            preexec_fn=sigint_as_in_a_terminal)
    try:
        url = None
        for _ in range(5):
            line = proc.stdout.readline()
            if line.startswith("serving "):
                url = line.split()[1]
                break
        assert url and url.startswith("http://127.0.0.1:") and url.endswith("/v.html"), line
        with urllib.request.urlopen(url, timeout=10) as r:
            assert r.status == 200 and b'id="selfcheck"' in r.read()
        (tmp_path / "secret.txt").write_text("not for the browser")
        with pytest.raises(urllib.error.HTTPError, match="404"):
            urllib.request.urlopen(url.rsplit("/", 1)[0] + "/secret.txt", timeout=10)
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=20)
    assert proc.returncode == 0, proc.stderr.read()[-2000:]


def test_the_screenshot_script_reruns(chromium, tmp_path):
    """docs/make_screenshots.py regenerates the README's viewer screenshots (here on its
    small map)."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "docs" / "make_screenshots.py"
    spec = importlib.util.spec_from_file_location("make_screenshots", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    shots = mod.make(tmp_path, quick=True)
    assert [p.name for p in shots] == ["viewer_run.png", "viewer_map.png"]
    assert imageio.imread(shots[0]).shape[:2] == (800, 1280)
    assert imageio.imread(shots[1]).shape[:2] == (900, 1280)


def test_the_readme_screenshot_caption_is_the_runs_lift_off():
    # the caption's lift-off time is what the screenshot's run (make_screenshots.py) gives
    from bimodal import hopping_preset, simulate

    readme = Path(__file__).resolve().parents[1] / "README.md"
    caption = re.search(r"\(lift-off at ([0-9.]+) s\)\]\(docs/img/viewer_run.png\)",
                        readme.read_text())
    assert caption, "the README's run screenshot has no lift-off time in its caption"
    hop = simulate(hopping_preset(0.132).replace(**{"sim.duration": 3.0})).metrics().hop
    assert f"{hop['time']:.3f}" == caption.group(1)


def test_a_measurement_with_unseen_positions_says_so_and_passes_its_check(chromium, tmp_path):
    # issue 22, class 9 (rel4): a measurement keeps NaN where it did not see the robot; the
    # page drew nothing there and its own check counted those frames as "outside"
    from bimodal.model.params import vibration_preset
    from bimodal.simulation.result import SimulationResult

    r = simulate(vibration_preset().replace(**{"sim.duration": 1.0}))
    ds = r.data.copy()
    ds.attrs["source"] = "measurement"
    for v in ("x", "y", "theta", "root_x", "root_y", "tip_x", "tip_y"):
        a = ds[v].values.copy()
        a[100:300] = np.nan
        ds[v] = (ds[v].dims, a, ds[v].attrs)
    SimulationResult(r.config, ds).save(tmp_path / "m.nc")
    out = write_view(tmp_path / "m.nc", tmp_path / "m.html")
    rep = selfcheck(chromium, out, tmp_path, "#t=0.2")
    failed = [c for c in rep["checks"] if not c["ok"]]
    assert rep["status"] == "pass", failed or rep
    cam = next(c for c in rep["checks"] if c["name"] == "camera keeps the robot on the canvas")
    assert "not seen" in cam["detail"], cam


def _payload(page_path: Path) -> dict:
    text = page_path.read_text()
    return json.loads(re.search(r'<script id="payload" type="application/json">(.*?)</script>',
                                text, re.S).group(1))


def test_a_run_or_map_in_memory_gives_the_page_of_its_file(run_file, map_file, tmp_path):
    # write_view(result, "run.html") is what a script reaches for: it needed a file first
    import bimodal
    from bimodal import ConfigError

    r = load_result(run_file)
    (tmp_path / "a").mkdir()
    from_file = _payload(write_view(run_file, tmp_path / "a" / "run.html"))
    assert _payload(bimodal.write_view(r, tmp_path / "run.html")) == from_file
    m = load_map(map_file)
    a, b = _payload(write_view(map_file, tmp_path / "m1.html")), _payload(
        write_view(m, tmp_path / "m2.html"))
    assert a.pop("source") == "map.nc" and "source" not in b   # no file to rerun a cell of
    assert a == b
    with pytest.raises(ConfigError, match="out is needed"):
        write_view(r)
    with pytest.raises(TypeError, match="not NoneType"):
        write_view(None, tmp_path / "x.html")
    with pytest.raises(TypeError, match="save_map: ds must be a sweep map"):
        save_map(None, tmp_path / "x.nc")
    with pytest.raises(ConfigError, match="single run's Dataset, not a sweep map"):
        bimodal.plot_map(r.data)
