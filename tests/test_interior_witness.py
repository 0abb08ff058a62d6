"""The witness search for ``map_interior_agreement`` (bimodal.lab.interior_witness) gives the
claim's verdict exactly: on random mode maps (edges, corners, one-row grids, ties of the
majority already broken) against ``interior_agreement`` itself, and with real runs on a
small grid standing in for the full map (the code path is the same: the full grid is only a
constant), whose cells must be the whole map's bit for bit."""

import doctest
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bimodal.analysis import map_claims as mc
from bimodal.analysis.paper import CLAIMS
from bimodal.lab import geometry_claims as gc
from bimodal.lab import interior_witness as iw

NAMES = ("rotational-hopping", "tilted", "micro-hopping")
CLAIM = CLAIMS["map_interior_agreement"]
ROOT = Path(__file__).resolve().parents[1]


def test_the_modules_examples():
    assert doctest.testmod(iw).failed == 0


@st.composite
def maps(draw):
    n, m = draw(st.integers(1, 5)), draw(st.integers(1, 5))
    # few modes, so that interior cells are common; agreements as 8 phases give them
    modes = draw(st.lists(st.lists(st.sampled_from(NAMES[:draw(st.integers(1, 3))]),
                                   min_size=m, max_size=m), min_size=n, max_size=n))
    agree = draw(st.lists(st.lists(st.sampled_from([k / 8 for k in range(3, 9)]),
                                   min_size=m, max_size=m), min_size=n, max_size=n))
    cells = [(i, j) for i in range(n) for j in range(m)]
    targets = draw(st.lists(st.sampled_from(cells), max_size=len(cells) + 2))
    by_rows = draw(st.booleans())
    return modes, agree, targets, by_rows


@settings(max_examples=300, deadline=None)
@given(maps())
def test_the_search_gives_the_claims_verdict(case):
    modes, agree, targets, by_rows = case
    shape = (len(modes), len(modes[0]))
    force, torque = [0.5 * i for i in range(shape[0])], [0.0015 * j for j in range(shape[1])]
    truth = mc.interior_agreement(mc.mode_map(modes, force=force, torque=torque,
                                              probability=agree))
    inside = mc.interior(modes)
    low = inside & (np.asarray(agree) < mc.AGREEMENT)
    seen = []

    def run(cells):
        seen.extend(cells)
        return iw.table_runner(modes, agree)(cells)

    batches = (lambda cells: [[c] for c in cells]) if by_rows else None
    r = iw.search(shape, targets, run, batches=batches, force=force, torque=torque)
    assert len(seen) == len(set(seen))                 # no cell is run twice
    assert r.verdict == ("pass" if CLAIM.holds(truth.value) else "fail")
    if r.witness is not None:
        assert low[r.witness]                          # a real failing interior cell
        assert r.value == agree[r.witness[0]][r.witness[1]] and r.value >= truth.value
        assert set(r.known) == set(seen)
    else:
        assert len(seen) == shape[0] * shape[1] and not low.any()
        assert (r.value == truth.value or (math.isnan(r.value) and math.isnan(truth.value)))
        assert r.text == truth.text


def test_an_edge_cell_needs_only_its_neighbours_inside_the_grid():
    # the corner (0, 0) has two neighbours, both on its mode: a witness, as interior() says
    modes = [["tilted", "tilted", "micro-hopping"], ["tilted", "micro-hopping", "tilted"]]
    agree = [[0.5, 1.0, 1.0], [1.0, 1.0, 1.0]]
    assert mc.interior(modes)[0, 0]
    r = iw.search((2, 3), [(0, 0)], iw.table_runner(modes, agree))
    assert (r.witness, r.verdict, r.order) == ((0, 0), "fail", [(0, 0), (1, 0), (0, 1)])
    # a one-cell map: the cell is interior (no neighbour), so 0.5 fails and 1 passes
    assert iw.search((1, 1), [], iw.table_runner([["tilted"]], [[0.5]])).witness == (0, 0)
    assert iw.search((1, 1), [], iw.table_runner([["tilted"]], [[1.0]])).verdict == "pass"


SMALL = ("0,2,8", "0.012,0.03")


def test_cells_run_alone_are_the_whole_maps_bit_for_bit(monkeypatch):
    """A small grid stands in for the full one: each cell the runner reads (mode and
    agreement as the claim reads them, ties broken by reduce_members) and each of its runs
    equal the whole map's."""
    from bimodal.lab.geometry_space import apply_geometry
    from bimodal.model.params import hopping_preset
    from bimodal.sweep import reduce_members

    monkeypatch.setattr(gc, "FULL_GRID", SMALL)
    hop = apply_geometry(hopping_preset().replace(**{"sim.duration": 0.6}),
                         (0.05, 0.002, -0.015, 0.0, -0.03, 0.5, 0.01))
    whole = gc.map_runs(hop, {"force": SMALL[0], "torque": SMALL[1]}, 2)
    _f, _t, modes, agree, *_ = mc._grid(reduce_members(whole))
    run = iw.cell_runner(hop, 2, keep=True)
    assert (run.force, run.torque) == ([0.0, 2.0, 8.0], [0.012, 0.03])
    got = run([(0, 1), (2, 1), (1, 0)])          # two cells of one torque share a sweep
    assert got == {c: (str(modes[c]), float(agree[c])) for c in got}
    assert run.runs == 6 and len(run.kept) == 2
    for part in run.kept:
        sub = whole.sel({d: part[d].values for d in part.dims})
        for name in part.data_vars:
            if name != "wall_time":
                a, b = sub[name].values, part[name].values
                assert (np.array_equal(a, b, equal_nan=True) if a.dtype.kind == "f"
                        else np.array_equal(a, b)), name
    r = iw.search((3, 2), [(1, 1)], iw.cell_runner(hop, 2), force=run.force,
                  torque=run.torque)
    truth = mc.interior_agreement(reduce_members(whole))
    assert r.verdict == ("pass" if CLAIM.holds(truth.value) else "fail")
    if r.witness is None:
        assert r.value == truth.value and r.text == truth.text


@pytest.mark.slow
def test_candidate_213s_witness_is_a_cell_its_full_map_lists():
    """#213's full map (docs/identification/edition2_full_map.jsonl) lists all of its six
    interior cells below 0.75: the witness must be one of them (a few CPU-s)."""
    from bimodal.lab.geometry_space import apply_geometry
    from bimodal.model.params import hopping_preset

    rec = next(json.loads(line) for line in
               (ROOT / "docs/identification/edition2_full_map.jsonl").read_text().splitlines()[1:]
               if json.loads(line)["flat"] == 213 and json.loads(line)["mode"] == "full")
    detail = rec["claims"]["map_interior_agreement"]["detail"]
    assert "6 below" in detail and "..." not in detail
    listed = {(float(f), float(t)) for f, t in re.findall(r"\(([\d.]+) N, ([\d.]+) mN m\)",
                                                          detail)}
    run = iw.cell_runner(apply_geometry(hopping_preset(), rec["x"]), 8)
    r = iw.search((21, 21), [(i, j) for i in range(21) for j in range(21)
                             if (run.force[i], round(run.torque[j] * 1e3, 6)) in listed],
                  run)
    i, j = r.witness
    assert r.verdict == "fail" and (run.force[i], round(run.torque[j] * 1e3, 6)) in listed
