"""Cells that differ only in F_Md share their motor ramp (bimodal.simulation.shared_ramp):
every result must be the one its config gives alone, bit for bit."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bimodal.model.params import hopping_preset
from bimodal.simulation.engine import SimulationDiverged, simulate
from bimodal.simulation.shared_ramp import _share_key, simulate_shared
from bimodal.sweep.cell import (
    CellGroup,
    CellTask,
    DurationPolicy,
    _nan_record,
    _prepared,
    run_cell,
    run_cells,
)

BASE = hopping_preset().replace(**{"environment.gravity": 1.25e-3})
FORCES = [0.0, 0.5, 2.0, 3.5, 5.0, 6.5, 8.0, 10.0]


def _tasks(T: float, member: int, policy: DurationPolicy, forces=FORCES) -> list[CellTask]:
    return [CellTask(i, BASE, (("command.T_Md", T), ("motor.theta_M0", 2 * math.pi * member / 8),
                               ("command.F_Md", F)), policy) for i, F in enumerate(forces)]


def _same(a, b) -> bool:
    if isinstance(a, SimulationDiverged) or isinstance(b, SimulationDiverged):
        if type(a) is not type(b) or str(a) != str(b):
            return False
        a, b = a.result, b.result
    return (list(a.data.data_vars) == list(b.data.data_vars)
            and all(np.array_equal(a.data[v].values, b.data[v].values, equal_nan=True)
                    for v in b.data.data_vars)
            and np.array_equal(a.time, b.time)
            and {k: str(v) for k, v in a.data.attrs.items()}
            == {k: str(v) for k, v in b.data.attrs.items()})


# a vibration row (long ramps, micro-hopping and crawling), a row where most members hop
# off an edge during the ramp (the shared run ends in a hop's tail), and one past the
# vibration region; with and without the steady stop, running every cell to its end, and
# with hop tails that differ between the runs
@pytest.mark.parametrize(("T", "member", "policy"), [
    (0.0015, 3, DurationPolicy()),
    (0.0045, 1, DurationPolicy()),
    (0.015, 5, DurationPolicy(steady_stop=False)),
    (0.0045, 6, DurationPolicy(hop_tail=-1.0, cap=8.0)),
    # hop tails of 20 periods differ with F_Md: the longer-tailed runs go on from the last
    # copy of the state before the shared run ended in its hop
    (0.0045, 1, DurationPolicy(hop_tail=20.0)),
])
def test_shared_ramp_gives_each_run_its_own_result(T, member, policy):
    cfgs = [_prepared(t, _nan_record()) for t in _tasks(T, member, policy)]
    rules = [policy.steady(c) for c in cfgs]
    shared = simulate_shared(cfgs, rules)
    assert len(shared) == len(cfgs)
    for cfg, rule, (outcome, seconds) in zip(cfgs, rules, shared, strict=True):
        try:
            alone = simulate(cfg, steady=rule)
        except SimulationDiverged as exc:
            alone = exc
        assert _same(outcome, alone), cfg.command.F_Md
        assert seconds >= 0.0


def test_a_group_of_cells_gives_the_records_of_single_cells():
    tasks = _tasks(0.006, 2, DurationPolicy(), forces=[1.0, 4.0, 9.5])
    group = run_cells(CellGroup(tasks[0].flat, tuple(tasks)))
    for task, rec in zip(tasks, group, strict=True):
        alone = run_cell(task)
        assert {k: v for k, v in rec.items() if k != "wall_time"} == {
            k: v for k, v in alone.items() if k != "wall_time"}


def test_a_bad_cell_in_a_group_fails_alone():
    tasks = _tasks(0.0045, 0, DurationPolicy(), forces=[2.0, -1.0, 6.0])
    recs = run_cells(CellGroup(0, tuple(tasks)))
    assert [r["status"] for r in recs] == ["ok", "error", "ok"]
    assert "F_Md" in recs[1]["message"]


def test_only_runs_that_can_share_are_grouped():
    cfg = BASE.replace(**{"command.T_Md": 0.003}).with_force(4.0)
    from bimodal.simulation.engine import initial_state, pack

    def key(c):
        inp = pack(c)
        return _share_key(c, inp, initial_state(c, inp))

    assert key(cfg) == key(cfg.with_force(7.0))               # only omega_Md differs
    assert key(cfg.replace(**{"command.T_Md": 0.0})) is None   # no ramp to share
    assert key(cfg.replace(**{"command.t_brake": 3.0})) is None
    assert key(cfg) != key(cfg.replace(**{"motor.theta_M0": 1.0}))
    assert key(cfg) != key(cfg.replace(**{"command.T_Md": 0.0045}))
