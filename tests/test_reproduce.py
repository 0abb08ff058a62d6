"""bimodal reproduce: figures, claims and a report that a real browser renders."""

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
