"""A pose turned by 2 pi k is the same pose: every angle difference is taken modulo 2 pi.

Eq. 9's chord angle phi = atan2(...) - theta grows without bound as the body turns; a rod
that touched down after the body had turned by more than about 250 deg used to see a
deformation of 2 pi (0.1 J in a rod, a balance off by a joule).
"""

import math

import numpy as np
import pytest

from bimodal import hopping_preset
from bimodal.analysis.energy import energy_budget
from bimodal.core import layout as L
from bimodal.core.integrator import run
from bimodal.core.rod import root_position, tip_force
from bimodal.simulation import simulate
from bimodal.simulation.engine import initial_state, pack

TURNS = [-3, -2, -1, 1, 2, 3]


@pytest.fixture(scope="module")
def hop():
    return hopping_preset().replace(**{"command.T_Md": 0.0526})


@pytest.mark.parametrize("k", TURNS)
def test_rod_force_and_energy_are_periodic_in_theta(hop, k):
    inp = pack(hop)
    rp = inp.rods[0]
    th = 0.3
    rx, ry = hop.rod_roots[0]
    rootx, rooty = root_position(0.0, 0.078, th, rx, ry)
    px = rootx - 0.02 * math.cos(hop.elastic.phi0 + th) + 1e-3   # a bent, stuck rod
    base = tip_force(px, rootx, rooty, th, rp, 0.1, hop.elastic.phi0, 0.0, 1e-4)
    turned = tip_force(px, rootx, rooty, th + 2.0 * math.pi * k, rp, 0.1, hop.elastic.phi0,
                       0.0, 1e-4)
    assert base[6] and turned[6]
    gx, gy, b, _phi1, u, psi2 = base[:6]
    assert u > 1e-6  # the rod is loaded, so the comparison means something
    assert turned[0] == pytest.approx(gx, rel=1e-9, abs=1e-12)
    assert turned[1] == pytest.approx(gy, rel=1e-9, abs=1e-12)
    assert turned[2] == pytest.approx(b, abs=1e-9)
    assert turned[4] == pytest.approx(u, rel=1e-9, abs=1e-15)
    assert math.tan(turned[5]) == pytest.approx(math.tan(psi2), rel=1e-9)


@pytest.mark.parametrize("k", TURNS)
def test_a_turned_robot_moves_as_the_unturned_one(hop, k):
    # the whole core from the resting pose turned by 2 pi k: the same motion, forces and energy
    inp = pack(hop)
    rows = []
    for turns in (0, k):
        q, rs, cs = initial_state(hop, inp)
        q[L.Q_TH] += 2.0 * math.pi * turns
        out = np.zeros((31, L.NO_BASE + L.NOR * inp.rods.shape[0]))
        n, status, _ = run(inp.p, inp.rods, inp.corners, inp.prof, q, rs, cs, 3000, 100, out)
        assert status == L.ST_OK and n == 31
        out[:, L.O_TH] -= 2.0 * math.pi * turns
        rows.append(out)
    a, b = rows
    assert np.abs(a[:, L.O_ENERGY]).max() > 0
    np.testing.assert_allclose(b, a, rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize("dt", [1e-4, 5e-5])
def test_a_hop_that_lands_and_rolls_for_30_s_keeps_its_balance(hop, dt):
    # the whole 30 s, not the preset's stop 2 s after the landing
    r = simulate(hop.replace(**{"sim.duration": 30.0, "sim.dt": dt, "sim.output_dt": 1e-2,
                                "sim.stop_after_landing": "none"}))
    assert float(r.time[-1]) == pytest.approx(30.0)
    th = r["theta"].values
    assert th.min() < -2.0 * math.pi   # it turned over more than once (the case that wrapped)
    # no rod stores more than a few mJ (before: 0.42 J), the balance closes within 1 % of
    # the losses (issue 20's bar; before: +1.26 J against 43 mJ of losses; measured under the
    # printed defaults +0.47 % at dt 1e-4 and +0.38 % at 5e-5)
    assert r["U"].values.max() < 5e-3
    b = energy_budget(r)
    assert abs(b.residual_J) < 0.01 * b.total_loss_J, b


def test_tipped_over_is_taken_modulo_a_turn():
    from bimodal.planning.surrogate import TIP_ANGLE, tipped_over

    assert not tipped_over(0.1) and not tipped_over(0.1 - 2.0 * math.pi)
    assert not tipped_over(4.0 * math.pi - 0.2)
    assert tipped_over(math.pi) and tipped_over(-math.pi / 2 - 6.0 * math.pi)
    got = tipped_over(np.array([TIP_ANGLE * 0.9 + 2 * math.pi, TIP_ANGLE * 1.1 - 2 * math.pi]))
    assert got.tolist() == [False, True]
