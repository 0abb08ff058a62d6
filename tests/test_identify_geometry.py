"""``bimodal identify geometry``: constraints, the score against an ensemble computed directly,
determinism, and a run that resumes after SIGKILL with the same result."""

import itertools
import json
import math
import os
import signal
import subprocess
import sys
import time

import pytest
from typer.testing import CliRunner

from bimodal.analysis.paper import CLAIMS
from bimodal.cli.app import app
from bimodal.lab import identify_geometry as ig
from bimodal.model.config_io import load_config
from bimodal.model.params import ConfigError, hopping_preset, vibration_preset
from bimodal.model.vocabulary import VIBRATION_MODES
from bimodal.simulation.ensemble import simulate_ensemble
from inprocess import run_main

runner = CliRunner()
CLI = [sys.executable, "-c", "from bimodal.cli.app import main; main()"]

# a feasible geometry: roots 50 mm out, CoM 15 mm low, axis 30 mm below the centre, the
# paper's k_x / k_y = 0.5 and a lightly damped corner
GOOD = (0.05, 0.002, -0.015, 0.0, -0.03, 0.5, 0.01)
# cheap settings: one phase, short runs, a 2 x 2 map proxy (about 1.5 s a candidate)
CHEAP = ig.Settings(phases=1, vib_duration=4.8, hop_duration=0.6,
                    map_grid=("2,8", "0.0015,0.03"), map_phases=1)
CHEAP_OPTS = ["--phases", "1", "--vib-duration", "4.8", "--hop-duration", "0.6",
              "--map-grid", "2,8;0.0015,0.03", "--map-phases", "1", "--popsize", "1",
              "--seed", "7", "--no-progress"]


# --- constraints ------------------------------------------------------------------------

def test_axis_limit_is_the_65mm_weight_with_a_2mm_wall():
    assert ig.axis_limit(0.15) == pytest.approx(0.075 - 0.0325 - 0.002)


@pytest.mark.parametrize("key,value,field", [
    ("motor.axis_y", -0.04314, "motor.axis_y"),      # the old identified axis: 0.6 mm outside
    ("motor.axis_x", 0.041, "motor.axis_x"),
    ("body.com_x", 0.075, "body.com_x"),             # CoM on the wall is not inside
    ("body.com_y", -0.09, "body.com_y"),
    ("elastic.roots", ((0.05, -0.07), (-0.05, -0.075)), "elastic.roots[0]"),  # 5 mm inside
    ("elastic.roots", ((0.08, -0.075), (-0.05, -0.075)), "elastic.roots[0]"),  # past the corner
])
def test_a_violation_is_rejected_naming_field_value_and_range(key, value, field):
    with pytest.raises(ConfigError) as e:   # the config's own checks catch some already
        ig.check_geometry(ig.apply_geometry(vibration_preset(), GOOD).replace(**{key: value}))
    msg = str(e.value)
    assert msg.startswith(field) and "\n" not in msg
    assert "must" in msg or "needs" in msg


def test_roots_on_a_side_face_are_on_the_surface():
    cfg = ig.apply_geometry(vibration_preset(), GOOD).replace(
        **{"elastic.roots": ((0.075, -0.01), (-0.05, -0.075))})
    ig.check_geometry(cfg)


def test_root_coordinate_runs_round_the_corner_onto_the_side_faces():
    cfg = vibration_preset()
    assert ig.roots_at(cfg, 0.05) == ((0.05, -0.075), (-0.05, -0.075))
    assert ig.roots_at(cfg, 0.075) == ((0.075, -0.075), (-0.075, -0.075))  # the corner
    up = ig.roots_at(cfg, 0.085)
    assert up[0] == pytest.approx((0.075, -0.065)) and up[1] == pytest.approx((-0.075, -0.065))
    # the box ends where the natural tip is 5 mm below the bottom face
    hi = ig.bounds(cfg)[0][1]
    e = cfg.elastic
    assert hi - 0.075 == pytest.approx(e.h0 * math.sin(e.phi0) - 0.005)
    for s in (0.03, 0.075, 0.08, hi):       # and the vector goes there and back
        x = (s, *GOOD[1:])
        assert ig.geometry_of(ig.apply_geometry(cfg, x)) == pytest.approx(x, abs=1e-15)


def test_corner_numbers_set_k_x_and_d_x():
    cfg = ig.apply_geometry(hopping_preset(), GOOD)
    assert cfg.ground.k_x == 0.5 * cfg.ground.k_y
    assert cfg.ground.d_x == pytest.approx(0.01 * 2 * math.sqrt(cfg.body.M * cfg.ground.k_x))
    assert ig.bounds(cfg)[5:] == [(0.25, 1.0), (0.0, 1.0)]
    # Table 2's corner (k_x = 5000 N/m, d_x = 0.5 N s/m) is a point of the box, and so is
    # the presets' own (identified) corner
    table2 = hopping_preset().replace(**{"ground.k_x": 5000.0, "ground.d_x": 0.5})
    x = ig.geometry_of(table2)
    assert x[5] == 0.5 and 0.0 < x[6] < 0.01
    for cfg in (table2, hopping_preset()):
        ig.check_in_bounds(ig.geometry_of(cfg), ig.bounds(cfg))


def test_every_candidate_of_the_box_is_feasible():
    box = ig.bounds(vibration_preset())
    for corner in ([lo for lo, _ in box], [hi for _, hi in box]):
        ig.check_geometry(ig.apply_geometry(vibration_preset(), corner))


def test_cli_rejects_an_impossible_config_before_any_simulation(tmp_path):
    cases = [
        (["--set", "motor.axis_y=-0.04314"], "motor.axis_y = -0.04314"),
        (["--set", "motor.axis_y=-0.03", "--set", "body.com_y=-0.08"], "body.com_y = -0.08"),
        (["--set", "motor.axis_y=-0.03", "--set", "elastic.roots=[[0.05,-0.07],[-0.05,-0.075]]"],
         "elastic.roots[0]"),
    ]
    for extra, text in cases:
        r = runner.invoke(app, ["identify", "geometry", "--out", str(tmp_path / "g.toml"),
                                "--seed", "1", *extra])
        assert r.exit_code == 2, r.output
        assert text in r.output and ("must be between" in r.output or "needs" in r.output)
        # the search writes its checkpoint before the first candidate runs: none, no run
        assert not (tmp_path / "g.toml.checkpoint.jsonl").exists()


def test_cli_checks_outputs_and_budget_first(tmp_path):
    for extra, text in [(["--out", str(tmp_path / "g.txt")], ".toml"),
                        (["--out", str(tmp_path / "no" / "g.toml")], "does not exist"),
                        (["--out", str(tmp_path / "g.toml"), "--report", str(tmp_path / "r.html")],
                         ".md or .json"),
                        (["--out", str(tmp_path / "g.toml"), "--budget", "19"], "budget = 19"),
                        (["--out", str(tmp_path / "g.toml"), "--workers", "0"], "workers = 0"),
                        (["--out", str(tmp_path / "g.toml"), "--executor", "gpu"], "'gpu'")]:
        r = runner.invoke(app, ["identify", "geometry", "--seed", "1", *extra])
        assert r.exit_code == 2 and text in r.output, r.output
        assert not (tmp_path / "g.toml.checkpoint.jsonl").exists()


# --- the score is the claims table on ensemble means --------------------------------------

def test_score_equals_claims_computed_directly_from_ensembles():
    s = ig.Settings(phases=2, vib_duration=4.8, hop_duration=0.6,
                    map_grid=("2,8", "0.0015,0.03"), map_phases=1)
    rec = ig.evaluate(ig.CandidateTask(0, GOOD, vibration_preset(), hopping_preset(), s))
    assert rec["status"] == "ok", rec["errors"]
    c = rec["claims"]
    vib = ig.apply_geometry(vibration_preset(), GOOD)
    hop = ig.apply_geometry(hopping_preset(), GOOD)

    def vel(F, g):
        cfg = vib.with_force(F).replace(**{"environment.gravity": g, "sim.duration": 4.8})
        return simulate_ensemble(cfg, phases=2)

    v = [vel(0.219, g) for g in s.gravities]
    means = [e.metric_stats()["velocity_x"]["mean"] * 1e3 for e in v]
    assert c["velocity_positive"]["value"] == min(means)
    rises = [b - a for a, b in itertools.pairwise(means)]
    assert c["decreasing_in_g_0.219"]["value"] == max(rises)
    assert c["decreasing_in_g_0.219"]["holds"] == CLAIMS["decreasing_in_g_0.219"].holds(max(rises))
    micro = v[0]
    assert c["micro_hopping"]["value"] == micro.mode_fraction().get("micro-hopping", 0.0)
    assert c["micro_hop_height"]["value"] == micro.metric_stats()["max_tip_height"]["mean"] * 1e3
    crawl = v[2]
    assert c["stick_slip_hz"]["value"] == crawl.metric_stats()["stick_slip_hz"]["mean"][0]
    h132 = simulate_ensemble(hop.replace(**{"command.T_Md": 0.132, "sim.duration": 0.6}), 2)
    assert c["contact_time"]["value"] == h132.hop_stats()["contact_time"]["mean"]
    assert c["contact_time"]["sd"] == h132.hop_stats()["contact_time"]["sd"]
    # the map claims: reproduce's own functions on the proxy map and the 25 conditions
    from bimodal.analysis import map_claims as mc
    from bimodal.sweep import majority_view, sweep

    proxy = sweep(hop, {"force": "2,8", "torque": "0.0015,0.03"}, executor="serial",
                  progress=False, phases=1)
    assert proxy.sizes["member"] == 1 and proxy["mode"].size == 4
    below = mc.vibration_below(majority_view(proxy))
    assert c["map_vibration_below_5mNm"]["value"] == below.value
    modes = proxy["mode"].sel(torque=0.0015).values.ravel()
    assert below.value == sum(mc.MODES[m] in VIBRATION_MODES for m in modes) / 2
    exp = sweep(hop, {"force": list(mc.EXPERIMENT_FORCES), "torque": list(mc.EXPERIMENT_TORQUES)},
                executor="serial", progress=False, phases=1)
    assert c["exp_crawling_at_0.37N"]["value"] == mc.crawling_at(exp).value
    assert set(c) == set(ig.SCORED)
    # the objective: failed claims plus the mean squashed distance, below one claim's worth
    failed = sum(not c[k]["holds"] for k in ig.SCORED)
    assert failed <= rec["score"] < failed + 1
    assert rec["score"] == ig.objective(c)


def test_objective_prefers_fewer_failed_claims():
    def claims(value_of):
        return {k: {"value": value_of(k), "holds": CLAIMS[k].holds(value_of(k)),
                    "distance": ig.band_distance(k, value_of(k))} for k in ig.SCORED}

    inside = {k: (CLAIMS[k].lo + 1e-9 if math.isfinite(CLAIMS[k].lo) else CLAIMS[k].hi - 1)
              for k in ig.SCORED}
    all_pass = claims(lambda k: inside[k])
    assert ig.objective(all_pass) == 0.0
    one_far = dict(all_pass, hop_angle={"value": 10.0, "holds": False,
                                        "distance": ig.band_distance("hop_angle", 10.0)})
    two_near = dict(all_pass,
                    hop_angle={"value": 74.8, "holds": False,
                               "distance": ig.band_distance("hop_angle", 74.8)},
                    contact_time={"value": 0.301, "holds": False,
                                  "distance": ig.band_distance("contact_time", 0.301)})
    assert 1 < ig.objective(one_far) < 2 < ig.objective(two_near) < 3


# --- the search: deterministic, resumable, its outputs ---------------------------------------

def _ck_records(path):
    if not path.exists():
        return 0
    return max(0, path.read_bytes().count(b"\n") - 1)


def _ck_xs(path):
    """(x, score) of every record of a checkpoint, in completion order."""
    lines = path.read_text().splitlines()[1:]
    return [(tuple(r["x"]), r["score"]) for r in map(json.loads, lines)]


BUDGET = 14   # two generations of the population of 7: the second is DE's, from the scores


@pytest.fixture(scope="module")
def two_searches(tmp_path_factory):
    """The same search (seed 7) twice: once uninterrupted in this process (serial), once
    from the command line, killed with SIGKILL once a few candidates are in its checkpoint
    and resumed on the process pool; both tests below read it (one search costs about 40 s,
    so the two properties share the runs rather than each paying for two)."""
    root = tmp_path_factory.mktemp("identify")
    ref, cut = root / "ref", root / "cut"
    ref.mkdir()
    cut.mkdir()
    ident = ig.identify(vibration_preset(), hopping_preset(), seed=7, budget=BUDGET,
                        popsize=1, settings=CHEAP, checkpoint=ref / "g.jsonl",
                        executor="serial", progress=False)
    ig.write_outputs(ident, ref / "g.toml", ref / "g.json", vibration_preset())
    ig.write_outputs(ident, ref / "g.toml", ref / "g.md", vibration_preset())
    env = dict(os.environ)
    opts = [*CHEAP_OPTS, "--budget", str(BUDGET)]
    # serial, killed with SIGKILL once a few candidates are in the checkpoint
    ck = ig.checkpoint_path(cut / "g.toml")
    p = subprocess.Popen([*CLI, "identify", "geometry", "--out", str(cut / "g.toml"), *opts,
                          "--executor", "serial"], env=env, start_new_session=True,
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 600   # a limit for a hung run only, not a timing
    while _ck_records(ck) < 2 and time.monotonic() < deadline and p.poll() is None:
        time.sleep(0.02)
    alive = p.poll() is None
    os.killpg(p.pid, signal.SIGKILL)
    p.wait()
    done = _ck_records(ck)
    toml_after_kill = (cut / "g.toml").exists()
    resumed = subprocess.run([*CLI, "identify", "geometry", "--out", str(cut / "g.toml"),
                              *opts, "--report", str(cut / "g.json"), "--resume",
                              "--workers", "2"], env=env, capture_output=True, text=True,
                             timeout=900)
    # the finished run resumed once more: every candidate from the checkpoint, the .md report
    # (the console script's main() in this process: nothing left to run, so nothing about
    # the process to test; a subprocess cost about 2 s, issue 21)
    again = run_main(["identify", "geometry", "--out", str(cut / "g.toml"), *opts, "--resume",
                      "--executor", "serial"])
    return {"ident": ident, "ref": ref, "cut": cut, "opts": opts, "env": env, "alive": alive,
            "done": done, "toml_after_kill": toml_after_kill, "resumed": resumed,
            "again": again}


def test_identify_is_deterministic_and_writes_a_loadable_toml(two_searches):
    # the same seed twice (here in this process and in a killed and resumed command line
    # run): the same candidates with the same scores, byte-identical outputs
    ident, ref, cut = two_searches["ident"], two_searches["ref"], two_searches["cut"]
    assert two_searches["resumed"].returncode == 0, two_searches["resumed"].stderr
    assert (cut / "g.toml").read_bytes() == (ref / "g.toml").read_bytes()
    assert (cut / "g.json").read_bytes() == (ref / "g.json").read_bytes()
    mine = sorted(_ck_xs(ref / "g.jsonl"))
    assert sorted((tuple(r["x"]), r["score"]) for r in ident.records) == mine
    assert sorted(_ck_xs(ig.checkpoint_path(cut / "g.toml"))) == mine
    cfg = load_config(ref / "g.toml", hopping_preset())
    ig.check_geometry(cfg)
    assert cfg.command.omega_Md == hopping_preset().command.omega_Md   # only geometry keys
    assert (cfg.body.com_x, cfg.motor.axis_y) == (ident.best["x"][1], ident.best["x"][4])
    assert ig.geometry_of(cfg) == pytest.approx(ident.best["x"], abs=1e-15)
    front = ig.non_dominated(ident.records)
    assert ident.best in front
    report = json.loads((ref / "g.json").read_text())   # standard JSON (NaN as null)
    assert report["best"]["flat"] == ident.best["flat"]
    assert set(report["best"]["claims"]) == set(ig.SCORED)
    u = report["uniqueness"]
    assert u["passed"] == report["best"]["passed"] and ident.best["flat"] in u["flats"]
    assert all(lo <= hi for lo, hi in u["ranges"].values())


@pytest.mark.slow
def test_dask_executor_gives_the_same_candidates(tmp_path):
    a, b = (ig.identify(vibration_preset(), hopping_preset(), seed=5, budget=7, popsize=1,
                        settings=CHEAP, checkpoint=tmp_path / f"{ex}.jsonl", executor=ex,
                        max_workers=2, progress=False) for ex in ("serial", "dask"))
    assert [(r["x"], r["score"]) for r in a.records] == [(r["x"], r["score"]) for r in b.records]


def test_resume_after_sigkill_gives_the_same_result(two_searches):
    ref, cut, opts = two_searches["ref"], two_searches["cut"], two_searches["opts"]
    assert two_searches["alive"], "the run ended before it could be killed"
    done = two_searches["done"]
    assert 2 <= done < BUDGET
    assert not two_searches["toml_after_kill"]
    r = two_searches["resumed"]
    assert r.returncode == 0, r.stderr
    assert f"({BUDGET - done} run now)" in r.stdout
    assert (cut / "g.toml").read_bytes() == (ref / "g.toml").read_bytes()
    assert (cut / "g.json").read_bytes() == (ref / "g.json").read_bytes()
    code, out, err = two_searches["again"]
    assert code == 0, err
    assert "(0 run now)" in out
    assert (cut / "g.toml").read_bytes() == (ref / "g.toml").read_bytes()
    assert (cut / "g.md").read_bytes() == (ref / "g.md").read_bytes()
    # a different seed is refused, not mixed in (in-process: the message is the point)
    code, _, err = run_main(["identify", "geometry", "--out", str(cut / "g.toml"),
                             *[o if o != "7" else "8" for o in opts], "--resume"])
    assert code == 2 and "different identification" in err and "seed" in err


def test_checkpoint_fingerprint_follows_the_physics_not_the_config_text():
    vib, hop = vibration_preset(), hopping_preset()
    settings = ig.Settings()
    box = ig.bounds(vib)

    def fp(v):
        return ig.make_header(v, hop, settings, 1, 4, box, None, "x")["fingerprint"]

    base = fp(vib)
    # the same physics written differently (an explicit default, another version string)
    assert fp(vib.replace(**{"terrain.kind": "flat"})) == base
    assert ig.make_header(vib, hop, settings, 1, 4, box, None, "y")["fingerprint"] == base
    # what every candidate sets itself: the searched geometry and the initial phase (so a
    # preset that adopts a result keeps its checkpoints resumable)
    assert fp(vib.replace(**{"body.com_x": vib.body.com_x + 1e-4})) == base
    assert fp(vib.replace(**{"motor.theta_M0": 1.0})) == base
    three = ((0.05, -0.075), (-0.05, -0.075), (0.0, -0.075))
    assert fp(vib.replace(**{"elastic.roots": three})) == base  # the candidate's pair replaces them
    # different physics
    assert fp(vib.replace(**{"body.M": vib.body.M * 1.01})) != base
    assert fp(vib.replace(**{"elastic.friction": "apparent"})) != base


def test_checkpoint_fingerprint_covers_the_contents_of_the_terrain_file(tmp_path):
    # issue 22, class 4: the physics fingerprint packs the ground profile itself, so a
    # terrain.file edited between an interruption and --resume refuses the resume (rel4)
    f = tmp_path / "g.csv"
    f.write_text("x,y\n-1,0\n0,0\n1,0.001\n")
    vib = vibration_preset().replace(**{"terrain.kind": "profile", "terrain.file": str(f)})
    hop, settings, box = hopping_preset(), ig.Settings(), ig.bounds(vib)

    def fp():
        return ig.make_header(vib, hop, settings, 1, 4, box, None, "x")["fingerprint"]

    before = fp()
    f.write_text("x,y\n-1,0\n0,0\n1,0.002\n")      # the same name, another ground
    assert fp() != before
    f.write_text("x,y\n-1,0\n0,0\n1,0.001\n")
    assert fp() == before
