"""The planner: cached surrogate, closed-loop execution, inputs checked before any work.

The default-suite tests use a tiny map (12 cells); the claims of docs/planning.md (1.0 m
within 5 %, 0.05 m within 2 mm, the comparison with the naive policies) run on the
default map and are marked slow.
"""

import json
import math

import pytest

from bimodal import ConfigError, hopping_preset
from bimodal.planning import (
    Policy,
    SurrogateGrid,
    load_or_build,
    naive_crawl,
    naive_hop,
    plan,
    run_closed_loop,
)
from bimodal.planning import surrogate as sg

TINY = SurrogateGrid(forces=(0.25, 1.0), torques=(0.003,), brake_times=(0.5, 1.0, 2.0),
                     phases=2)


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    import os

    os.environ["BIMODAL_CACHE_DIR"] = str(tmp_path_factory.mktemp("cache"))
    try:
        yield load_or_build(hopping_preset(), TINY, executor="serial")
    finally:
        del os.environ["BIMODAL_CACHE_DIR"]


def test_surrogate_has_mean_spread_and_risk(tiny):
    assert tiny.d_mean.shape == (2, 1, 3)
    assert (tiny.d_sd >= 0).all() and ((tiny.p_tip >= 0) & (tiny.p_tip <= 1)).all()
    # a longer drive at the same force goes further (the map is not noise)
    assert tiny.d_mean[1, 0, 2] > tiny.d_mean[1, 0, 0]
    assert (tiny.e_mean > 0).all()


def test_cache_is_used_and_keyed_by_the_config(tiny, monkeypatch):
    import os

    monkeypatch.setenv("BIMODAL_CACHE_DIR", str(sg.Path(tiny.source).parent))
    assert os.path.exists(tiny.source)

    def no_build(*a, **k):
        raise AssertionError("the cached map should have been used")

    monkeypatch.setattr(sg, "build_map", no_build)
    again = load_or_build(hopping_preset(), TINY)
    assert again.key == tiny.key and (again.d_mean == tiny.d_mean).all()
    other = hopping_preset().replace(**{"environment.gravity": 2e-3})
    assert sg.map_key(other, TINY) != tiny.key
    # a map built by other kernels is not reused
    monkeypatch.setattr("bimodal.core.source_digest", lambda: "other kernels")
    assert sg.map_key(hopping_preset(), TINY) != tiny.key
    monkeypatch.undo()
    monkeypatch.setenv("BIMODAL_CACHE_DIR", str(sg.Path(tiny.source).parent))
    monkeypatch.setattr(sg, "build_map", no_build)
    with pytest.raises(AssertionError, match="cached map"):
        load_or_build(other, TINY)


def test_closed_loop_plan_runs_and_reports(tiny):
    res = plan(hopping_preset(), 0.03, minimize="energy", tolerance=5e-3, surrogate=tiny)
    assert res.segments and res.status in ("reached", "short", "overshot", "tipped",
                                           "max-segments")
    assert res.reached_m == pytest.approx(sum(s.advanced_m for s in res.segments), abs=1e-9)
    assert res.time_s == pytest.approx(sum(s.duration for s in res.segments))
    assert res.energy_J == pytest.approx(sum(s.energy_J for s in res.segments), rel=1e-9)
    df = res.to_pandas()
    assert len(df) == len(res.segments) and {"F_Md", "T_Md", "advanced_m"} <= set(df)
    d = json.loads(json.dumps(res.to_dict()))
    assert {"reached_m", "time_s", "energy_J", "segments", "forecast"} <= set(d)
    fc = d["forecast"]   # the predicted arrival of the plan the trip started with
    assert 0.0 <= fc["p_reached"] <= 1.0 and len(fc["error_m"]) == len(fc["quantiles"])
    assert fc["error_m"] == sorted(fc["error_m"])
    fig = res.plot()   # views/plotting_plan.plot_plan: four panels and the legend's axes
    assert len(fig.axes) == 5


def test_replanning_uses_the_measured_state(tiny):
    # each segment is chosen for the distance then left, so the recorded remaining
    # distances are the target minus the sum of what the segments really moved
    pol = Policy(tiny, 0.05, "time", 2e-3)
    res = run_closed_loop(pol, 0.05)
    done = 0.0
    for s in res.segments:
        done += s.advanced_m
        assert s.remaining_m == pytest.approx(0.05 - done, abs=1e-12)


def test_a_trip_that_does_not_stall_is_unchanged(tiny, monkeypatch):
    from bimodal.planning import stall

    def no_probe(*a, **k):
        raise AssertionError("no stall here: nothing to probe")

    monkeypatch.setattr(stall, "probe_stall_hops", no_probe)
    for seed in (0, 1):
        pol = Policy(tiny, 0.05, "time", 2e-3)
        on = run_closed_loop(pol, 0.05, seed=seed, with_forecast=False)   # the default
        off = run_closed_loop(pol, 0.05, seed=seed, with_forecast=False, stall_hops=False)
        assert on.segments == off.segments and on.stalls == [] and on.status == off.status
        assert on.reached_m == off.reached_m and on.energy_J == off.energy_J


def test_naive_policies_run(tiny):
    c = naive_crawl(tiny, 0.03, 2e-3)
    h = naive_hop(tiny, 0.03, 2e-3)
    assert c.policy == "naive-crawl" and h.policy == "naive-hop"
    assert c.reached_m > 0.0 and math.isfinite(h.energy_J)


@pytest.mark.parametrize("kwargs, match", [
    ({"distance": -1.0}, "distance = -1.0 is out of range"),
    ({"distance": 1.0, "minimize": "speed"}, "minimize = 'speed'"),
    ({"distance": 1.0, "tolerance": 2.0}, "tolerance = 2.0 is out of range"),
])
def test_bad_input_is_refused_before_any_work(kwargs, match, monkeypatch):
    def no_build(*a, **k):
        raise AssertionError("built a map for bad input")

    monkeypatch.setattr(sg, "build_map", no_build)
    distance = kwargs.pop("distance")
    with pytest.raises(ConfigError, match=match):
        plan(hopping_preset(), distance, **kwargs)


def test_cli_refuses_bad_input_in_one_line(tmp_path):
    from typer.testing import CliRunner

    from bimodal.cli.app import app

    r = CliRunner().invoke(app, ["plan", "--distance", "0"])
    assert r.exit_code == 2 and "distance = 0.0 is out of range" in r.output
    r = CliRunner().invoke(app, ["plan", "--distance", "1", "--out", str(tmp_path / "p.txt")])
    assert r.exit_code == 2 and "--out" in r.output and ".json" in r.output


# --- the claims of docs/planning.md, on the default map (about 2 min to build once) ----

@pytest.fixture(scope="module")
def full():
    return load_or_build(hopping_preset(), max_workers=2)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_one_metre_within_5_percent(full, seed):
    for objective in ("time", "energy"):
        res = run_closed_loop(Policy(full, 1.0, objective, 2e-3), 1.0, seed=seed)
        assert abs(res.error_m) <= 0.05, (objective, res.to_dict())


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_five_centimetres_within_2_mm_energy_minimal(full, seed):
    # the time-minimal plan: tests/test_plan_tail.py (10 held-out seeds)
    res = run_closed_loop(Policy(full, 0.05, "energy", 2e-3), 0.05, seed=seed)
    assert abs(res.error_m) <= 2e-3, res.to_dict()


@pytest.mark.slow
@pytest.mark.parametrize("dist", [1.0, 0.05])
def test_objectives_and_naive_policies(full, dist):
    t = run_closed_loop(Policy(full, dist, "time", 2e-3), dist)
    e = run_closed_loop(Policy(full, dist, "energy", 2e-3), dist)
    assert e.energy_J < t.energy_J
    if dist == 1.0:  # at 0.05 m the times crossed with the previous geometry (docs/planning.md)
        assert t.time_s < e.time_s
    for naive in (naive_crawl(full, dist, 2e-3), naive_crawl(full, dist, 2e-3, torque=0.003),
                  naive_hop(full, dist, 2e-3)):
        # no naive policy ends within 5 % of the target: it tips over or overshoots
        assert abs(naive.error_m) > 0.05 * dist
        assert e.energy_J < naive.energy_J


@pytest.mark.slow
def test_cli_plan_json_and_out(full, tmp_path):
    from typer.testing import CliRunner

    from bimodal.cli import app

    out = tmp_path / "trip.json"
    r = CliRunner().invoke(app, ["plan", "--distance", "0.05", "--minimize", "energy", "--json",
                                 "--out", str(out)])
    assert r.exit_code == 0, r.output
    payload = json.loads(r.output.strip().splitlines()[-1])
    assert {"reached_m", "time_s", "energy_J", "segments", "forecast"} <= set(payload)
    assert abs(payload["reached_m"] - 0.05) <= 2e-3
    assert json.loads(out.read_text())["reached_m"] == payload["reached_m"]
    assert out.with_suffix(".png").stat().st_size > 10000
