"""The hop choice weighed against the trip's success band (planning/hop_choice.py, issue 24):
the landing odds from the pooled probes, the stall hop and the re-probed obstacle hop it
picks where the mean + 2 sd rule picks another, and the option's one-line errors.

Fast: synthetic probe lists only; the trips it changes are benchmarks/plan_rough.py and
benchmarks/plan_course.py (docs/planning.md).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from bimodal import ConfigError, hopping_preset
from bimodal.planning import course_hops as ch
from bimodal.planning import hop_choice as hc
from bimodal.planning import stall as st


def stall_hop(F: float, advances: tuple[float, ...], ok: tuple[bool, ...] | None = None,
              dur: float = 50.0) -> st.ProbedHop:
    a = np.array(advances)
    ok = (True,) * len(a) if ok is None else ok
    return st.ProbedHop(F, 0.132, 1.0, True, sum(ok) / len(ok), float(a.mean()),
                       float(a.std(ddof=1)), 5.0, dur, tuple(advances), ok)


def obstacle_hop(F: float, advances: tuple[float, ...], p: float = 1.0,
                 dur: float = 50.0) -> ch.ProbedHop:
    a = np.array(advances)
    return ch.ProbedHop(F, 0.08, 1.0, True, p, float(a.mean()), float(a.std(ddof=1)), 5.0, dur,
                      tuple(advances), ())


def gauss_over(u: float, m: float, s: float) -> float:
    return 0.5 * math.erfc((u - m) / (s * math.sqrt(2.0)))


def test_the_odds_are_never_safer_than_the_gaussian_and_see_a_heavy_tail():
    here = (0.10, 0.12, 0.08, 0.10)
    m, s = float(np.mean(here)), float(np.std(here, ddof=1))
    p_over, p_in = hc.landing_odds(here, here, 0.09, 0.05)
    assert p_over >= gauss_over(0.14, m, s) * (1 - 1e-12)
    assert p_over < 0.02 and p_in > 0.95          # 0.08-0.12 m all inside 0.04-0.14 m
    # the same four here, and earlier stalls' probes of the command: 35 more alike and one
    # that ran on 0.5 m; the Gaussian of the pooled sd puts 0.4 m at 3.7 sd, the one probe
    # past it counts more (heavy tail)
    pool = (*here, *(here * 9), 0.6)
    p_over2, _ = hc.landing_odds(here, pool, 0.35, 0.05)
    z = np.array(pool) - np.mean(pool) + m
    g = gauss_over(0.40, m, float(np.std(pool, ddof=1)))
    assert int(np.sum(z > 0.40)) == 1 and g < 1e-3
    assert p_over2 == pytest.approx((1 + 2 * g) / (len(pool) + 2))
    # far short of the target: no chance past it, none in it
    assert hc.landing_odds(here, here, 1.0, 0.05) == (0.0, 0.0)
    # one probe (past 0.08 m) with a sd floor: the Gaussian of that sd, and the one probe
    # shrunk toward it
    p1, _ = hc.landing_odds((0.1,), (), 0.05, 0.03, sd=0.02)
    g1 = gauss_over(0.08, 0.1, 0.02)
    assert p1 == pytest.approx((1 + 2 * g1) / 3) and p1 > g1


def test_near_the_goal_band_hops_into_the_band_where_two_sd_finds_none():
    # 90 mm short (in a 1 m trip's 50 mm band: 40-140 mm is in), a 1 N hop probed
    # 70-130 mm: two-sd's mean + 2 sd (0.157 m) is past the target, so it stays stuck
    small = stall_hop(1.0, (0.07, 0.10, 0.13, 0.10))
    big = stall_hop(10.0, (0.5, 0.6, 0.55, 0.52), dur=60.0)
    assert st.choose_stall_hop([small, big], 0.09, "time", choice="two-sd") is None
    assert st.choose_stall_hop([small, big], 0.09, "time", choice="band", band=0.05) == small
    # within the band already: no hop (any can only leave it)
    assert st.choose_stall_hop([small], 0.05, "time", choice="band", band=0.05) is None
    assert st.choose_stall_hop([small], -0.01, "time", choice="band", band=0.05) is None
    # the pooled success must reach one half too
    failed = stall_hop(1.0, (0.07, 0.10, 0.13, 0.10), ok=(False,) * 4)
    assert st.choose_stall_hop([small], 0.09, "time", [[failed], [failed]], choice="band",
                               band=0.05) is None


def test_band_refuses_a_hop_whose_pooled_probes_ran_past_the_band():
    # here 0.30 +- 0.02 m, 0.5 m of room: two-sd takes it (0.34 < 0.5); earlier stalls'
    # probes of it ran on to 0.8-1.0 m in 3 of 12, past 0.5 + 0.05 m once shifted
    here = stall_hop(14.31, (0.28, 0.30, 0.32, 0.30))
    wide = stall_hop(14.31, (0.30, 0.31, 0.29, 0.9), ok=(True,) * 4)
    wide2 = stall_hop(14.31, (0.30, 1.0, 0.28, 0.8))
    assert st.choose_stall_hop([here], 0.5, "time", choice="two-sd") == here
    # two-sd pools the spread too: with the run-on it refuses as well; band refuses by its
    # estimated chance past the band
    p_over, _ = hc.landing_odds(here.advances, (*here.advances, *wide.advances,
                                                *wide2.advances), 0.5, 0.05)
    assert p_over > hc.BAND_MAX_OVER
    assert st.choose_stall_hop([here], 0.5, "time", [[wide], [wide2]], choice="band",
                               band=0.05) is None
    # a smaller hop whose probes all stay short is taken instead (progress, not arrival)
    small = stall_hop(2.0, (0.15, 0.17, 0.16, 0.14))
    got = st.choose_stall_hop([here, small], 0.5, "time", [[wide], [wide2]], choice="band",
                              band=0.05)
    assert got == small


def test_band_prefers_an_arrival_over_a_cheaper_hop_that_only_advances():
    # 0.4 m left: a 0.2 m hop is cheaper per metre, a 0.4 m one lands in the band
    arrive = stall_hop(6.0, (0.38, 0.40, 0.42, 0.40), dur=80.0)       # 200 s/m
    advance = stall_hop(2.0, (0.19, 0.20, 0.21, 0.20), dur=20.0)      # 100 s/m
    assert st.choose_stall_hop([arrive, advance], 0.4, "time", choice="band",
                               band=0.05) == arrive
    # two-sd: the arrival's mean + 2 sd (0.43 m) is past the target: the advance
    assert st.choose_stall_hop([arrive, advance], 0.4, "time", choice="two-sd") == advance
    # far from the goal no hop arrives: the cheapest per metre, as two-sd
    assert st.choose_stall_hop([arrive, advance], 2.0, "time", choice="band",
                               band=0.05) == advance


def _stall_series(monkeypatch, choice, stalls, probes):
    """A StallHopper of ``choice`` (1 m trip, 50 mm band) at stalls (x_m, room_m), its probes
    ``probes`` (counting the calls): the hops it chose."""
    calls = []
    monkeypatch.setattr(st, "probe_stall_hops", lambda sim, settle: calls.append(1) or probes)
    hopper = st.StallHopper("time", choice=choice, band=0.05)
    got = [hopper.choose(None, 2.0, room, k, x) for k, (x, room) in enumerate(stalls)]
    return got, hopper, len(calls)


def test_band_escape_hops_out_of_a_place_stalled_three_times(monkeypatch):
    # terrain seed 0's trip under "band": stuck 62-65 mm short ten times; the 1 N hop probes
    # about 95 +- 36 mm there, so P(past 63 + 50 mm) is about 0.3 > 0.1 and no hop fits
    one = stall_hop(1.0, (0.06, 0.09, 0.14, 0.095))
    p_over, _ = hc.landing_odds(one.advances, one.advances * 3, 0.063, 0.05)
    assert hc.BAND_MAX_OVER < p_over < 1 - hc.BAND_ARRIVAL
    stuck = [(0.937, 0.063), (0.935, 0.065), (0.937, 0.063), (0.938, 0.062)]
    got, hopper, n = _stall_series(monkeypatch, "band", stuck, [one])
    assert got == [None] * 4 and n == 4
    got, hopper, n = _stall_series(monkeypatch, "band-escape", stuck, [one])
    assert got == [None, None, one, None] and n == 4
    assert [s.get("escape", False) for s in hopper.stalls] == [False, False, True, False]
    # the streak starts again after the hop: the fourth stall is the first of a new one
    assert hopper.stuck(0.938, 0.062) is False
    # stalls a band or more apart are progress, not a place the crawls cannot leave
    def stuck_after(earlier):
        h = st.StallHopper("time", choice="band-escape", band=0.05)
        h.stalls = [{"x_m": x, "room_m": 1.0 - x, "hop": None} for x in earlier]
        return h.stuck(0.937, 0.063)

    assert stuck_after([0.93, 0.935]) and not stuck_after([0.88, 0.935])
    assert not stuck_after([0.935])                 # two stalls are not yet three
    assert not stuck_after([0.96, 0.935])           # one inside the band
    # a hop more likely to tip or to run past the band than not is still refused
    wild = stall_hop(1.0, (0.06, 0.09, 0.14, 0.095), ok=(True, True, False, False))
    assert hc.escape_odds(0.5, p_over) < hc.BAND_ARRIVAL
    got, _, _ = _stall_series(monkeypatch, "band-escape", stuck[:3], [wild])
    assert got == [None] * 3


def test_band_escape_does_not_probe_inside_the_band(monkeypatch):
    one = stall_hop(1.0, (0.06, 0.09, 0.14, 0.095))
    got, hopper, n = _stall_series(monkeypatch, "band-escape", [(0.96, 0.04), (0.99, 0.01)],
                                   [one])
    assert got == [None, None] and n == 0
    assert [s["probes"] for s in hopper.stalls] == [[], []]
    # "band" probes there (and takes no hop): the tables measured with it stay as they are
    got, _, n = _stall_series(monkeypatch, "band", [(0.96, 0.04)], [one])
    assert got == [None] and n == 1


def test_the_obstacle_hop_under_band():
    # 0.4 m left: 10 N lands in the band, 14.31 N (quicker) only advances; both cleared
    arrive = obstacle_hop(10.0, (0.38, 0.40, 0.42, 0.40), dur=60.0)
    short = obstacle_hop(14.31, (0.10, 0.12, 0.11, 0.09), dur=40.0)
    assert ch.choose_obstacle_hop([arrive, short], 0.4, "time", choice="band",
                                  band=0.05) == arrive
    assert ch.choose_obstacle_hop([arrive, short], 0.4, "time", choice="two-sd") == short
    # none fits: the one least likely past the band (the robot must get over)
    far = obstacle_hop(10.0, (0.6, 0.7, 0.65, 0.7))
    farther = obstacle_hop(14.31, (0.8, 0.9, 0.85, 0.9))
    assert ch.choose_obstacle_hop([farther, far], 0.4, "time", choice="band",
                                  band=0.05) == far
    # the earlier probes of a command are pooled: 10 N ran on before, 14.31 N did not
    earlier = [((10.0, 0.08), (0.4, 0.9, 1.0, 0.4, 0.95, 0.42))]
    assert ch.choose_obstacle_hop([arrive, short], 0.4, "time", earlier, choice="band",
                                  band=0.05) == short
    # the most successful first, whatever the band says
    unsure = obstacle_hop(10.0, (0.38, 0.40, 0.42, 0.40), p=0.5)
    assert ch.choose_obstacle_hop([unsure, short], 0.4, "time", choice="band",
                                  band=0.05) == short
    assert ch.choose_obstacle_hop([obstacle_hop(10.0, (0.3, 0.4), p=0.0)], 1.0, "time",
                                  choice="band", band=0.05) is None


@pytest.mark.parametrize("call, match", [
    (lambda: hc.check_hop_choice("gauss"),
     r"hop_choice = 'gauss' is not known: choose one of band, band-escape, two-sd"),
    (lambda: hc.resolve_band(0.5, 0.2, 0.002),
     r"band = 0.5 is out of range: must be between the tolerance \(0.002 m\) and the"
     r" distance \(0.2 m\)"),
    (lambda: hc.resolve_band(0.001, 1.0, 0.002), r"band = 0.001 is out of range"),
    (lambda: hc.resolve_band(math.nan, 1.0, 0.002), r"band = nan is out of range"),
    (lambda: st.StallHopper("time", choice="two_sd"), r"hop_choice = 'two_sd' is not known"),
    (lambda: st.choose_stall_hop([], 1.0, "time", choice="x"), r"hop_choice = 'x'"),
])
def test_bad_choices_and_bands_are_one_line(call, match):
    with pytest.raises(ConfigError, match=match) as e:
        call()
    assert "\n" not in str(e.value)


def test_the_band_defaults_to_five_per_cent_of_the_distance():
    assert hc.resolve_band(None, 0.9, 0.002) == pytest.approx(0.045)
    assert hc.resolve_band(0.01, 0.9, 0.002) == 0.01
    # a short trip's 5 % under the tolerance: the tolerance
    assert hc.resolve_band(None, 0.05, 0.005) == 0.005


def test_the_entry_points_refuse_a_bad_choice_before_any_work(monkeypatch, tmp_path):
    from bimodal.planning import plan
    from bimodal.planning import terrain_plan as tp
    from test_plan_stall import overpredicting_map

    monkeypatch.setenv("BIMODAL_CACHE_DIR", str(tmp_path))   # no map may be built
    with pytest.raises(ConfigError, match="hop_choice = 'best' is not known"):
        plan(hopping_preset(), 0.5, hop_choice="best")
    with pytest.raises(ConfigError, match="hop_choice = 'best' is not known"):
        tp.plan_course(hopping_preset(), 0.5, hop_choice="best")
    course = tp.Course(hopping_preset(), 1.0, 0.0, overpredicting_map(), [])
    with pytest.raises(ConfigError, match="hop_choice = 1 is not known"):
        tp.run_course(course, hop_choice=1)
    with pytest.raises(ConfigError, match=r"band = 2\.0 is out of range"):
        tp.run_course(course, band=2.0)
    assert not list(tmp_path.iterdir())


def test_the_command_line_passes_the_choice_and_refuses_a_bad_one(monkeypatch, tmp_path):
    from test_plan_stall import plan_with_a_stand_in_trip

    code, out, err, seen = plan_with_a_stand_in_trip(
        monkeypatch, tmp_path, ["plan", "--distance", "0.5", "--json", "--stall-hops",
                                "--hop-choice", "band"])
    assert code == 0, (out, err)
    assert seen["hop_choice"] == "band" and seen["stall_hops"] is True
    code, out, err, _ = plan_with_a_stand_in_trip(
        monkeypatch, tmp_path, ["plan", "--distance", "0.5", "--hop-choice", "gauss"])
    assert code != 0
    assert "hop_choice = 'gauss' is not known: choose one of band, band-escape, two-sd" in err
    assert len(err.strip().splitlines()) == 1
