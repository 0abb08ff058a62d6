"""Runs that differ only in the motor's target speed share their ramp (a sweep over F_Md).

At constant torque the motor's speed climbs as T_Md t / J_M whatever omega_Md it is heading
for (Fig. 1(b)); the kernel reads omega_Md (``P_WD``) only to cap that climb
(:func:`bimodal.core.motor.ideal_speed`), and the hop tail (``P_STOPHOP``) only once the
body has flown. So runs whose packed inputs and initial state are the same but for those
two are one run up to the step at which the slowest of them reaches its speed: a column of
the Fig. 17 map (one T_Md, one phase, 21 forces) is one ramp, 22 s at T_Md = 1.5 mN m,
instead of 21 ramps that sum to 290 s.

:func:`simulate_shared` integrates the shared run in chunks (the global step count and
``P_CHUNK``, which leave the per-step arithmetic alone) and hands each run a copy of the
state a few steps before its own cap begins to act; it goes on from there alone
(:func:`~.steady.continue_run`). Each result is the same bit for bit as
:func:`~.engine.simulate` of its config (tests/test_shared_ramp.py). When the shared run
ends in a hop's tail, the runs whose tail is as long end there too (as they would alone);
the others go on from the last copy taken before it.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence

import numpy as np

from bimodal.core import layout as L
from bimodal.model.params import Config
from bimodal.simulation.chunked import run

from .engine import CoreInputs, SimulationDiverged, finish_run, initial_state, pack, simulate
from .result import SimulationResult
from .run_arrays import RunArrays
from .steady import SteadyStop, continue_run

SPLIT_MARGIN = 3
"""A run leaves the shared one this many steps before its cap can first act (s = n dt is
rounded, so a step's margin of safety; the steps after are its own anyway)."""

CLEAN_EVERY = 0.25
"""The shared run keeps a copy of its state every this many seconds (s), for the runs with a
longer hop tail to go on from when the shared run ends in a hop."""

_FREE_SLOTS = [L.P_WD, L.P_STOPHOP]

Outcome = SimulationResult | RunArrays | SimulationDiverged


def _split_step(config: Config) -> int:
    """The last step before which the run's speed cap cannot have acted."""
    c = config.command
    alpha = c.T_Md / config.motor.J_M
    return max(0, math.floor((c.t_start + c.omega_Md / alpha) / config.sim.dt) - SPLIT_MARGIN)


def _share_key(config: Config, inp: CoreInputs, state: tuple) -> tuple | None:
    """What runs must have in common to share their ramp (None: this one cannot)."""
    c = config.command
    if c.T_Md <= 0.0 or c.t_brake != "none":
        return None
    p = inp.p.copy()
    p[_FREE_SLOTS] = 0.0
    stride = max(1, round(config.sim.output_dt / config.sim.dt))
    return (p.tobytes(), inp.rods.tobytes(), inp.corners.tobytes(), inp.prof.tobytes(),
            *(a.tobytes() for a in state), stride, inp.p[L.P_STOPHOP] >= 0.0)


def _outcome(config: Config, out: np.ndarray, rows: int, status: int, step: int,
             window: tuple[float, float] | None, arrays: bool = False) -> Outcome:
    try:
        return finish_run(config, out, rows, status, step, window, arrays=arrays)
    except SimulationDiverged as exc:
        return exc


def simulate_shared(configs: Sequence[Config], steady: Sequence[SteadyStop | None],
                    on_result: Callable[[int, Outcome, float], None] | None = None,
                    arrays: bool = False) -> list[tuple[Outcome, float]]:
    """Run each config (with its steady-stop rule), sharing ramps where they are the same.

    Returns, per config and in order, its result or the :class:`~.engine.SimulationDiverged`
    it raises alone, and the wall time spent on it (s; a shared piece counts for the run that
    leaves the shared one at its end). Any other error propagates, as from ``simulate``.
    With ``on_result``, each is handed to ``on_result(index, outcome, seconds)`` as soon as
    it is done instead (and not kept: a group's results need not all be in memory at once);
    the list returned is then empty. With ``arrays`` a finished run is
    :class:`~.run_arrays.RunArrays` (``simulate(..., arrays=True)``).
    """
    done: _Done = _Done(len(configs), on_result)
    groups: dict[tuple, list[int]] = {}
    packs, states = [], []
    for i, cfg in enumerate(configs):
        inp = pack(cfg)
        state = initial_state(cfg, inp)
        packs.append(inp)
        states.append(state)
        key = _share_key(cfg, inp, state)
        groups.setdefault(key if key is not None else ("alone", i), []).append(i)
    for key, members in groups.items():
        if key[0] == "alone" or len(members) == 1:
            for i in members:
                t0 = time.perf_counter()
                try:
                    res: Outcome = simulate(configs[i], steady=steady[i], arrays=arrays)
                except SimulationDiverged as exc:
                    res = exc
                done[i] = (res, time.perf_counter() - t0)
        else:
            _run_group(members, configs, packs, states, steady, done, arrays)
    return done.results()


class _Done:
    """Where finished runs go: a list in order, or the caller's callback."""

    def __init__(self, n: int, on_result: Callable[[int, Outcome, float], None] | None):
        self._items: list[tuple[Outcome, float] | None] = [None] * n
        self._on_result = on_result

    def __setitem__(self, i: int, item: tuple[Outcome, float]) -> None:
        if self._on_result is not None:
            self._on_result(i, *item)
        else:
            self._items[i] = item

    def results(self) -> list[tuple[Outcome, float]]:
        return [d for d in self._items if d is not None]


def _run_group(members: list[int], configs: Sequence[Config], packs: list[CoreInputs],
               states: list[tuple], steady: Sequence[SteadyStop | None],
               done: _Done, arrays: bool = False) -> None:
    dt = configs[members[0]].sim.dt
    stride = max(1, round(configs[members[0]].sim.output_dt / dt))
    n_steps = {i: round(configs[i].sim.duration / dt) for i in members}
    split = {i: min(_split_step(configs[i]), n_steps[i]) for i in members}
    tail = {i: float(packs[i].p[L.P_STOPHOP]) for i in members}
    pending = sorted(members, key=lambda i: (split[i], i))
    ncol = L.NO_BASE + L.NOR * packs[members[0]].rods.shape[0]
    shared = packs[pending[-1]]
    p = shared.p.copy()
    p[L.P_CHUNK] = 1.0
    q, rs, cs = (a.copy() for a in states[pending[-1]])
    out = np.zeros((max(n_steps.values()) // stride + 2, ncol))
    k = s = 0
    every = max(1, round(CLEAN_EVERY / dt))
    clean = (q.copy(), rs.copy(), cs.copy(), k)
    t_mark = time.perf_counter()

    def go_on(i: int, q0, rs0, cs0, rows: int) -> None:
        """Run ``i`` alone from the given state (its first ``rows`` rows shared)."""
        nonlocal t_mark
        own = np.zeros((n_steps[i] // stride + 2, ncol))
        own[:rows] = out[:rows]
        r, status, step, window = continue_run(run, packs[i], q0, rs0, cs0, own, rows,
                                               n_steps[i], stride, steady[i])
        res = _outcome(configs[i], own, r, status, step, window, arrays)
        now = time.perf_counter()
        done[i] = (res, now - t_mark)
        t_mark = now

    while pending:
        target = min(split[pending[0]], s + every)
        # the shared run stops as the shortest-tailed of its runs would after a hop
        p[L.P_STOPHOP] = min(tail[i] for i in pending)
        rows, status, step = run(p, shared.rods, shared.corners, shared.prof, q, rs, cs,
                                 target - s, stride, out[k:])
        k += rows
        s += step
        if status != L.ST_OK or s < target:
            # a divergence or a hop's tail ended the shared run: before any run's cap, so
            # each run alone ends here too, unless its own hop tail is longer
            for i in pending:
                if status != L.ST_OK or tail[i] == p[L.P_STOPHOP]:
                    res = _outcome(configs[i], out, k, status, s, None, arrays)
                    now = time.perf_counter()
                    done[i] = (res, now - t_mark)
                    t_mark = now
                else:
                    q0, rs0, cs0, rows0 = clean
                    go_on(i, q0.copy(), rs0.copy(), cs0.copy(), rows0)
            return
        clean = (q.copy(), rs.copy(), cs.copy(), k)
        while pending and split[pending[0]] <= s:
            go_on(pending.pop(0), q.copy(), rs.copy(), cs.copy(), k)
