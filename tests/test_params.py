import math

import pytest

from bimodal.model.config_io import apply_overrides, from_toml, load_config, save_config, to_toml
from bimodal.model.params import (
    Config,
    ConfigError,
    damping_from_restitution,
    hopping_preset,
    preset,
    vibration_preset,
)


def test_defaults_are_table_1_and_2():
    c = Config()
    assert (c.body.M, c.body.I) == (4.32, 0.0154)
    assert (c.motor.m_e, c.motor.J_M, c.motor.r_e) == (0.634, 2.75e-4, 2.16e-3)
    assert (c.motor.K_T, c.motor.R_M) == (0.0195, 0.165)
    e = c.elastic
    assert (e.mu_s, e.mu_d, e.k1, e.d1, e.k2, e.d2, e.h0) == (0.54, 0.19, 7.2e-3, 7.2e-7,
                                                                1.2e-3, 1.2e-7, 0.02)
    assert e.phi0 == pytest.approx(math.radians(70.0))
    g = c.ground
    assert (g.k_y, g.mu_es, g.mu_ed) == (1e4, 0.7, 0.3)
    # k_x and d_x: Table 2 assumes 5e3 N/m and 0.5 N s/m; the presets carry the identified
    # corner (docs/identification.md), which stays inside the search's physical bounds
    assert 0.25 <= g.k_x / g.k_y <= 1.0
    assert 0.0 <= g.d_x <= 2 * math.sqrt(c.body.M * g.k_x)


def test_eq25_damping_from_restitution():
    assert damping_from_restitution(0.296, 4.32, 1e4) == pytest.approx(150.2, abs=0.05)
    assert Config().d_y == pytest.approx(150.2, abs=0.05)
    assert Config().replace(**{"ground.d_y": 120.0}).d_y == 120.0


def test_presets_set_force_the_papers_way():
    for F in (0.092, 0.164, 0.219):
        c = vibration_preset(F)
        assert c.F_Md == pytest.approx(F, rel=1e-12)
        assert c.command.omega_Md == pytest.approx(4 * math.pi)
        assert c.motor.r_e == 2.16e-3  # force set through the eccentric mass
    h = hopping_preset()
    assert h.F_Md == pytest.approx(14.31, rel=1e-12)
    assert h.motor.J_M == 2.51e-4 and h.motor.r_e == 1e-3
    h2 = h.with_force(5.0)
    assert h2.motor.m_e == h.motor.m_e and h2.F_Md == pytest.approx(5.0)
    assert preset("vibration").F_Md == pytest.approx(0.219)


def test_derived_values_are_properties():
    c = vibration_preset(0.219)
    assert c.ramp_time == pytest.approx(2.75e-4 * 4 * math.pi / 0.002)
    c2 = c.replace(**{"command.T_Md": 0.004})
    assert c2.ramp_time == pytest.approx(c.ramp_time / 2)
    assert c.replace(**{"command.T_Md": 0.0}).ramp_time == 0.0
    assert c.environment.g == pytest.approx(1.25e-3 * 9.80665)


@pytest.mark.parametrize("key,value,words", [
    ("body.M", -1.0, ["body.M", "-1.0", ">= 0.001"]),
    ("body.M", 0.0, ["body.M", ">= 0.001"]),
    ("body.I", float("nan"), ["body.I", "nan"]),
    ("elastic.phi0", 1.6, ["elastic.phi0", "1.6", "< 1.5708"]),
    ("elastic.phi0", 0.0, ["elastic.phi0", "> 0"]),
    ("sim.dt", 0.0, ["sim.dt", ">= 1e-07"]),
    ("sim.dt", -1e-4, ["sim.dt"]),
    ("body.M", "heavy", ["body.M", "wrong type"]),
    ("body.M", True, ["body.M", "wrong type"]),
    ("motor.model", "magic", ["motor.model", "ideal", "pid"]),
    ("body.mass", 1.0, ["unknown key", "body.mass"]),
    ("nothing.M", 1.0, ["unknown key", "nothing.M"]),
    ("elastic.roots", [[0.1]], ["elastic.roots"]),
])
def test_bad_values_name_field_value_and_range(key, value, words):
    with pytest.raises(ConfigError) as exc:
        Config().replace(**{key: value})
    msg = str(exc.value)
    assert "\n" not in msg
    for w in words:
        assert w in msg
    assert isinstance(exc.value, ValueError)


def test_toml_round_trip(tmp_path):
    c = hopping_preset().replace(**{"elastic.roots": [[0.06, -0.07], [-0.06, -0.07], [0, -0.07]],
                                    "motor.model": "pid"})
    p = tmp_path / "c.toml"
    save_config(c, p)
    assert load_config(p) == c
    assert from_toml(to_toml(c)) == c


def test_overrides_and_unknown_section(tmp_path):
    c = apply_overrides(Config(), ["body.M=4.0", "motor.model=\"pid\"", "motor.model=ideal",
                                   "command.F_Md=0.1"])
    assert c.body.M == 4.0 and c.motor.model == "ideal"
    assert c.F_Md == pytest.approx(0.1)
    p = tmp_path / "bad.toml"
    p.write_text("[bodyy]\nM = 1\n")
    with pytest.raises(ConfigError, match="unknown section 'bodyy'"):
        load_config(p)
    with pytest.raises(ConfigError, match=r"section\.key=value"):
        apply_overrides(Config(), ["body.M"])
