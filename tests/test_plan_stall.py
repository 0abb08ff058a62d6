"""Hopping out of a stall (planning/stall.py): the rule, the probes from the state reached,
the choice, and that a trip with no stall is the trip it was.

Fast: a synthetic map that predicts ten times what the robot crawls makes a crafted stall
on flat ground; the probes there are one small uncontrolled hop. The rough-ground trip
within 5 % (docs/planning.md) is benchmarks/plan_rough.py; its test is slow
(tests/test_plan_rough.py).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from bimodal import hopping_preset
from bimodal.planning import Policy, SurrogateGrid, run_closed_loop
from bimodal.planning import stall as st
from bimodal.planning.surrogate import Surrogate, planning_config
from bimodal.simulation.simulator import MotorCommand, Simulator

SMALL_HOP = ((4.0, 0.132, False),)
GRID = SurrogateGrid(forces=(1.0,), torques=(0.003,), brake_times=(0.5, 1.0, 2.0), phases=4)


def overpredicting_map() -> Surrogate:
    """1 N, 3 mN m pulses predicted 100-400 mm (the robot crawls a few tens of mm)."""
    m = np.array([[0.10, 0.11, 0.09, 0.10], [0.20, 0.22, 0.18, 0.20],
                  [0.40, 0.42, 0.38, 0.40]]).reshape(1, 1, 3, 4)
    shape = (1, 1, 3)
    return Surrogate(hopping_preset(), GRID, m.mean(-1), m.std(-1, ddof=1),
                     np.full(shape, 0.01), np.zeros(shape),
                     np.full(shape, "crawling", dtype=object), "overpredicting",
                     "synthetic", members=m)


def hop(p: float, adv: float, sd: float = 0.01, dur: float = 20.0, en: float = 1.0,
        F: float = 4.0) -> st.ProbedHop:
    return st.ProbedHop(F, 0.132, 1.0, False, p, adv, sd, en, dur)


def test_the_stall_rule_counts_only_real_misses_in_a_row():
    w = st.StallWatch()
    pred = 0.05
    low = 0.2 * pred      # below STALL_FRACTION of the prediction
    assert not w.observe(pred, low)
    assert w.observe(pred, low)                   # two in a row
    assert not w.observe(pred, low)               # counting starts again
    assert not w.observe(pred, 0.5 * pred)        # a crawl that moved breaks the run
    assert not w.observe(pred, low)
    # a last short pulse (predicted below STALL_MIN_PRED) neither counts nor breaks the run
    assert not w.observe(0.5 * st.STALL_MIN_PRED, 0.0)
    assert w.observe(pred, low)
    assert not w.observe(pred, st.STALL_FRACTION * pred)   # exactly at the fraction: moved


def test_the_choice_is_success_then_cost_per_metre_within_the_room():
    a = hop(1.0, 0.30, dur=60.0)      # 200 s/m
    b = hop(1.0, 0.60, dur=64.0)      # 107 s/m: the cheapest per metre
    c = hop(0.75, 0.60, dur=10.0)     # cheaper but less sure
    d = hop(0.25, 0.10, dur=5.0)      # tips more often than not: never
    assert st.choose_stall_hop([a, b, c, d], 1.0, "time", choice="two-sd") == b
    # b no longer fits before the goal (advance + 2 sd > room): a
    assert st.choose_stall_hop([a, b, c, d], 0.61, "time", choice="two-sd") == a
    assert st.choose_stall_hop([d], 1.0, "time", choice="two-sd") is None
    assert st.choose_stall_hop([a, b], 0.2, "time", choice="two-sd") is None
    # energy: per joule per metre
    e = hop(1.0, 0.60, en=10.0)
    f = hop(1.0, 0.30, en=2.0)
    assert st.choose_stall_hop([e, f], 1.0, "energy", choice="two-sd") == f


def test_the_spread_and_success_are_pooled_over_the_trips_stalls():
    here = st.ProbedHop(10.0, 0.08, 0.4, True, 1.0, 0.12, 0.05, 10.0, 40.0,
                       (0.06, 0.10, 0.14, 0.18), (True,) * 4)
    assert st.choose_stall_hop([here], 0.7, "time", choice="two-sd") == here
    # the same command ran on for a metre at an earlier stall: its pooled spread does not
    # fit 0.7 m any more
    wide = st.ProbedHop(10.0, 0.08, 0.4, True, 0.5, 0.8, 0.9, 30.0, 60.0,
                       (0.1, 0.2, 0.9, 2.0), (True, True, False, False))
    assert st.choose_stall_hop([here], 0.7, "time", [[wide]], choice="two-sd") is None
    assert st.choose_stall_hop([here], 10.0, "time", [[wide]], choice="two-sd") == here
    # another command's history does not count
    other = st.ProbedHop(4.0, 0.132, 0.2, False, 0.0, 0.0, 0.0, 1.0, 20.0,
                        (0.0,) * 4, (False,) * 4)
    assert st.choose_stall_hop([here], 0.7, "time", [[other]], choice="two-sd") == here
    # a command that mostly failed before is not trusted on one good stall
    failed = st.ProbedHop(10.0, 0.08, 0.4, True, 0.0, 0.12, 0.05, 10.0, 40.0,
                         (0.06, 0.10, 0.14, 0.18), (False,) * 4)
    assert st.choose_stall_hop([here], 10.0, "time", [[failed], [failed]], choice="two-sd") is None


def test_probes_start_from_the_state_reached_and_leave_the_trip_alone():
    cfg = planning_config(hopping_preset())
    sim = Simulator(cfg)
    sim.reset(seed=3)
    sim.step(2.0, MotorCommand(F_Md=1.0, T_Md=0.003))
    sim.step(8.0, MotorCommand(brake=True, T_Md=0.003))
    before = sim.state
    probes = st.probe_stall_hops(sim, 3.0, phases=2, hops=SMALL_HOP)
    after = sim.state
    assert np.array_equal(before.q, after.q) and np.array_equal(before.rods, after.rods)
    assert probes == st.probe_stall_hops(sim, 3.0, phases=2, hops=SMALL_HOP)   # determinism
    (h,) = probes
    assert h.p_success in (0.0, 0.5, 1.0) and h.duration_s > h.t_brake
    # the probe is the hop run from that state with the rotor at 0 and pi: its advance
    # is the mean of two runs continued from the trip's own position and time
    advs = []
    for k in range(2):
        p = Simulator(cfg)
        p.reset(state=st._at_phase(before, math.pi * k))
        assert p.t == before.t and p.state.x == before.x
        st.run_hop(p, 4.0, 0.132, False, 3.0)
        advs.append(p.state.x - before.x)
    assert h.advance_m == pytest.approx(float(np.mean(advs)), rel=1e-12)
    assert h.advances == pytest.approx(advs, rel=1e-12) and len(h.successes) == 2
    assert h.advance_m > st.STALL_MIN_ADVANCE   # this hop moves the robot on flat ground


def spy_stall_probes(monkeypatch, calls):
    """Stall probes cut to SMALL_HOP at 2 phases, each call's (t, x) appended to ``calls``
    (also used by test_plan_course_stall)."""
    real = st.probe_stall_hops

    def spy(sim, settle, **kw):
        calls.append((sim.t, sim.state.x))
        return real(sim, settle, phases=2, hops=SMALL_HOP)

    monkeypatch.setattr(st, "probe_stall_hops", spy)


def _crafted(monkeypatch, calls):
    spy_stall_probes(monkeypatch, calls)
    return run_closed_loop(Policy(overpredicting_map(), 1.0, "time", 2e-3), 1.0, seed=0,
                           max_segments=3, with_forecast=False, stall_hops=True)


def test_a_crafted_stall_makes_the_planner_probe_and_hop(monkeypatch):
    calls: list = []
    res = _crafted(monkeypatch, calls)
    assert len(res.segments) == 3 and len(calls) == 1, (res.to_pandas(), res.stalls)
    # the two crawls before it moved less than a quarter of the map's prediction
    crawls = res.segments[:2]
    assert all(g.kind != "hop" and g.advanced_m < st.STALL_FRACTION * 0.1 for g in crawls)
    (rec,) = res.stalls
    assert rec["segment"] == 1 and rec["hop"] is not None and rec["taken"]
    # probed from the state the second crawl left: its end time and position
    t_end = crawls[1].t_start + crawls[1].duration
    assert calls[0][0] == pytest.approx(t_end, abs=1e-9)
    assert rec["x_m"] == pytest.approx(crawls[0].advanced_m + crawls[1].advanced_m, abs=1e-12)
    hop3 = res.segments[2]
    assert hop3.kind == "hop" and hop3.F_Md == 4.0 and hop3.predicted_m == rec["hop"]["advance_m"]
    # the same trip again is the same trip, bit for bit
    again = _crafted(monkeypatch, [])
    assert again.segments == res.segments and again.reached_m == res.reached_m


@pytest.mark.parametrize("flag, on", [([], True), (["--stall-hops"], True),
                                      (["--no-stall-hops"], False)])
def test_the_command_line_takes_stall_hops_on_by_default(flag, on, monkeypatch, tmp_path):
    # `bimodal plan` reaches run_closed_loop with the rule on unless --no-stall-hops (the
    # default of docs/planning.md, Stalls). The map and the trip are stand-ins: this is the
    # command's plumbing, the trip's own tests are above
    code, out, err, seen = plan_with_a_stand_in_trip(
        monkeypatch, tmp_path, ["plan", "--distance", "0.5", "--json", *flag])
    assert code == 0, (out, err)
    assert seen["stall_hops"] is on


def plan_with_a_stand_in_trip(monkeypatch, tmp_path, args: list[str]):
    """``bimodal ARGS`` in this process with the planning map and the closed-loop trip
    replaced (the command's plumbing only): (status, stdout, stderr, the keyword
    arguments the trip was called with)."""
    import typer

    import bimodal.cli.plan as cli_plan
    import bimodal.planning as planning
    from inprocess import run_main

    seen: dict = {}

    def fake_trip(policy, distance, **kw):
        seen.update(kw)
        raise typer.Exit(0)

    monkeypatch.setenv("BIMODAL_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(cli_plan, "_load_map", lambda *a, **k: overpredicting_map())
    monkeypatch.setattr(planning, "run_closed_loop", fake_trip)
    return (*run_main(args), seen)


def test_a_stall_hop_lands_on_the_ground_line_over_the_body_and_brakes_firmer():
    from bimodal.planning.landing import LandingControl

    cfg = hopping_preset()
    ctl = st.stall_landing(cfg)
    assert ctl.ground_window == cfg.body.width == 0.15
    assert ctl.ground_T == st.STALL_GROUND_T == 3.0e-3 > LandingControl().ground_T
    assert ctl.respin and not ctl.aim_landing


def test_a_stalled_trip_on_rough_ground_says_how_to_hop_out():
    from types import SimpleNamespace

    from bimodal.cli.plan import stall_hint

    def trip(status, error_m):
        return SimpleNamespace(status=status, error_m=error_m, distance_m=1.0,
                               tolerance_m=2e-3)

    # seed 0's trip without the stall hops: 40 segments, 806 mm short
    note = stall_hint(trip("max-segments", -0.806), "rough", False)
    assert note and "806 mm short on rough ground" in note and "--no-stall-hops" in note
    assert "\n" not in note
    # none with the stall hops, on flat ground, inside the band, or ended otherwise
    assert stall_hint(trip("max-segments", -0.806), "rough", True) is None
    assert stall_hint(trip("max-segments", -0.806), "flat", False) is None
    assert stall_hint(trip("max-segments", -0.04), "rough", False) is None
    assert stall_hint(trip("tipped", -0.806), "rough", False) is None
