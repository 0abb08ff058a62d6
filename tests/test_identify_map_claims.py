"""``identify geometry --map-claims full``: the map claims scored on the full map (the grid of
``bimodal reproduce`` at ``--phases``), the proxy's claims read off its runs bit for bit, and
a checkpoint of its own (a different objective, a different fingerprint).

The full 21 x 21 map costs minutes a candidate, so the tests that run candidates replace
:data:`~bimodal.lab.geometry_claims.FULL_GRID` by a 3 x 2 grid containing the proxy's 2 x 2
(the code path is the same: the full grid is only a constant)."""

import json
from pathlib import Path

import pytest

from bimodal.analysis import map_claims as mc
from bimodal.lab import geometry_claims as gc
from bimodal.lab import identify_geometry as ig
from bimodal.model.params import ConfigError, hopping_preset, vibration_preset
from inprocess import run_main

GOOD = (0.05, 0.002, -0.015, 0.0, -0.03, 0.5, 0.01)
SMALL_FULL = ("0,2,8", "0.012,0.03")
CHEAP = {"vib_duration": 4.8, "hop_duration": 0.6, "map_grid": ("2,8", "0.012,0.03"),
         "map_phases": 1}
LOG = Path(__file__).resolve().parents[1] / "docs/identification/geometry.toml.checkpoint.jsonl"
MAP_KEYS = [k for k in gc.SCORED if k in mc.MAP_CLAIMS or k in mc.EXPERIMENT_CLAIMS]


def _same(a, b):   # claim records equal, NaN equal to NaN (as the checkpoint writes them)
    return json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)


def test_the_full_grid_is_reproduces_map():
    from bimodal.apps.reproduce.steps import MAP_GRID, QUICK_MAP_GRID

    assert (MAP_GRID["force"], MAP_GRID["torque"]) == gc.FULL_GRID
    assert (QUICK_MAP_GRID["force"], QUICK_MAP_GRID["torque"]) == gc.PROXY_GRID


def test_the_proxy_keeps_edition_2s_settings_and_full_gets_its_own_fingerprint():
    # the edition-2 log's settings are today's proxy defaults, key for key: its resume works
    header = json.loads(LOG.read_text().splitlines()[0])
    assert header["settings"] == gc.Settings().to_json()
    assert gc.Settings(map_claims="full").to_json()["map_claims"] == "full"
    vib, hop = vibration_preset(), hopping_preset()
    box = ig.bounds(vib)

    def fp(s):
        return ig.make_header(vib, hop, s, 1, 3, box, None, "x")["fingerprint"]

    assert fp(gc.Settings()) == fp(gc.Settings(map_claims="proxy"))
    assert fp(gc.Settings(map_claims="full")) != fp(gc.Settings())


def test_a_checkpoint_of_the_proxy_is_refused_for_a_full_search(tmp_path):
    vib, hop = vibration_preset(), hopping_preset()
    box = ig.bounds(vib)
    ck = tmp_path / "g.toml.checkpoint.jsonl"
    ig.Checkpoint(ck, ig.make_header(vib, hop, gc.Settings(), 7, 1, box, None, "x")).close()
    full = ig.make_header(vib, hop, gc.Settings(map_claims="full"), 7, 1, box, None, "x")
    with pytest.raises(ConfigError, match=r"different identification.*settings"):
        ig.Checkpoint(ck, full, resume=True)


def test_a_bad_map_claims_is_one_line_before_anything_runs(tmp_path):
    with pytest.raises(ConfigError, match=r"^map_claims = 'fast' is not allowed: expected"
                                          r" proxy or full$"):
        gc.Settings(map_claims="fast").validate(vibration_preset())
    code, _out, err = run_main(["identify", "geometry", "--out", str(tmp_path / "g.toml"),
                                "--seed", "1", "--map-claims", "fast"])
    assert code == 2 and "map_claims = 'fast'" in err and "proxy or full" in err, err
    assert not (tmp_path / "g.toml.checkpoint.jsonl").exists()


def test_full_mode_scores_the_full_map_and_reads_the_proxy_off_it(monkeypatch):
    monkeypatch.setattr(gc, "FULL_GRID", SMALL_FULL)
    vib, hop = vibration_preset(), hopping_preset()
    full = gc.evaluate(gc.CandidateTask(0, GOOD, vib, hop,
                                        gc.Settings(phases=2, map_claims="full", **CHEAP)))
    proxy = gc.evaluate(gc.CandidateTask(0, GOOD, vib, hop, gc.Settings(phases=2, **CHEAP)))
    assert full["status"] == proxy["status"] == "ok", (full["errors"], proxy["errors"])
    # the ensemble claims are the same runs
    assert all(_same(full["claims"][k], proxy["claims"][k]) for k in gc.SCORED
               if k not in MAP_KEYS)
    # the proxy's claims from the full map's subset are a proxy run's, bit for bit
    assert set(full["proxy_claims"]) == set(MAP_KEYS)
    assert all(_same(full["proxy_claims"][k], proxy["claims"][k]) for k in MAP_KEYS)
    assert "proxy_claims" not in proxy
    # the map claims: reproduce's functions on the full grid and the 25 conditions, at the
    # candidate's 2 phases (not map_phases)
    from bimodal.sweep import majority_view, sweep

    h = ig.apply_geometry(hop, GOOD)
    the_map = sweep(h, {"force": SMALL_FULL[0], "torque": SMALL_FULL[1]}, executor="serial",
                    progress=False, phases=2)
    exp = sweep(h, {"force": list(mc.EXPERIMENT_FORCES), "torque": list(mc.EXPERIMENT_TORQUES)},
                executor="serial", progress=False, phases=2)
    want = mc.measure_map(the_map, majority_view(the_map)) | mc.measure_experiment(exp)
    for k in MAP_KEYS:
        if k in want:
            assert _same(full["claims"][k]["value"], want[k].value), k
            assert full["claims"][k]["detail"] == want[k].text, k
    assert full["score"] == gc.objective(full["claims"])
    assert full["cpu_time"] > 0 and 0 < full["cpu_maps"] < full["cpu_time"]


@pytest.mark.slow
def test_a_full_search_resumes_from_its_checkpoint(tmp_path, monkeypatch):
    # the identify command in this process (serial: the patched grid reaches evaluate)
    monkeypatch.setattr(gc, "FULL_GRID", SMALL_FULL)
    opts = ["identify", "geometry", "--out", str(tmp_path / "g.toml"), "--seed", "7",
            "--popsize", "1", "--budget", "7", "--phases", "1", "--vib-duration", "4.8",
            "--hop-duration", "0.6",
            "--map-grid", "2,8;0.012,0.03", "--map-phases", "1", "--executor", "serial",
            "--no-progress", "--map-claims", "full"]
    code, out, err = run_main(opts)
    assert code == 0, err
    assert "(7 run now)" in out and "map claims on the full map" in err
    first = (tmp_path / "g.toml").read_bytes(), (tmp_path / "g.md").read_bytes()
    assert "as `bimodal reproduce` measures them" in first[1].decode()
    code, out, err = run_main([*opts, "--resume"])
    assert code == 0 and "(0 run now)" in out, err
    assert ((tmp_path / "g.toml").read_bytes(), (tmp_path / "g.md").read_bytes()) == first
    recs = [json.loads(line) for line in
            ig.checkpoint_path(tmp_path / "g.toml").read_text().splitlines()[1:]]
    assert len(recs) == 7 and all("proxy_claims" in r for r in recs)
    code, out, err = run_main([o for o in opts if o not in ("--map-claims", "full")]
                              + ["--resume"])
    assert code == 2 and "different identification" in err and "settings" in err
