"""Sweep grid syntax, cell configs and the adaptive duration (no simulation runs here)."""

import math

import pytest

from bimodal.model.gravity import SMALL_BODIES
from bimodal.model.params import ConfigError, hopping_preset, vibration_preset
from bimodal.sweep import DurationPolicy, Grid, apply_assignments, cell_duration
from bimodal.sweep.grid import make_axis, parse_range


def test_inclusive_ranges_give_the_fig17_axes():
    force = parse_range("0:10:0.5")
    torque = parse_range("0:0.03:0.0015")
    assert len(force) == 21 and force[0] == 0.0 and force[-1] == 10.0
    assert len(torque) == 21 and torque[-1] == 0.03
    # values are start + i*step rounded to 12 digits, not float noise
    assert torque[3] == 0.0045 and torque[7] == 0.0105
    assert parse_range("1:0:-0.5") == [1.0, 0.5, 0.0]
    assert parse_range("2:2:1") == [2.0]
    assert parse_range("0:1:0.3") == [0.0, 0.3, 0.6, 0.9]  # stop off the grid: not added


def test_lists_short_names_and_dotted_keys():
    g = Grid.from_options(["gravity=7.5e-4,1e-3,1.25e-3", "torque=0,0.0015:0.003:0.0015",
                           "elastic.phi0=1.0,1.2", "motor.model=ideal,pid"])
    assert g.names == ("gravity", "torque", "elastic.phi0", "motor.model")
    assert [a.key for a in g.axes] == ["environment.gravity", "command.T_Md", "elastic.phi0",
                                       "motor.model"]
    assert g.axes[0].values == (7.5e-4, 1e-3, 1.25e-3)
    assert g.axes[1].values == (0.0, 0.0015, 0.003)
    assert g.axes[3].values == ("ideal", "pid")
    assert g.shape == (3, 3, 2, 2) and g.n_cells == 36
    assert g.axes[1].units == "N m" and g.axes[0].units == "G"
    # a dotted key that has a short name gives the same dimension
    assert make_axis("command.T_Md", [0.001]).name == "torque"
    assert make_axis("gravity", "ryugu").values == (SMALL_BODIES["ryugu"],)


def test_cell_numbering_is_c_order():
    g = Grid.from_mapping({"force": [1.0, 2.0], "torque": [0.0, 0.01, 0.02]})
    idx = list(g.indices())
    assert [g.flat(i) for i in idx] == list(range(6))
    assert g.assignments((1, 2)) == (("command.F_Md", 2.0), ("command.T_Md", 0.02))


@pytest.mark.parametrize("spec, words", [
    (["force=0:10"], "start:stop:step"),
    (["force=0:10:-1"], "towards stop"),
    (["force=a:b:c"], "numbers"),
    (["bogus=1"], "not known"),
    (["body.wingspan=1"], "body has"),
    (["force=1,1"], "repeats"),
    (["force=1", "command.F_Md=2"], "twice"),
    (["elastic.roots=[[0,0]]"], "scalar"),
    (["sim.duration=1,2"], "--duration"),
    (["torque"], "NAME="),
    (["torque=x,y"], "not a finite number"),
    (["motor.model=3"], "not a string"),
])
def test_bad_grids_are_refused_with_a_clear_message(spec, words):
    with pytest.raises(ConfigError, match=words):
        Grid.from_options(spec)


def test_force_is_applied_last_through_force_via():
    base = hopping_preset()  # force via omega_Md
    cfg = apply_assignments(base, [("command.F_Md", 2.0), ("motor.m_e", 1.0)])
    assert cfg.motor.m_e == 1.0 and cfg.F_Md == pytest.approx(2.0, rel=1e-12)
    vib = apply_assignments(vibration_preset(), [("command.F_Md", 0.1)])  # via m_e
    assert vib.F_Md == pytest.approx(0.1, rel=1e-12)
    with pytest.raises(ConfigError):
        apply_assignments(vibration_preset(), [("command.F_Md", 0.0)])


def test_duration_covers_ramp_settle_and_window_up_to_the_cap():
    base = hopping_preset().replace(**{"sim.settle_time": 0.5, "command.t_start": 0.25})
    pol = DurationPolicy(cap=60.0, window_min=1.0, window_periods=10.0)
    slow = apply_assignments(base, [("command.F_Md", 10.0), ("command.T_Md", 0.0015)])
    ramp = slow.motor.J_M * slow.command.omega_Md / 0.0015
    assert slow.ramp_time == pytest.approx(ramp) and ramp > 20.0
    d, capped = cell_duration(slow, pol)
    assert d == pytest.approx(0.25 + ramp + 0.5 + 1.0) and not capped  # 10 periods < 1 s
    assert cell_duration(slow, DurationPolicy(cap=10.0)) == (10.0, True)
    # T_Md = 0: the motor turns at omega_Md from the start, no ramp
    fast = apply_assignments(base, [("command.F_Md", 0.5), ("command.T_Md", 0.0)])
    period = 2 * math.pi / fast.command.omega_Md
    d, _ = cell_duration(fast, pol)
    assert d == pytest.approx(0.25 + 0.5 + max(1.0, 10 * period))
    # motor at rest (F_Md = 0 through omega_Md): the minimum window
    still = apply_assignments(base, [("command.F_Md", 0.0)])
    assert cell_duration(still, pol)[0] == pytest.approx(0.25 + 0.5 + 1.0)
    assert cell_duration(slow, DurationPolicy(fixed=2.0)) == (2.0, False)
    with pytest.raises(ConfigError):
        DurationPolicy(cap=0.0)


def test_a_cell_sets_its_values_together_and_check_cells_returns_what_it_built():
    from bimodal.sweep.grid import check_cells

    base = hopping_preset()   # mu_es 0.7, mu_ed 0.3: a cell lowers both, valid only together
    pairs = [("ground.mu_es", 0.2), ("ground.mu_ed", 0.1), ("command.F_Md", 4.0)]
    cfg = apply_assignments(base, pairs)
    assert (cfg.ground.mu_es, cfg.ground.mu_ed) == (0.2, 0.1)
    assert cfg == base.replace(**{"ground.mu_es": 0.2, "ground.mu_ed": 0.1}).with_force(4.0)
    # one axis alone over the other's bound is still refused, naming the axis and value
    with pytest.raises(ConfigError, match=r"ground\.mu_ed"):
        apply_assignments(base, [("ground.mu_ed", 0.9)])
    # a terrain axis on flat ground switches the kind; an explicit kind axis wins
    assert apply_assignments(base, [("terrain.rms", 1e-3)]).terrain.kind == "rough"
    assert apply_assignments(base, [("terrain.kind", "slope"),
                                    ("terrain.rms", 1e-3)]).terrain.kind == "slope"
    g = Grid.from_mapping({"ground.mu_es": [0.5, 0.7], "ground.mu_ed": [0.1, 0.2]})
    built = check_cells(base, g)
    assert sorted(built) == list(range(4))
    assert all(built[g.flat(i)] == apply_assignments(base, g.assignments(i))
               for i in g.indices())
