"""The course runner's rough-ground options (issue 24): where its hops land upright
(terrain_plan.HOP_LANDINGS) and its crawls hopping out of a stall (run_course
``stall_hops``, the rule of planning/stall.py's StallHopper, shared with the 1-D trip).

Fast: a synthetic map that predicts ten times what the robot crawls makes a crafted stall on
flat ground (as tests/test_plan_stall.py), the probes there one small uncontrolled hop; the
probes of the landing choice are stand-ins that record what they were given.
"""

from __future__ import annotations

import dataclasses

import pytest

from bimodal import ConfigError, hopping_preset
from bimodal.planning import obstacle_probe as op
from bimodal.planning import stall as st
from bimodal.planning import terrain_plan as tp
from bimodal.planning.landing import LandingControl
from test_plan_stall import overpredicting_map, spy_stall_probes


def _flat_course(distance: float = 1.0) -> tp.Course:
    cfg = hopping_preset()
    return tp.Course(cfg, distance, tp.start_x(cfg), overpredicting_map(), [])


def _rough(kind: str = "rough"):
    return hopping_preset().replace(**{"terrain.kind": kind, "terrain.rms": 0.001,
                                       "terrain.correlation_length": 0.01})


def test_auto_lands_on_the_body_width_line_on_rough_ground_only():
    flat_map = overpredicting_map()
    rough_map = dataclasses.replace(flat_map, config=_rough())
    step = hopping_preset().replace(**{"terrain.kind": "step", "terrain.step_height": 0.01})
    assert tp.resolve_hop_landing(step, flat_map) == "tangent"
    assert tp.resolve_hop_landing(_rough(), flat_map) == "body-width"
    # a profile (a rough course's composed ground) is rough when its crawl map is
    assert tp.resolve_hop_landing(step, rough_map) == "body-width"
    for name in ("tangent", "body-width"):
        assert tp.resolve_hop_landing(_rough(), rough_map, name) == name
        assert tp.resolve_hop_landing(step, flat_map, name) == name


def test_the_body_width_landing_is_the_stall_hops_landing():
    c = _flat_course()
    assert c.hop_landing == "tangent" and c.landing_control is None
    b = dataclasses.replace(c, hop_landing="body-width")
    assert b.landing_control == st.stall_landing(c.config)
    assert b.landing_control.ground_window == c.config.body.width
    assert b.landing_control.ground_T == st.STALL_GROUND_T != LandingControl().ground_T
    assert b.to_dict()["hop_landing"] == "body-width"


def test_the_probes_and_the_executed_hop_use_the_course_controller(monkeypatch, tmp_path):
    monkeypatch.setenv("BIMODAL_CACHE_DIR", str(tmp_path))
    seen: list = []

    def fake_probe_hops(base, height, settle, landing=True, ctl=None, **kw):
        seen.append(ctl)
        return [tp.HopChoice(10.0, 0.08, 0.4, 0.02, 1.0, 0.4, 0.05, 5.0, 50.0)]

    monkeypatch.setattr(op, "probe_crawl", lambda *a, **k: 0.0)
    monkeypatch.setattr(op, "probe_hops", fake_probe_hops)
    s = overpredicting_map()
    body = st.stall_landing(s.config)
    a = tp.analyse_obstacle(s, 0.3, 0.01, "time", ctl=None)
    b = tp.analyse_obstacle(s, 0.3, 0.01, "time", ctl=body)
    assert seen == [None, body] and a.hop == b.hop
    # cached by controller: each is probed once, the second call of each from the cache
    tp.analyse_obstacle(s, 0.3, 0.01, "time", ctl=None)
    tp.analyse_obstacle(s, 0.3, 0.01, "time", ctl=body)
    assert seen == [None, body] and len(list(tmp_path.glob("plan-probe-*.json"))) == 2

    ran: list = []
    monkeypatch.setattr(op, "controlled_hop", lambda sim, F, T, tb, settle, ctl=None:
                        ran.append(ctl))
    cfg = hopping_preset()
    sim = tp.Simulator(tp.planning_config(cfg))
    sim.reset(seed=0)
    tp.hop_segment(sim, 10.0, 0.08, 0.4, 1.0, True, body)
    tp.hop_segment(sim, 10.0, 0.08, 0.4, 1.0, True)
    assert ran == [body, None]


def test_a_stalled_course_crawl_hops_out(monkeypatch):
    calls: list = []
    spy_stall_probes(monkeypatch, calls)
    res = tp.run_course(_flat_course(), mode="planned", seed=0, max_segments=3)
    kinds = [g.kind for g in res.segments]
    assert kinds[2] == "hop" and kinds[:2].count("hop") == 0, res.to_pandas()
    (rec,) = res.stalls
    assert len(calls) == 1 and rec["segment"] == 1 and rec["taken"]
    assert rec["room_m"] == pytest.approx(1.0 - rec["x_m"], abs=1e-12)
    hop = res.segments[2]
    assert hop.F_Md == 4.0 and hop.predicted_m == rec["hop"]["advance_m"]
    t_end = res.segments[1].t_start + res.segments[1].duration
    assert calls[0][0] == pytest.approx(t_end, abs=1e-9)
    again = tp.run_course(_flat_course(), mode="planned", seed=0, max_segments=3)
    assert again.segments == res.segments and again.reached_m == res.reached_m


def test_without_stall_hops_or_in_crawl_only_a_stall_is_not_hopped_out_of(monkeypatch):
    calls: list = []
    spy_stall_probes(monkeypatch, calls)
    off = tp.run_course(_flat_course(), mode="planned", seed=0, stall_hops=False,
                        max_segments=4)
    crawl = tp.run_course(_flat_course(), mode="crawl-only", seed=0, max_segments=4)
    assert calls == [] and off.stalls == [] and crawl.stalls == []
    # the same crawls as the trip that hopped out after its second
    on = tp.run_course(_flat_course(), mode="planned", seed=0, max_segments=3)
    assert off.segments[:2] == on.segments[:2] and on.segments[2].kind == "hop"
    for r in (off, crawl):
        assert len(r.segments) == 4 and all(g.kind != "hop" for g in r.segments)
    # with no obstacle ahead the planner's crawls are crawl-only's
    assert off.segments == crawl.segments


def test_forget_stalled_drops_the_stalled_crawls_ratios():
    got = st.forget_stalled({(0, 0): [0.05, 0.9, 1.1], (1, 0): [0.1, 0.2]})
    assert got == {(0, 0): [0.9, 1.1]}


@pytest.mark.parametrize("kwargs, match", [
    ({"stall_hops": 1}, "stall_hops = 1 is not allowed: expected True or False"),
    ({"stall_hops": "yes"}, "stall_hops = 'yes' is not allowed"),
])
def test_bad_stall_hops_is_one_line(kwargs, match):
    with pytest.raises(ConfigError, match=match) as e:
        tp.run_course(_flat_course(), **kwargs)
    assert "\n" not in str(e.value)


@pytest.mark.parametrize("name", ["body", "", None, 3])
def test_bad_hop_landing_is_one_line(name):
    with pytest.raises(ConfigError, match=r"hop_landing = .* is not known: choose one of"
                                          " auto, tangent, body-width") as e:
        tp.resolve_hop_landing(hopping_preset(), overpredicting_map(), name)
    assert "\n" not in str(e.value)
    with pytest.raises(ConfigError, match="hop_landing = "):
        tp.plan_course(hopping_preset(), 0.5, hop_landing=name,
                       surrogate=overpredicting_map())
