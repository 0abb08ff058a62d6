"""The terrain-aware planner (issue 24): crawl where crawling passes, hop before what it
cannot pass, re-plan from the measured state; its CLI and its one-line errors.

The default-suite tests use a tiny crawl map (6 cells, 2 phases) and obstacles whose
probe results are given, so no probe runs; the probes themselves run in the slow test.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from bimodal import ConfigError, hopping_preset
from bimodal.planning import SurrogateGrid, load_or_build
from bimodal.planning import obstacle_probe as op
from bimodal.planning import terrain_plan as tp
from inprocess import run_main

TINY = SurrogateGrid(forces=(0.25, 1.0), torques=(0.003,), brake_times=(0.5, 1.0, 2.0),
                     phases=2)
SRC = str(Path(__file__).resolve().parents[1] / "src")


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    d = tmp_path_factory.mktemp("cache")
    os.environ["BIMODAL_CACHE_DIR"] = str(d)
    try:
        yield d
    finally:
        del os.environ["BIMODAL_CACHE_DIR"]


@pytest.fixture(scope="module")
def tiny(cache):
    return load_or_build(hopping_preset(), TINY, executor="serial")


def _step(height=0.01, x=0.12):
    return hopping_preset().replace(**{"terrain.kind": "step", "terrain.step_height": height,
                                       "terrain.step_x": x})


def _course(s, cfg, distance, passable):
    hop = tp.HopChoice(2.0, 0.05, tp.full_ramp(cfg, 2.0, 0.05), 0.02, 1.0, 0.1, 0.01, 0.4,
                       20.0)
    x, h = cfg.terrain.step_x, cfg.terrain.step_height
    forces = s.grid.forces if passable else ()
    ob = tp.Obstacle(x, h, tuple(forces), {f"{f:g}": float(passable) for f in s.grid.forces},
                     hop)
    return tp.Course(cfg, distance, tp.start_x(cfg), s, [ob])


def test_obstacles_are_found_on_the_ground_ahead():
    cfg = _step(0.01, 0.3)
    assert tp.obstacles_ahead(cfg, 0.0, 0.9) == [(0.3, 0.01)]
    assert tp.obstacles_ahead(cfg, 0.31, 0.9) == []
    assert tp.obstacles_ahead(_step(0.001, 0.3), 0.0, 0.9) == []   # texture, not an obstacle
    assert tp.obstacles_ahead(hopping_preset(), 0.0, 0.9) == []
    assert tp.ground_class(cfg).terrain.kind == "flat"


def test_obstacles_of_a_profile(tmp_path):
    f = tmp_path / "ground.csv"
    f.write_text("x,y\n-1,0\n0.399,0\n0.401,0.02\n2,0.02\n")
    cfg = hopping_preset().replace(**{"terrain.kind": "profile", "terrain.file": str(f)})
    (x, rise), = tp.obstacles_ahead(cfg, 0.0, 1.0)
    assert x == pytest.approx(0.4, abs=6e-3) and rise == pytest.approx(0.02, abs=1e-3)


@pytest.fixture(scope="module")
def step_trip(tiny):
    """The planned trip to 0.25 m over an impassable 10 mm step, run once for the two tests
    below (each ran its own copy, 8 and 6 segments of the same trip: 18 s), with every
    distance the planner's policy was asked for recorded."""
    asked = []
    best = tp.Policy.best

    def spy(self, r):
        asked.append(r)
        return best(self, r)

    cfg = _step()
    course = _course(tiny, cfg, 0.25, passable=False)
    tp.Policy.best = spy
    try:
        res = tp.run_course(course, mode="planned", tolerance=5e-3, max_segments=8)
    finally:
        tp.Policy.best = best
    return cfg, course, res, asked


def test_planner_hops_before_an_impassable_step_and_crawls_before_it(step_trip):
    cfg, course, res, _ = step_trip
    kinds = [s.kind for s in res.segments]
    assert "hop" in kinds, res.to_dict()
    k = kinds.index("hop")
    assert all(x == "crawl" for x in kinds[:k])
    # it took off before the step's face, from about the probed gap
    front = tp._front(cfg)
    x_takeoff = course.x0 + sum(s.advanced_m for s in res.segments[:k])
    assert x_takeoff + front < cfg.terrain.step_x
    assert cfg.terrain.step_x - (x_takeoff + front) == pytest.approx(0.02, abs=0.012)
    assert res.segments[k].F_Md == 2.0 and res.segments[k].T_Md == 0.05


def test_planner_crawls_where_crawling_passes(tiny):
    course = _course(tiny, _step(), 0.05, passable=True)
    res = tp.run_course(course, mode="planned", tolerance=5e-3, max_segments=8)
    assert res.segments and all(s.kind == "crawl" for s in res.segments)


def test_replanning_uses_the_reached_state(step_trip):
    cfg, _, res, asked = step_trip
    assert asked
    target = cfg.terrain.step_x - tp._front(cfg) - 0.02
    goal = res.result.data["x"].values[0] + 0.25
    x = res.result.data["x"].values[0]
    positions = [x]
    for s in res.segments:
        x += s.advanced_m
        positions.append(x)
        assert s.remaining_m == pytest.approx(goal - x, abs=1e-12)
    # every crawl decision was asked for the distance from a measured position to the
    # take-off point or the goal
    for r in asked:
        assert any(abs(r - (target - p)) < 1e-12 or abs(r - (goal - p)) < 1e-12
                   for p in positions), r


@pytest.mark.parametrize("landing", [True, False])
def test_the_planned_hop_lands_with_the_controller_and_the_baselines_without(tiny, monkeypatch,
                                                                            landing):
    calls = []

    def spy(sim, F, T, t_brake, settle, ctl=None):
        calls.append((F, T))
        op._segment(sim, F, T, t_brake, settle)   # fast stand-in: the hop itself is not tested

    monkeypatch.setattr(op, "controlled_hop", spy)
    course = _course(tiny, _step(), 0.25, passable=False)
    course.landing = landing
    # reprobe off: its probes (tests/test_plan_course_hops.py) would call the spy too
    res = tp.run_course(course, mode="planned", tolerance=5e-3, max_segments=6, reprobe=False)
    hops = [(s.F_Md, s.T_Md) for s in res.segments if s.kind == "hop"]
    assert hops and calls == (hops if landing else [])
    calls.clear()
    res = tp.run_course(course, mode="hop-only", tolerance=5e-3, max_segments=1)
    assert [s.kind for s in res.segments] == ["hop"] and calls == []


def test_the_best_hop_stops_short_of_the_goal():
    # two hops that clear the step from every phase: the quicker one would carry the
    # robot past the goal (take-off 0.2 m + 0.7 +- 0.05 m > 0.8 m), so the other is chosen
    far = tp.HopChoice(14.31, 0.132, 0.3, 0.02, 1.0, 0.7, 0.05, 3.0, 50.0)
    near = tp.HopChoice(10.0, 0.08, 0.3, 0.02, 1.0, 0.4, 0.05, 3.0, 60.0)
    ob = tp.Obstacle(0.3, 0.03, (), {}, far, (far, near))
    front = 0.08
    assert tp._short_of_goal(ob, 0.8, front, "time").hop == near
    assert tp._short_of_goal(ob, 1.2, front, "time").hop == far       # both fit: quicker
    assert tp._short_of_goal(ob, 0.5, front, "time").hop == far       # none fits: as probed


def test_baselines_run(tiny):
    course = _course(tiny, _step(), 0.05, passable=False)
    for mode in ("crawl-only", "hop-only", "scripted"):
        res = tp.run_course(course, mode=mode, tolerance=5e-3, max_segments=4)
        assert res.policy == mode and res.segments
    hop = tp.run_course(course, mode="hop-only", tolerance=5e-3, max_segments=1)
    assert [s.kind for s in hop.segments] == ["hop"]


def test_scripted_brakes_on_its_measured_speed_where_the_map_has_none(tiny):
    # the rough class map has no steady speed for the scripted pair (it calls it hopping):
    # the rule brakes on the speed of its last 2 s (a 0.05 m/s guess braked at once and the
    # trip hopped from the start)
    from dataclasses import replace

    cfg = _step()
    course = _course(replace(tiny, steady={}), cfg, 0.25, passable=False)
    res = tp.run_course(course, mode="scripted", tolerance=5e-3)
    first = res.segments[0]
    assert first.kind == "crawl" and first.t_brake > 2.0 and first.advanced_m > 0.01
    assert res.segments[1].kind == "hop"
    # (it brakes late on so short an approach: 67 mm for the 24 mm to the stop point, the
    # speed of the last 2 s lagging the ramp; the rough course's approaches are 0.2 m)


@pytest.mark.parametrize("kwargs, match", [
    ({"distance": 0.0}, r"distance = 0.0 is out of range: must be > 0 and <= 100 m"),
    ({"distance": 1.0, "mode": "fly"}, r"policy = 'fly' is not known: choose one of planned"),
    ({"distance": 1.0, "minimize": "fun"}, r"minimize = 'fun' is not known"),
])
def test_bad_course_input_is_one_line(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        tp.plan_course(hopping_preset(), **kwargs)


@pytest.mark.parametrize("text, match", [
    ("[terrain]\nkind = 'cliff'\n", "terrain.kind"),
    ("[terrain]\nkind = 'step'\nstep_height = 5.0\n", r"terrain.step_height = 5.0 .*0.5"),
    ("[motor]\nJ_M = 1\n", r"has \[motor\]: a terrain file holds only a \[terrain\] table"),
    ("kind = 'step'\n", r"has no \[terrain\] table"),
    ("[terrain\n", "is not valid TOML"),
])
def test_bad_terrain_file_is_one_line(tmp_path, text, match):
    f = tmp_path / "t.toml"
    f.write_text(text)
    with pytest.raises(ConfigError, match=match) as e:
        tp.load_terrain(f, hopping_preset())
    assert "\n" not in str(e.value)
    with pytest.raises(ConfigError, match="does not exist"):
        tp.load_terrain(tmp_path / "missing.toml", hopping_preset())


def _cli(args, cache_dir, timeout=600):
    env = {**os.environ, "PYTHONPATH": SRC, "BIMODAL_CACHE_DIR": str(cache_dir)}
    return subprocess.run([sys.executable, "-m", "bimodal", "plan", *args], env=env,
                          capture_output=True, text=True, timeout=timeout, cwd=cache_dir)


GRID_JSON = json.dumps({"forces": [0.25, 1.0], "torques": [0.003],
                        "brake_times": [0.5, 1.0, 2.0], "phases": 2})


@pytest.mark.slow
def test_cli_plans_over_a_terrain_file(tmp_path):
    # a subprocess, a tiny map, flat ground from a terrain file: builds the map (about
    # 10-20 s), crawls 2 cm
    f = tmp_path / "flat.toml"
    f.write_text("[terrain]\nkind = 'flat'\n")
    r = _cli(["--terrain", str(f), "--distance", "0.02", "--tolerance", "0.005",
              "--map-grid", GRID_JSON, "--workers", "1", "--json"], tmp_path)
    assert r.returncode == 0, r.stderr
    payload = json.loads(r.stdout.strip().splitlines()[-1])
    assert payload["course"]["obstacles"] == []
    assert payload["segments"] and all(s["kind"] == "crawl" for s in payload["segments"])


@pytest.mark.parametrize("args, match", [
    (["--terrain", "missing.toml"], "--terrain 'missing.toml' does not exist"),
    (["--policy", "fly"], "policy = 'fly' is not known"),
    (["--map-grid", "{\"forces\": [1], \"speed\": 2}"], "--map-grid has 'speed'"),
    (["--map-grid", "{\"phases\": 1}"], "phases = 1"),
    (["--stall-hops", "--policy", "crawl-only"], "--stall-hops is not taken with --terrain"),
])
def test_cli_bad_input_is_one_line(tmp_path, monkeypatch, args, match):
    # the console script's main() in-process (tests/inprocess.py; a subprocess per row cost
    # a second each, issue 21); the first row runs again as a real process below
    monkeypatch.setenv("BIMODAL_CACHE_DIR", str(tmp_path))
    monkeypatch.chdir(tmp_path)
    code, out, err = run_main(["plan", "--distance", "0.5", *args])
    assert code == 2, (out, err)
    assert match in err + out
    assert "Traceback" not in err


def test_cli_bad_input_is_one_line_from_a_real_process(tmp_path):
    r = _cli(["--distance", "0.5", "--terrain", "missing.toml"], tmp_path, timeout=120)
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert "--terrain 'missing.toml' does not exist" in r.stderr + r.stdout
    assert "Traceback" not in r.stderr


@pytest.mark.slow
def test_probes_find_a_passable_and_an_impassable_step(tiny):
    # crawling at 1 N clears 8 mm from every phase; 3 cm from none (tips or stalls). 1 cm
    # lies between on the presets' robot: 3 of 4 phases (measured; the course counts a step
    # passable only if a force clears it from every phase, docs/planning.md "Terrain")
    assert tp.probe_crawl(tiny.config, 0.008, 1.0, 0.003, phases=2) == 1.0
    assert tp.probe_crawl(tiny.config, 0.03, 1.0, 0.003, phases=2) == 0.0
