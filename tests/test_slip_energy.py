"""A tip slip is booked with the energy it releases (issue 20, defect 2).

The slip of Eq. 17 is quasi-static: at the break from stick a tip can jump most of a
millimetre in one step, and the rod's stored energy falls by far more than the friction
force after the jump times the distance (before: 6.6 of 175 uJ booked in one step of a
10 mm drop, the balance -18.6 % of the losses). The rod is massless, so on a slip step
what the body did on it and it did not store is dissipated (core/energy.py,
``contact_losses``): the joint dampers' part to the rod damping, the rest to the tip's
friction. Motor-off drops of the vibration preset from 1, 10 and 100 mm now close.
"""

import numpy as np
import pytest

from bimodal import vibration_preset
from bimodal.analysis.energy import LOSS_VARS, energy_budget
from bimodal.simulation import simulate

TOL = 0.01  # the 1 % of the losses
HEIGHTS = (1e-3, 1e-2, 1e-1)


def _drop(h, dt=1e-4):
    cfg = vibration_preset(0.219).replace(**{"command.omega_Md": 0.0, "sim.duration": 60.0,
                                             "sim.output_dt": 1e-2, "sim.drop_height": h,
                                             "sim.dt": dt})
    return simulate(cfg)


@pytest.fixture(scope="module")
def drops():
    return {h: _drop(h) for h in HEIGHTS}


def _running_residual(r):
    d = r.data
    losses = sum(d[v].values for v in LOSS_VARS.values())
    e = d["energy"].values
    return e - e[0] + losses - d["drive_work"].values


@pytest.mark.parametrize("h", HEIGHTS, ids=[f"{h * 1e3:g}mm" for h in HEIGHTS])
def test_a_drop_balances_within_1_percent_of_its_losses(drops, h):
    b = energy_budget(drops[h])
    assert b.drive_work_J == 0.0 and b.total_loss_J > 0.0
    assert b.losses["tip_friction"] > 0.0   # the rods slip as the body settles
    assert abs(b.residual_J) <= TOL * b.total_loss_J, b


@pytest.mark.parametrize("h", HEIGHTS, ids=[f"{h * 1e3:g}mm" for h in HEIGHTS])
def test_the_balance_holds_at_every_sample_not_only_at_the_end(drops, h):
    # the break from stick to slip was one step that lost 60 uJ of 79: no sample may
    # carry such a jump
    r = drops[h]
    res = _running_residual(r)
    assert np.abs(res).max() <= TOL * energy_budget(r).total_loss_J


def test_the_residual_shrinks_with_the_step():
    coarse = energy_budget(_drop(1e-2, 1e-4))
    fine = energy_budget(_drop(1e-2, 2.5e-5))
    assert abs(fine.residual_J / fine.total_loss_J) < abs(coarse.residual_J
                                                          / coarse.total_loss_J)
    # and the losses themselves have converged (before: 423 against 471 uJ)
    assert fine.total_loss_J == pytest.approx(coarse.total_loss_J, rel=5e-3)


@pytest.mark.parametrize("h", HEIGHTS, ids=[f"{h * 1e3:g}mm" for h in HEIGHTS])
def test_negative_friction_parts_are_flagged_and_small(drops, h):
    r = drops[h]
    fric = r["tip_friction_loss"].values
    neg = r["tip_friction_negative"].values
    assert np.all(np.diff(fric) >= 0.0)      # friction only dissipates
    assert np.all(np.diff(neg) <= 0.0)       # the flagged parts are kept, not booked
    assert -neg[-1] <= 0.01 * fric[-1]
