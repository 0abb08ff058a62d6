"""Plate inclination for a planar microgravity (Sec. 2.2): g = G sin(angle)."""

import math

import pytest
from typer.testing import CliRunner

from bimodal.cli.app import app
from bimodal.lab.testbed import (
    angle_tolerance,
    gravity_for_inclination,
    inclination_for_gravity,
    plate_setting,
    sig4,
)
from bimodal.model.gravity import SMALL_BODIES
from bimodal.model.params import ConfigError

runner = CliRunner()


def test_inclination_of_the_paper_gravity():
    a = inclination_for_gravity(1.25e-3)
    assert sig4(math.degrees(a)) == "0.07162"
    assert gravity_for_inclination(a) == pytest.approx(1.25e-3, rel=1e-12)


def test_tolerance_band_is_five_percent_of_g():
    lo, hi = angle_tolerance(1.25e-3, 0.05)
    assert math.sin(lo) == pytest.approx(0.95 * 1.25e-3, rel=1e-12)
    assert math.sin(hi) == pytest.approx(1.05 * 1.25e-3, rel=1e-12)
    assert lo < inclination_for_gravity(1.25e-3) < hi


def test_cross_slope_for_1e_5_g():
    s = plate_setting(1.25e-3)
    assert math.sin(s.angle_x) == pytest.approx(1e-5, rel=1e-12)
    assert s.rise_x == pytest.approx(1e-5, rel=1e-9)         # 10 um over the 1 m plate
    assert s.rise == pytest.approx(1.25e-3, rel=1e-6)         # 1.25 mm over 1 m
    assert s.normal_gravity == pytest.approx(1.0, abs=1e-6)


def test_small_body_presets_are_accepted_by_name():
    s = plate_setting("Ryugu")
    assert s.gravity == SMALL_BODIES["ryugu"]
    # Ryugu's surface gravity is about 1.5e-4 m/s^2 (Watanabe et al. 2019)
    assert 1.3e-5 < s.gravity < 1.7e-5
    assert plate_setting("bennu").gravity < plate_setting("67p").gravity


@pytest.mark.parametrize("bad", [1.5, -1e-3, "moon", math.nan])
def test_impossible_gravity_is_a_config_error(bad):
    with pytest.raises(ConfigError):
        plate_setting(bad)


def test_cli_gravity_to_angle():
    r = runner.invoke(app, ["testbed", "--gravity", "1.25e-3"])
    assert r.exit_code == 0, r.output
    assert "0.07162 deg" in r.output
    assert "0.06804 to 0.07520 deg" in r.output
    assert "0.0005730 deg" in r.output


def test_cli_angle_to_gravity_and_tolerance_check():
    r = runner.invoke(app, ["testbed", "--angle", "0.07162"])
    assert r.exit_code == 0, r.output
    assert "g = 0.00125 G" in r.output
    r = runner.invoke(app, ["testbed", "--gravity", "1.25e-3", "--angle", "0.08"])
    assert "OUTSIDE" in r.output


def test_cli_body_name_and_bad_input():
    # the default cross slope is levelled to 1 % of a small body's gravity: no warning about
    # the command's own default (issue 23, item 8); an explicit 1e-5 G is > 10 % of g: warned
    r = runner.invoke(app, ["testbed", "--gravity", "itokawa"])
    assert r.exit_code == 0 and "warning" not in r.output, r.output
    assert "8.77e-08 G along +X" in r.output
    r = runner.invoke(app, ["testbed", "--gravity", "itokawa", "--gravity-x", "1e-5"])
    assert r.exit_code == 0 and "warning" in r.output
    r = runner.invoke(app, ["testbed", "--gravity", "moon"])
    assert r.exit_code == 2
    assert "moon" in r.output
