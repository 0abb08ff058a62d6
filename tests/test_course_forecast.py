"""The forecast of a course trip's arrival (planning/course_forecast.py, issue 24): the
plan's crawls and probed hops sampled before the trip. A tiny crawl map (as in
tests/test_plan_terrain.py) and obstacles whose probe results are given."""

import os

import pytest

from bimodal import ConfigError, hopping_preset
from bimodal.planning import SurrogateGrid, load_or_build
from bimodal.planning import terrain_plan as tp
from bimodal.planning.course_forecast import CourseForecast, forecast_course

TINY = SurrogateGrid(forces=(0.25, 1.0), torques=(0.003,), brake_times=(0.5, 1.0, 2.0),
                     phases=2)


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    d = tmp_path_factory.mktemp("cache")
    os.environ["BIMODAL_CACHE_DIR"] = str(d)
    try:
        yield load_or_build(hopping_preset(), TINY, executor="serial")
    finally:
        del os.environ["BIMODAL_CACHE_DIR"]


def _course(s, distance=0.25, p_success=1.0, advance=0.1, sd=0.01, hop=True,
            passable=False):
    cfg = hopping_preset().replace(**{"terrain.kind": "step", "terrain.step_height": 0.01,
                                      "terrain.step_x": 0.12})
    h = tp.HopChoice(2.0, 0.05, tp.full_ramp(cfg, 2.0, 0.05), 0.02, p_success, advance, sd,
                     0.4, 20.0) if hop else None
    forces = tuple(s.grid.forces) if passable else ()
    ob = tp.Obstacle(0.12, 0.01, forces, {f"{f:g}": float(passable) for f in s.grid.forces},
                     h)
    return tp.Course(cfg, distance, tp.start_x(cfg), s, [ob])


def _forecast(course, **kw):
    x0 = course.x0
    return forecast_course(course, "time", x0, tp._front(course.config), 5e-3, **kw)


def test_the_trip_carries_its_forecast_and_is_the_same_without_it(tiny):
    # crawls only (a passable step): the hop's segment would cost seconds, and the
    # forecast's crawl MDPs are what could have leaked into the trip's
    course = _course(tiny, passable=True)
    a = tp.run_course(course, tolerance=5e-3, max_segments=3)
    b = tp.run_course(course, tolerance=5e-3, max_segments=3, with_forecast=False)
    assert len(a.segments) == 3
    assert [(g.kind, g.F_Md, g.T_Md, g.t_brake, g.advanced_m) for g in a.segments] == \
        [(g.kind, g.F_Md, g.T_Md, g.t_brake, g.advanced_m) for g in b.segments]
    assert isinstance(a.forecast, CourseForecast) and b.forecast is None
    d = a.to_dict()["forecast"]
    assert d["band_m"] == pytest.approx(0.05 * 0.25)
    assert 0.0 <= d["p_within_band"] <= 1.0 and d["p_blocked"] == 0.0
    # the baselines have no plan to forecast
    assert tp.run_course(course, mode="crawl-only", max_segments=1).forecast is None
    with pytest.raises(ConfigError, match="with_forecast"):
        tp.run_course(course, with_forecast="yes")


def test_the_forecast_is_deterministic(tiny):
    course = _course(tiny)
    assert _forecast(course) == _forecast(course)
    assert _forecast(course, seed=1) != _forecast(course)


def test_a_hop_that_fails_half_its_probes_fails_half_the_trips(tiny):
    fc = _forecast(_course(tiny, p_success=0.5))
    # 4,000 samples: the standard error of a half is 0.008
    assert fc.p_tipped == pytest.approx(0.5, abs=0.03)
    assert fc.p_within_band <= 1.0 - fc.p_tipped + 1e-12
    assert _forecast(_course(tiny, p_success=1.0)).p_tipped == 0.0


def test_an_obstacle_no_hop_clears_blocks_every_trip(tiny):
    fc = _forecast(_course(tiny, hop=False))
    assert fc.p_blocked == 1.0 and fc.p_short == 1.0
    assert fc.p_within_band == 0.0 and fc.p_reached == 0.0


def test_a_hop_that_lands_past_the_goal_overshoots(tiny):
    course = _course(tiny, distance=0.25, advance=0.5, sd=0.0)
    fc = _forecast(course)
    assert fc.p_overshot == 1.0 and fc.p_within_band == 0.0
    assert fc.error_m[0] > 0.1          # every sample past the goal by the hop's excess
    # a wider landing spread reaches further past the band
    narrow = _forecast(_course(tiny, advance=0.1, sd=0.005))
    wide = _forecast(_course(tiny, advance=0.1, sd=0.2))
    assert wide.p_overshot > narrow.p_overshot
    assert wide.interval()[1] > narrow.interval()[1]


def test_every_sample_ends_one_way(tiny):
    # reached, past, short or failed: the four add up, a blocked sample counts as short
    # and the band's arrivals contain the tolerance's
    for course in (_course(tiny), _course(tiny, p_success=0.5, sd=0.2), _course(tiny, hop=False),
                   _course(tiny, advance=0.5, sd=0.0)):
        fc = _forecast(course)
        assert fc.p_reached + fc.p_overshot + fc.p_short + fc.p_tipped == pytest.approx(1.0)
        assert fc.p_blocked <= fc.p_short
        assert fc.p_reached <= fc.p_within_band <= 1.0 - fc.p_tipped


# --- a ground that may block the way is planned as a course -----------------------------

def test_the_1d_planner_refuses_a_ground_with_obstacles(tiny):
    # it does not look ahead: on a step it crawled into the face (-534 mm of 0.9 m)
    from bimodal.planning import plan

    for kind in ("step", "profile"):
        cfg = hopping_preset().replace(**{"terrain.kind": kind})
        with pytest.raises(ConfigError, match=rf"terrain.kind = '{kind}'.*plan_course"):
            plan(cfg, 0.9, surrogate=tiny)
    # the closed loop under it too (config= the trip's ground)
    from bimodal.planning import Policy, run_closed_loop

    step = hopping_preset().replace(**{"terrain.kind": "step"})
    with pytest.raises(ConfigError, match=r"terrain.kind = 'step'.*plan_course"):
        run_closed_loop(Policy(tiny, 0.1, "time", 2e-3), 0.1, config=step)


def test_the_cli_takes_a_set_step_to_the_course_planner():
    from inprocess import run_main

    code, _out, err = run_main(["plan", "--distance", "0.9", "--set", "terrain.kind=step",
                               "--stall-hops"])
    assert code == 2 and "--stall-hops is not taken" in err and "step or profile" in err
    assert len(err.strip().splitlines()) == 1
