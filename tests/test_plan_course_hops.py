"""The course trip's obstacle hop probed again from the state reached and the map's
micro-hopping drives after a stall no stall hop fits (issue 24, session 9;
planning/course_hops.py, terrain_plan.run_course ``reprobe`` and ``micro_hops``).

Fast: the probes are stand-ins that record where they were asked, the hops a short ramp
and brake; the choice rule is tested on crafted probes.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from bimodal import ConfigError, hopping_preset
from bimodal.planning import course_hops as ch
from bimodal.planning import obstacle_probe as op
from bimodal.planning import stall as st
from bimodal.planning import terrain_plan as tp
from bimodal.planning.surrogate import Surrogate
from test_plan_stall import GRID, overpredicting_map


def here(F: float, p: float, adv: float, sd: float, dur: float = 50.0,
         advances: tuple[float, ...] = ()) -> ch.ProbedHop:
    return ch.ProbedHop(F, 0.08, 1.0, True, p, adv, sd, 5.0, dur, advances, ())


def test_the_hop_is_the_most_successful_that_stops_short_of_the_goal():
    quick = here(14.31, 1.0, 0.5, 0.1, dur=40.0)     # 0.7 m > 0.6 m of room
    slow = here(10.0, 1.0, 0.3, 0.1, dur=60.0)       # 0.5 m
    unsure = here(4.0, 0.5, 0.1, 0.01, dur=10.0)     # fits, quicker, less sure
    assert ch.choose_obstacle_hop([quick, slow, unsure], 0.6, "time", choice="two-sd") == slow
    assert ch.choose_obstacle_hop([quick, slow, unsure], 0.8, "time", choice="two-sd") == quick
    # none fits: the shortest upper tail of the most successful
    assert ch.choose_obstacle_hop([quick, slow, unsure], 0.2, "time", choice="two-sd") == slow
    # none cleared in a probe: none
    assert ch.choose_obstacle_hop([here(10.0, 0.0, 0.3, 0.1)], 1.0, "time", choice="two-sd") is None
    assert ch.choose_obstacle_hop([], 1.0, "time", choice="two-sd") is None


def test_the_spread_is_pooled_with_the_trips_earlier_probes_of_the_command():
    slow = here(10.0, 1.0, 0.3, 0.05, dur=60.0)      # 0.4 m here
    quick = here(14.31, 1.0, 0.3, 0.05, dur=40.0)    # 0.4 m here
    assert ch.choose_obstacle_hop([slow, quick], 0.5, "time", choice="two-sd") == quick
    # earlier probes of 14.31 N ran 0.2-1.0 m: its pooled tail no longer fits
    earlier = [((14.31, 0.08), (0.2, 1.0, 0.4, 0.9)), ((10.0, 0.132), (0.1, 2.0))]
    sd = float(np.std([0.2, 1.0, 0.4, 0.9], ddof=1))
    assert ch.pooled_sd((14.31, 0.08), 0.05, earlier) == pytest.approx(sd)
    assert ch.pooled_sd((10.0, 0.08), 0.05, earlier) == 0.05   # other commands not pooled
    assert ch.choose_obstacle_hop([slow, quick], 0.5, "time", earlier, choice="two-sd") == slow


def _hop_course(cfg, s, x_face: float, distance: float = 0.6) -> tp.Course:
    hop = tp.HopChoice(2.0, 0.05, tp.full_ramp(cfg, 2.0, 0.05), 0.02, 1.0, 0.1, 0.01, 0.4,
                       20.0)
    ob = tp.Obstacle(x_face, 0.01, (), {}, hop)
    return tp.Course(cfg, distance, tp.start_x(cfg), s, [ob])


def _stand_ins(monkeypatch, asked: list, choice: ch.ProbedHop | None):
    def fake(sim, face, width, settle, landing=True, ctl=None, **kw):
        asked.append((sim.state.x, face, ctl))
        return [] if choice is None else [choice]

    monkeypatch.setattr(tp, "probe_hops_here", fake)
    monkeypatch.setattr(op, "controlled_hop", lambda sim, F, T, tb, settle, ctl=None:
                        op._segment(sim, F, T, 0.3, settle))


@pytest.mark.parametrize("reprobe", [True, False])
def test_from_past_the_take_off_point_the_hop_is_probed_again(tiny_step, monkeypatch,
                                                              reprobe):
    cfg, s = tiny_step
    asked: list = []
    chosen = here(1.0, 1.0, 0.05, 0.01)
    _stand_ins(monkeypatch, asked, chosen)
    # the face 5 cm ahead of the front face's start: closer than the 2 cm gap + 5 mm
    x0 = tp.start_x(cfg)
    course = _hop_course(cfg, s, x0 + tp._front(tp.planning_config(cfg)) + 0.005)
    res = tp.run_course(course, mode="planned", reprobe=reprobe, max_segments=1)
    (g,) = res.segments
    assert g.kind == "hop"
    if reprobe:
        (rec,) = res.reprobes
        assert len(asked) == 1 and asked[0][1] == course.obstacles[0].x
        assert asked[0][0] == pytest.approx(x0 + rec["x_m"], abs=1e-12)
        assert (g.F_Md, g.predicted_m) == (1.0, 0.05) and rec["hop"]["F_Md"] == 1.0
    else:
        assert asked == [] and res.reprobes == [] and g.F_Md == 2.0


def test_at_the_take_off_point_on_flat_ground_the_flat_probe_is_taken(tiny_step,
                                                                      monkeypatch):
    cfg, s = tiny_step
    asked: list = []
    _stand_ins(monkeypatch, asked, here(1.0, 1.0, 0.05, 0.01))
    x0 = tp.start_x(cfg)
    course = _hop_course(cfg, s, x0 + tp._front(tp.planning_config(cfg)) + 0.02)
    res = tp.run_course(course, mode="planned", max_segments=1)
    assert asked == [] and [g.F_Md for g in res.segments] == [2.0]
    # the same from a textured map's course: probed again, with the course's controller
    rough = dataclasses.replace(s, config=s.config.replace(**{
        "terrain.kind": "rough", "terrain.rms": 0.001, "terrain.correlation_length": 0.01}))
    course = _hop_course(cfg, rough, x0 + tp._front(tp.planning_config(cfg)) + 0.02)
    course.hop_landing = "body-width"
    assert course.textured and course.landing_control is not None
    priors: list = []
    monkeypatch.setattr(tp, "class_hop_probes", lambda s, settle: priors.append(s) or [])
    res = tp.run_course(course, mode="planned", max_segments=1)
    assert len(asked) == 1 and asked[0][2] == course.landing_control
    assert priors == [rough]   # the class prior is loaded for the re-probe's pool
    assert [g.F_Md for g in res.segments] == [1.0]
    # none of the probes cleared the face: the flat probe's hop, as before
    asked.clear()
    _stand_ins(monkeypatch, asked, None)
    res = tp.run_course(course, mode="planned", max_segments=1)
    assert len(asked) == 1 and [g.F_Md for g in res.segments] == [2.0]
    assert res.reprobes[0]["hop"] is None


@pytest.fixture
def tiny_step():
    cfg = hopping_preset().replace(**{"terrain.kind": "step", "terrain.step_height": 0.01,
                                      "terrain.step_x": 0.3})
    return cfg, overpredicting_map()


def _two_kind_map() -> Surrogate:
    """1 N at 1.5 mN m (crawling) and 3 mN m (micro-hopping), both predicted 100-400 mm."""
    g = dataclasses.replace(GRID, torques=(0.0015, 0.003))
    m = np.array([[0.10, 0.11, 0.09, 0.10], [0.20, 0.22, 0.18, 0.20],
                  [0.40, 0.42, 0.38, 0.40]])
    m = np.stack([m, 2.0 * m]).reshape(1, 2, 3, 4)
    shape = (1, 2, 3)
    modes = np.full(shape, "crawling", dtype=object)
    modes[0, 1, :] = "rotational-hopping"
    return Surrogate(hopping_preset(), g, m.mean(-1), m.std(-1, ddof=1),
                     np.full(shape, 0.01), np.zeros(shape), modes, "two-kind", "synthetic",
                     members=m)


@pytest.mark.parametrize("micro", [True, False])
def test_after_a_stall_no_stall_hop_fits_the_micro_hopping_drives_join(monkeypatch, micro):
    monkeypatch.setattr(st, "probe_stall_hops", lambda sim, settle, **kw: [])
    s = _two_kind_map()
    assert s.kind(0, 0) == "crawl" and s.kind(0, 1) == "hop"
    cfg = hopping_preset()
    course = tp.Course(cfg, 1.0, tp.start_x(cfg), s, [])
    res = tp.run_course(course, mode="planned", seed=0, max_segments=4, micro_hops=micro)
    torques = [g.T_Md for g in res.segments]
    (rec,) = res.stalls[:1]
    assert rec["hop"] is None and rec["segment"] == 1
    assert torques[:2] == [0.0015, 0.0015]            # crawling drives only before it
    assert (0.003 in torques[2:]) == micro, torques
    crawl = tp.run_course(course, mode="crawl-only", seed=0, max_segments=4)
    assert all(g.T_Md == 0.0015 for g in crawl.segments)


@pytest.mark.parametrize("kwargs, match", [
    ({"reprobe": 1}, "reprobe = 1 is not allowed: expected True or False"),
    ({"micro_hops": "yes"}, "micro_hops = 'yes' is not allowed"),
])
def test_bad_switches_are_one_line(kwargs, match):
    cfg = hopping_preset()
    with pytest.raises(ConfigError, match=match) as e:
        tp.run_course(tp.Course(cfg, 1.0, 0.0, overpredicting_map(), []), **kwargs)
    assert "\n" not in str(e.value)


def test_the_class_prior_is_probed_once_at_the_first_stall_and_pooled(monkeypatch):
    # a stall state's four probes of a hop: 0.5 +- 0.05 m, fits 0.7 m of room alone; the
    # prior's probes of the same command on the class grounds ran 0.2-1.0 m
    def h(advances, F=14.31):
        a = np.array(advances)
        return st.ProbedHop(F, 0.132, 1.0, True, 1.0, float(a.mean()), float(a.std(ddof=1)),
                           5.0, 50.0, tuple(advances), (True,) * len(advances))

    here_probes = [h((0.45, 0.5, 0.55, 0.5)), h((0.1, 0.12, 0.11, 0.09), F=2.0)]
    monkeypatch.setattr(st, "probe_stall_hops", lambda sim, settle, **kw: here_probes)
    calls = []

    def prior():
        calls.append(1)
        return [h((0.2, 1.0, 0.4, 0.9))]

    without = st.StallHopper("time", choice="two-sd")
    assert without.choose(None, 1.0, 0.7, 0, 0.1).F_Md == 14.31
    hopper = st.StallHopper("time", prior, "two-sd")
    got = hopper.choose(None, 1.0, 0.7, 0, 0.1)
    assert got.F_Md == 2.0 and calls == [1]
    hopper.choose(None, 1.0, 0.7, 1, 0.1)
    assert calls == [1] and len(hopper.earlier) == 3   # the prior, then each stall's


def test_class_hop_probes_run_on_the_class_grounds_and_are_cached(monkeypatch, tmp_path):
    monkeypatch.setenv("BIMODAL_CACHE_DIR", str(tmp_path))
    seen = []

    def spy(sim, settle, phases=4, hops=()):
        seen.append((sim.config.terrain.seed, phases, hops))
        return [st.ProbedHop(4.0, 0.132, 1.0, True, 1.0, 0.1, 0.01, 1.0, 10.0, (0.1,), (True,))]

    monkeypatch.setattr(st, "probe_stall_hops", spy)
    s = overpredicting_map()
    rough = dataclasses.replace(s, config=s.config.replace(**{
        "terrain.kind": "rough", "terrain.rms": 0.001, "terrain.correlation_length": 0.01}))
    from bimodal.planning.surrogate import CLASS_SEEDS

    a = st.class_hop_probes(rough, 1.0)
    assert [x[0] for x in seen] == list(CLASS_SEEDS[:st.CLASS_GROUNDS]) and len(a) == 2
    b = st.class_hop_probes(rough, 1.0)
    assert len(seen) == 2 and a == b and len(list(tmp_path.glob("plan-class-hops-*"))) == 1
