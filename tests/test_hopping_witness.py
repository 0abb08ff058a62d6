"""The failing-column search for ``map_hopping_above_vibration`` (bimodal.lab.hopping_witness)
gives the claim's verdict exactly: on random mode maps against ``hopping_above_vibration``
itself (F_Md = 0 columns, columns without hopping or vibration cells, any column order)."""

import doctest

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from bimodal.analysis import map_claims as mc
from bimodal.analysis.paper import CLAIMS
from bimodal.lab import hopping_witness as hw

NAMES = ("rotational-hopping", "micro-hopping", "crawling", "tilted", "tumbling")
CLAIM = CLAIMS["map_hopping_above_vibration"]


def test_the_modules_examples():
    assert doctest.testmod(hw).failed == 0


@st.composite
def maps(draw):
    n, m = draw(st.integers(1, 5)), draw(st.integers(1, 6))
    if draw(st.booleans()):                # any modes: the claim mostly fails
        modes = draw(st.lists(st.lists(st.sampled_from(NAMES), min_size=m, max_size=m),
                              min_size=n, max_size=n))
    else:                                  # vibration below, the rest above: it may hold
        modes = []
        for _ in range(n):
            k = draw(st.integers(0, m))
            modes.append([draw(st.sampled_from(NAMES[1:3] if j < k else NAMES[::3]))
                          for j in range(m)])
    zero = draw(st.booleans())             # a first column at F_Md = 0, as the map has
    force = [0.5 * (i + (0 if zero else 1)) for i in range(n)]
    columns = draw(st.permutations(range(n)))[:draw(st.integers(0, n))]
    alone = draw(st.none() | st.integers(0, n))
    return modes, force, columns, alone


@settings(max_examples=300, deadline=None)
@given(maps())
def test_the_search_gives_the_claims_verdict(case):
    modes, force, columns, alone = case
    shape = (len(modes), len(modes[0]))
    torque = [0.0015 * j for j in range(shape[1])]
    truth = mc.hopping_above_vibration(mc.mode_map(modes, force=force, torque=torque))
    seen = []

    def run(cells):
        seen.extend(cells)
        return hw.table_runner(modes, np.ones(shape).tolist())(cells)

    r = hw.search(shape, run, force, torque, columns, alone)
    assert len(seen) == len(set(seen))    # no cell is run twice
    assert r.verdict == ("pass" if CLAIM.holds(truth.value) else "fail")
    if r.witness is not None:
        assert force[r.witness] > 0
        one = mc.hopping_above_vibration(mc.mode_map([modes[r.witness]],
                                                     force=[force[r.witness]], torque=torque))
        assert one.value == 0.0 and r.text == one.text
        if alone is None or len(r.columns) <= alone:   # only the columns tried were run
            assert {i for i, _ in r.known} == set(r.columns)
    elif np.isfinite(truth.value):
        assert r.value == truth.value and r.text == truth.text
    else:                                  # no force F_Md > 0: nothing to measure
        assert r.verdict == "fail" and not any(f > 0 for f in force)
