"""bimodal reproduce: figures, claims and a report that a real browser renders."""

import html
import json
import os
import re
import shutil
import subprocess

import pytest

from bimodal.apps.reproduce import STEPS, reproduce

CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update",
                  "--disable-sync"]


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    return out, reproduce(out, quick=True, only=["fig10", "fig12", "fig15", "eq25"])


def test_figures_and_claims_are_written(quick_run):
    out, summary = quick_run
    names = {p.stem for p in summary["figures"]}
    assert names == {"fig10_tip_height_microhop", "fig12_hop_snapshots",
                     "fig15_hop_velocity_angle"}
    for p in summary["figures"]:
        assert p.stat().st_size > 5000 and p.with_suffix(".svg").exists()
    claims = json.loads((out / "claims.json").read_text())
    assert claims == summary["claims"]
    by = {c["statement"]: c for c in claims}
    assert by["normal damping from R_ey = 0.296"]["passed"]
    # a failed claim is reported as failed, not hidden
    assert any(not c["passed"] for c in claims)


def test_report_table_lists_every_claim(quick_run):
    out, summary = quick_run
    page = (out / "report.html").read_text()
    assert page.count("<tr><td>") == len(summary["claims"])
    assert "docs/model.md" in page
    assert len(re.findall(r'src="data:image/png;base64,', page)) == 3


def test_report_renders_in_headless_chromium(quick_run, tmp_path):
    out, summary = quick_run
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    if browser is None:
        if os.environ.get("CI"):
            pytest.fail("chromium is not installed; on Debian or Ubuntu 'apt-get install"
                        " chromium' (.ci/run does this)")
        pytest.skip("chromium is not installed; on Debian or Ubuntu 'apt-get install chromium'"
                    " (.ci/run does this), or put chromium on PATH")
    proc = subprocess.run(
        [browser, *CHROMIUM_FLAGS, f"--user-data-dir={tmp_path / 'profile'}",
         "--virtual-time-budget=10000", "--dump-dom", (out / "report.html").as_uri()],
        capture_output=True, text=True, timeout=120)
    dom = proc.stdout
    body = re.search(r"<body([^>]*)>", dom)
    assert body, proc.stderr[-2000:]
    attrs = dict(re.findall(r'([\w-]+)="([^"]*)"', body.group(1)))
    assert attrs["data-images"] == "3"
    assert attrs["data-images-loaded"] == "3"
    assert attrs["data-claim-rows"] == str(len(summary["claims"]))


def test_unknown_step_is_refused(tmp_path):
    from bimodal.model.params import ConfigError

    with pytest.raises(ConfigError, match="fig99"):
        reproduce(tmp_path, only=["fig99"])
    assert set(STEPS) >= {"fig8", "fig9", "fig10", "fig11", "fig12", "fig15", "fig16", "fig17"}


def test_config_and_overrides_go_over_every_preset(tmp_path):
    from bimodal.model.params import ConfigError, damping_from_restitution, hopping_preset

    summary = reproduce(tmp_path / "a", only=["eq25"], overrides=["ground.R_ey=0.5"])
    (c,) = summary["claims"]
    d = damping_from_restitution(0.5, hopping_preset().body.M, hopping_preset().ground.k_y)
    assert c["ours"] == f"{d:.1f} N s/m" and not c["passed"]
    (tmp_path / "g.toml").write_text("[ground]\nR_ey = 0.5\n")
    assert reproduce(tmp_path / "b", only=["eq25"], config=tmp_path / "g.toml")["claims"] == [c]
    # a bad value is one line naming the field, before the output folder exists
    with pytest.raises(ConfigError, match=r"ground.k_x = -1.0 is out of range"):
        reproduce(tmp_path / "c", only=["eq25"], overrides=["ground.k_x=-1"])
    assert not (tmp_path / "c").exists()


def test_claims_table_is_the_one_reproduce_checks(quick_run):
    from bimodal.analysis.paper import CLAIMS
    _out, summary = quick_run
    by_statement = {c.statement: c for c in CLAIMS.values()}
    for claim in summary["claims"]:
        paper = by_statement[claim["statement"]]
        assert claim["tolerance"] == paper.band and claim["paper"] == paper.paper


def test_claim_bands_open_and_closed():
    from bimodal.analysis.paper import CLAIMS
    assert CLAIMS["velocity_positive"].holds(0.1) and not CLAIMS["velocity_positive"].holds(0.0)
    assert CLAIMS["hop_angle"].holds(77.3) and not CLAIMS["hop_angle"].holds(74.8)
    assert not CLAIMS["hop_angle"].holds(float("nan"))
    assert CLAIMS["hop_angle"].band == "74.904-79.696 deg"


NEW_MAP_CLAIMS = ("map_regions_connected", "map_interior_agreement",
                  "map_hopping_above_vibration", "exp_crawling_not_rising",
                  "exp_crawling_at_0.37N", "exp_micro_hopping_at_5.86_9.16N")


def test_fig17_reports_the_region_claims_and_draws_fig17a(tmp_path, monkeypatch):
    """The map's region claims (issue 26) reach claims.json and the report, marked simulation
    or experiment, and Fig. 17(a) is drawn beside the map. A 2 x 2 map and 2 phases (the
    25 conditions from 1 phase in quick) keep it to a few seconds."""
    from bimodal.analysis.paper import CLAIMS
    from bimodal.apps.reproduce import steps

    monkeypatch.setattr(steps, "QUICK_MAP_GRID", {"force": "0,6", "torque": "0.0015,0.024"})
    summary = reproduce(tmp_path, quick=True, only=["fig17"], phases=2, executor="serial")
    assert {p.stem for p in summary["figures"]} == {
        "fig17b_mode_velocity_map", "fig17c_majority_probability", "fig17a_experiment_grid"}
    assert (tmp_path / "fig17a_grid.nc").exists()
    by = {c["statement"]: c for c in summary["claims"]}
    page = (tmp_path / "report.html").read_text()
    for key in NEW_MAP_CLAIMS:
        c = by[CLAIMS[key].statement]
        assert c["basis"] == CLAIMS[key].basis in ("simulation", "experiment")
        assert c["ours"] and c["tolerance"] == CLAIMS[key].band
        assert html.escape(CLAIMS[key].statement) in page
    assert page.count("(experiment)") == 3 and page.count("(simulation)") >= 3
    from bimodal.sweep import load_map

    grid = load_map(tmp_path / "fig17a_grid.nc")
    assert grid.sizes["force"] == grid.sizes["torque"] == 5 and grid.sizes["member"] == 1


def test_fig17a_is_drawn_alone_and_beside_a_map():
    """plot_experiment_grid on hand-built majority views: alone (one panel) and beside a map."""
    import numpy as np

    from bimodal.analysis import map_claims as mc
    from bimodal.apps.reproduce.steps import plot_experiment_grid

    names = np.array([["crawling"] * 2 + ["rotational-hopping"] * 3] * 5, dtype=object)
    grid = mc.mode_map(names, force=list(mc.EXPERIMENT_FORCES),
                       torque=list(mc.EXPERIMENT_TORQUES), probability=0.75)
    grid = grid.rename(mode_majority="mode").assign(
        velocity=(("force", "torque"), np.linspace(0.0, 0.04, 25).reshape(5, 5),
                  {"units": "m/s"}))
    alone = plot_experiment_grid(grid)
    assert len(alone.axes) == 2                        # the grid and its colour bar
    texts = [t.get_text() for t in alone.axes[0].texts]
    assert texts.count("C") == 2 and texts.count("M") == 4 and texts.count("0.75") == 25
    full = grid.isel(force=[0, 4], torque=[0, 4])
    assert len(plot_experiment_grid(grid, full).axes) == 3


@pytest.mark.parametrize("item", ["command.F_Md=1", "command.T_Md=0.05", "environment.gravity=2e-3",
                                  "sim.duration=3", "motor.theta_M0=1", "motor.model=pid"])
def test_a_condition_the_figures_set_is_refused(tmp_path, item):
    # it was overwritten in some figures and changed others under their printed conditions
    # (--set command.F_Md=1 ran every vibration figure at 1 N labelled 0.219 N)
    from bimodal.model.params import ConfigError

    key = item.split("=")[0]
    with pytest.raises(ConfigError, match=rf"--set {item}: {key} is a condition the figures"):
        reproduce(tmp_path / "x", only=["eq25"], overrides=[item])
    # a file that changes one (a config dump of the other preset) says which key it is
    (tmp_path / "c.toml").write_text(f"[{key.split('.')[0]}]\n{item.split('.')[1]}\n"
                                     .replace("=pid", '="pid"'))
    with pytest.raises(ConfigError, match=r"--config sets \S+ = .*the preset's is"):
        reproduce(tmp_path / "x", only=["eq25"], config=tmp_path / "c.toml")
    assert not (tmp_path / "x").exists()


def test_the_robot_and_ground_stay_the_users(tmp_path):
    from bimodal.apps.reproduce import check_figure_keys
    from bimodal.model.params import hopping_preset, vibration_preset

    over = {"elastic.friction": "coulomb", "elastic.rod": "extensible", "sim.dt": 5e-5,
            "ground.k_x": 5000.0, "terrain.kind": "slope", "terrain.slope_deg": 3.0}
    check_figure_keys(vibration_preset().replace(**over), hopping_preset().replace(**over),
                      "--set")
