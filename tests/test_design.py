"""bimodal design (issue 25): the design file's checks, a tiny search that writes its
outputs and resumes to the same designs, and the command line.

The searches run at the paper's gravity with a 4 s vibration run (the hop lands at 12 s
and stops 2 s later), so a design takes about half a second.
"""

import filecmp
import math

import pytest
from typer.testing import CliRunner

import bimodal
from bimodal.cli.app import app
from bimodal.design import load_design, parse_design, prepare
from bimodal.design.space import CATALOG, DEFAULT_VARIABLES, MAX_UNBALANCE
from bimodal.errors import ConfigError

G = 1.25e-3
TINY = {"vibration": {"sim.duration": 4.0, "sim.settle_time": 1.0},
        "search": {"population": 2}}
TINY_TOML = """
objectives = ["vibration_speed", "hop_distance"]
[vibration]
"sim.duration" = 4.0
"sim.settle_time" = 1.0
[search]
population = 2
"""


# --- the design file ----------------------------------------------------------------------

def test_defaults_and_a_file_that_chooses_variables(tmp_path):
    spec = parse_design({}, gravity=G)
    assert [v.name for v in spec.variables] == list(DEFAULT_VARIABLES)
    assert spec.objectives == ("vibration_speed", "hop_distance")
    f = tmp_path / "d.toml"
    f.write_text('objectives = ["hop_distance", "vibration_cot"]\n[variables]\n'
                 'k1 = [2e-3, 1e-2]\nomega_hop = true\n[hop]\ncommand.T_Md = 0.1\n'
                 '[search]\nphases = 3\n')
    spec = load_design(f, gravity=G)
    assert [(v.name, v.lo, v.hi) for v in spec.variables] == [
        ("k1", 2e-3, 1e-2), ("omega_hop", CATALOG["omega_hop"].lo, CATALOG["omega_hop"].hi)]
    assert spec.objectives == ("hop_distance", "vibration_cot") and spec.phases == 3
    cfgs = spec.apply({"k1": 5e-3, "omega_hop": 100.0})
    assert cfgs["vibration"].elastic.k1 == cfgs["hop"].elastic.k1 == 5e-3
    assert cfgs["hop"].command.omega_Md == 100.0
    assert cfgs["vibration"].command.omega_Md == pytest.approx(4 * math.pi)  # not searched
    assert cfgs["hop"].command.T_Md == 0.1 and cfgs["vibration"].command.T_Md == 0.0
    assert cfgs["hop"].environment.gravity == G
    # the command line's objectives win over the file's
    assert load_design(f, gravity=G, objectives="vibration_speed").objectives == (
        "vibration_speed",)


@pytest.mark.parametrize("data, match", [
    ({"variables": {"k3": [1, 2]}}, r"'k3' is not a design variable"),
    ({"variables": {"k1": [1e-3, 2e3]}}, r"variables.k1 .* outside the physical range of"
                                          r" elastic.k1"),
    ({"variables": {"phi0": [0.5, 1.6]}}, r"outside the physical range of elastic.phi0"),
    ({"variables": {"k1": [1e-2, 1e-3]}}, r"variables.k1 .* lower bound must be below"),
    ({"variables": {"k1": [1e-3]}}, r"variables.k1 .* must be \[lo, hi\]"),
    ({"variables": {"k1": ["a", 1.0]}}, r"variables.k1 lower bound .* wrong type"),
    ({"variables": {"r_e": [1e-4, 0.2]}}, r"at every variable's hi bound .* motor.r_e"),
    ({"objectives": ["speed"]}, r"'speed' is not an objective"),
    ({"objectives": []}, r"at least one objective"),
    ({"vairables": {}}, r"unknown table 'vairables' \(did you mean 'variables'\?\)"),
    ({"vibration": {"motor.m_e": 0.1}}, r"\[vibration\] sets motor.m_e, which the search"),
    ({"hop": {"sim.duraton": 1.0}}, r"\[hop\]: unknown key 'sim.duraton'"),
    ({"search": {"population": 1}}, r"search.population = 1 is out of range"),
    ({"robustness": {"draws": 3}}, r"robustness.draws = 3 needs robustness.perturb"),
    ({"robustness": {"perturb": {"body.mass": 1e-3}}},
     r"\[robustness\]: --perturb 'body.mass': unknown key; body has I, M, com_x"),
    ({"robustness": {"perturb": {"body.com_x": -1e-3}}},
     r"\[robustness\]: --perturb body.com_x=-0.001: the standard deviation must be"),
    ({"robustness": {"perturb": {"body.com_x": "a"}}},
     r"robustness.perturb.body.com_x = 'a' has the wrong type"),
    ({"robustness": {"perturb": {"body.com_x": 1e-3}, "draws": 0}},
     r"robustness.draws = 0 is out of range"),
    ({"robustness": {"perturb": {"body.com_x": 1e-3}, "sd": 1}},
     r"robustness.sd: unknown key"),
    ({"constraints": {"margin": 0.95}}, r"constraints.margin = 0.95 is out of range: must be"
                                        r" a number from 0 to 0.9"),
    ({"constraints": {"margin": -0.1}}, r"constraints.margin = -0.1 is out of range"),
    ({"constraints": {"margin": "a"}}, r"constraints.margin = 'a' is out of range"),
    ({"constraints": {"band": 0.1}}, r"constraints.band: unknown key: \[constraints\] has"
                                     r" margin"),
])
def test_bad_design_files_name_the_field(data, match):
    with pytest.raises(ConfigError, match=match):
        parse_design(data, gravity=G)


def test_bad_arguments_before_any_work(tmp_path):
    out = tmp_path / "o"
    for kwargs, match in (({"body": "pluto"}, r"--body 'pluto' is not a known body"),
                          ({}, r"give the target"),
                          ({"body": "ryugu", "gravity": 1e-5}, r"not both"),
                          ({"gravity": -1.0}, r"--gravity = -1.0 is out of range"),
                          ({"body": "ryugu", "budget": 0}, r"--budget = 0 is out of range"),
                          ({"body": "ryugu", "seed": -2}, r"--seed = -2")):
        with pytest.raises(ConfigError, match=match):
            prepare(out=out, **kwargs)
    assert not out.exists()
    spec, _ = prepare("Ryugu", out=out)
    assert spec.gravity == pytest.approx(1.526e-5, rel=1e-3) and spec.body == "ryugu"
    # the envelope's largest unbalance: a steel half disc, 65 mm across, 23 mm high
    assert abs(MAX_UNBALANCE / 4.13e-3 - 1) < 1e-3


# --- a tiny search ------------------------------------------------------------------------

@pytest.fixture(scope="module")
def tiny_a(tmp_path_factory):
    """The tiny search (4 designs, seed 3) run once, uninterrupted: the reference both
    tests that stop and resume the same search compare with."""
    out = tmp_path_factory.mktemp("tiny") / "a"
    return bimodal.design(gravity=G, budget=4, seed=3, out=out, design=TINY,
                          executor="serial"), out


def test_the_result_plots_the_reports_figures(tmp_path, tiny_a):
    # DesignResult.plot(): the front and the variable grid the report embeds
    a, _ = tiny_a
    fig = a.plot(out=tmp_path / "front.png")
    assert (tmp_path / "front.png").stat().st_size > 0
    n = len(a.spec.objectives)
    assert len(fig.axes) == (n * (n - 1) // 2 if n > 1 else 1)
    grid = a.plot("variables")
    assert len(grid.axes) == n * len(a.spec.variables)
    with pytest.raises(ConfigError, match="kind = 'pareto' is not known"):
        a.plot("pareto")
    with pytest.raises(ConfigError, match="suffix"):
        a.plot(out=tmp_path / "front.txt")


def test_tiny_search_writes_its_outputs_and_resumes_to_the_same_designs(tmp_path, tiny_a):
    import optuna
    import xarray as xr

    from bimodal.design.search import STUDY, _distributions, _sampler, _storage
    from bimodal.model.config_io import load_config

    a, a_dir = tiny_a
    assert len(a.trials) == 4 and a.new_trials == 4 and not a.interrupted
    assert [r["design"] for r in a.trials] == [0, 1, 2, 3]
    assert a.pareto, "no feasible design on the front"
    for r in a.pareto:   # feasible: both modes at the target gravity
        assert r["feasible"] and r["hop_mode"] == "rotational-hopping"
        assert r["vibration_mode"] in ("crawling", "micro-hopping", "wheelie")
        assert r["hop_distance"] > 0
    with xr.open_dataset(a_dir / "pareto.nc", engine="h5netcdf") as ds:
        assert ds.sizes["design"] == len(a.pareto)
        assert ds["hop_distance"].attrs["units"] == "m"
        assert list(ds["design"].values) == [r["design"] for r in a.pareto]
    lines = (a_dir / "pareto.csv").read_text().splitlines()
    assert lines[0].startswith("design,m_e,r_e,") and len(lines) == len(a.pareto) + 1
    first = a.pareto[0]
    cfg = load_config(a_dir / "designs" / f"design_{first['design']:03d}_hop.toml")
    assert cfg.motor.m_e == first["m_e"] and cfg.environment.gravity == G
    assert cfg.sim.stop_after_landing == 2.0

    # stopped after 2 designs, a kill leaving a third one running, then resumed to 4
    bimodal.design(gravity=G, budget=2, seed=3, out=tmp_path / "b", design=TINY,
                       executor="serial")
    with pytest.raises(ConfigError, match="pass --resume"):
        prepare(gravity=G, budget=4, seed=3, out=tmp_path / "b", design=TINY,
                       executor="serial")
    # what a kill during design 2 leaves: a trial asked as the search asks it (the first of
    # NSGA-II's second generation: it selected the parents and cached them), never told, and
    # the journal's lock (a symlink) still there
    spec = parse_design(TINY, gravity=G)
    study = optuna.load_study(study_name=STUDY, storage=_storage(tmp_path / "b"))
    study.sampler = _sampler(spec, 3, 2)
    study.ask(_distributions(spec))
    (tmp_path / "b" / "study.journal.lock").symlink_to("gone/study.journal")
    b = bimodal.design(gravity=G, budget=4, seed=3, out=tmp_path / "b", design=TINY,
                       resume=True, executor="serial")
    assert b.new_trials == 2 and b.trials == a.trials
    for name in ("trials.csv", "pareto.csv", "pareto.nc"):
        assert filecmp.cmp(a_dir / name, tmp_path / "b" / name, shallow=False), name
    # the report too, but for the folder its rerun command names
    assert (tmp_path / "b" / "report.html").read_text() == (
        a_dir / "report.html").read_text().replace(str(a_dir),
                                                             str(tmp_path / "b"))
    assert sorted(p.name for p in (tmp_path / "b" / "designs").iterdir()) == sorted(
        p.name for p in (a_dir / "designs").iterdir())
    # a resume with another seed is another search
    with pytest.raises(ConfigError, match="another target, design file, objectives or seed"):
        bimodal.design(gravity=G, budget=5, seed=4, out=tmp_path / "b", design=TINY,
                       resume=True, executor="serial")


# --- the command line ---------------------------------------------------------------------

runner = CliRunner()


def test_cli_bad_design_file_exits_2_before_any_work(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[variables]\nh0 = [0.04, 0.01]\n")
    out = tmp_path / "o"
    r = runner.invoke(app, ["design", "--body", "ryugu", "--design", str(bad), "--out",
                            str(out)])
    assert r.exit_code == 2
    assert r.output.strip().splitlines() == [
        f"error: --design {str(bad)!r} variables.h0 = [0.04, 0.01]: the lower bound must be"
        " below the upper bound"]
    assert not out.exists()
    r = runner.invoke(app, ["design", "--body", "phobos", "--out", str(out)])
    assert r.exit_code == 2 and "error: --body 'phobos' is not a known body" in r.output


def test_cli_tiny_run(tmp_path):
    f = tmp_path / "tiny.toml"
    f.write_text(TINY_TOML)
    out = tmp_path / "o"
    r = runner.invoke(app, ["design", "--gravity", "1.25e-3", "--budget", "1", "--seed", "5",
                            "--design", str(f), "--out", str(out), "--no-progress"])
    assert r.exit_code == 0, r.output
    assert r.output.startswith("1 designs (1 new), ")
    assert (out / "pareto.nc").exists() and (out / "trials.csv").exists()
    # with the both-modes band: its constraint is a column, its rerun line carries it
    out = tmp_path / "band"
    r = runner.invoke(app, ["design", "--gravity", "1.25e-3", "--budget", "1", "--seed", "5",
                            "--design", str(f), "--out", str(out), "--no-progress",
                            "--margin", "0.25"])
    assert r.exit_code == 0, r.output
    head = (out / "trials.csv").read_text().splitlines()[0].split(",")
    assert head.index("mode_margin") == head.index("hop_mode") + 1
    assert "--margin 0.25" in (out / "report.html").read_text()


def test_a_design_scores_what_its_runs_give_exactly():
    """The paper's robot (the presets' rods, the vibration preset's eccentric weight) at the
    paper's gravity scores what bimodal.simulate_ensemble and bimodal.simulate give for the
    same two configurations, bit for bit: the variables reach the right runs."""
    from bimodal.design.objectives import evaluate

    spec = parse_design({**TINY, "objectives": ["vibration_speed", "hop_distance"]},
                        gravity=G)
    v = bimodal.vibration_preset()
    params = {"m_e": v.motor.m_e, "r_e": v.motor.r_e, "k1": v.elastic.k1, "k2": v.elastic.k2,
              "h0": v.elastic.h0, "phi0": v.elastic.phi0, "omega_vib": v.command.omega_Md}
    ev = evaluate(spec, params)
    vib = v.replace(**{"command.T_Md": 0.0, "sim.duration": 4.0, "sim.settle_time": 1.0})
    ens = bimodal.simulate_ensemble(vib, phases=2)
    assert ev.values["vibration_speed"] == ens.metric_stats()["velocity_ground"]["mean"]
    hop = bimodal.hopping_preset().replace(**{"motor.m_e": v.motor.m_e, "motor.r_e": v.motor.r_e,
                                              "sim.duration": 60.0})
    assert ev.values["hop_distance"] == bimodal.simulate(hop).metrics().hop_distance
    assert ev.feasible and ev.details["hop_mode"] == "rotational-hopping"


def test_hop_cot_and_robustness_are_what_the_runs_give():
    """hop_cot is the hop run's energy over its hop distance; robustness counts the members
    (phases x draws, the ensemble's own plan) that give their mode, the two commands alike."""
    from bimodal.design.objectives import evaluate
    from bimodal.simulation.ensemble import member_config, plan_members

    spec = parse_design({**TINY, "objectives": ["hop_cot", "robustness"],
                         "robustness": {"perturb": {"body.com_x": 2e-3}, "draws": 2,
                                        "seed": 7}}, gravity=G)
    v = bimodal.vibration_preset()
    params = {"m_e": v.motor.m_e, "r_e": v.motor.r_e, "k1": v.elastic.k1, "k2": v.elastic.k2,
              "h0": v.elastic.h0, "phi0": v.elastic.phi0, "omega_vib": v.command.omega_Md}
    ev = evaluate(spec, params)
    cfgs = spec.apply(params)
    m = bimodal.simulate(cfgs["hop"]).metrics()
    assert ev.values["hop_cot"] == m.energy_J / m.hop_distance > 0
    fractions = []
    for run, good in (("vibration", lambda m: m.mode in ("crawling", "micro-hopping",
                                                          "wheelie")),
                      ("hop", lambda m: m.mode == "rotational-hopping"
                       and m.hop.get("landing_time") is not None)):
        plan = plan_members(cfgs[run], 2, {"body.com_x": 2e-3}, 2, 7)
        assert len(plan) == 4
        fractions.append(sum(good(bimodal.simulate(member_config(cfgs[run], p)).metrics())
                             for p in plan) / 4)
    assert (ev.details["robust_vibration"], ev.details["robust_hop"]) == tuple(fractions)
    assert ev.values["robustness"] == 0.5 * sum(fractions)


def test_derived_variables_read_the_designs_own_mass_and_rod():
    from bimodal.lab.geometry_space import roots_at, side_limit

    spec = parse_design({"variables": {"M": True, "I_ratio": True, "root_s": True,
                                       "h0": True, "J_M": True, "T_hop": True}}, gravity=G)
    cfgs = spec.apply({"M": 3.0, "I_ratio": 1.5, "root_s": 0.085, "h0": 0.012, "J_M": 3e-4,
                       "T_hop": 0.1})
    for run in ("vibration", "hop"):
        c = cfgs[run]
        assert c.body.M == 3.0 and c.motor.J_M == 3e-4
        assert abs(c.body.I - 1.5 * 3.0 * (0.15 ** 2 + 0.15 ** 2) / 12) <= 1e-15
        # 85 mm is up the side face, above what a 12 mm rod allows: clipped to its limit
        top = 0.075 + side_limit(c)
        assert top < 0.085 and c.elastic.roots == roots_at(c, top)
        assert c.elastic.roots[0][0] == 0.075 and c.elastic.roots[0][1] < -0.075 + 0.012
    assert cfgs["hop"].command.T_Md == 0.1 and cfgs["vibration"].command.T_Md == 0.0
    low = spec.apply({"M": 3.0, "I_ratio": 1.5, "root_s": 0.03, "h0": 0.012, "J_M": 3e-4,
                      "T_hop": 0.1})["hop"]
    assert low.elastic.roots == ((0.03, -0.075), (-0.03, -0.075))


@pytest.mark.parametrize("data, match", [
    ({"variables": {"I_ratio": [0.5, 3.5]}}, r"I_ratio .* physical range of body.I: > 0 and"
                                             r" <= 3"),
    ({"variables": {"root_s": [0.0, 0.05]}}, r"root_s .* physical range of elastic.roots"),
    ({"variables": {"M": [0.5, 2e4]}}, r"variables.M .* physical range of body.M"),
])
def test_derived_and_new_variables_are_bounded(data, match):
    with pytest.raises(ConfigError, match=match):
        parse_design(data, gravity=G)


def test_controllability_is_the_span_of_the_vibrating_levels():
    from bimodal.design.objectives import CONTROL_LEVELS, evaluate

    spec = parse_design({**TINY, "objectives": ["controllability"]}, gravity=G)
    v = bimodal.vibration_preset()
    params = {"m_e": v.motor.m_e, "r_e": v.motor.r_e, "k1": v.elastic.k1, "k2": v.elastic.k2,
              "h0": v.elastic.h0, "phi0": v.elastic.phi0, "omega_vib": v.command.omega_Md}
    ev = evaluate(spec, params)
    vib = spec.apply(params)["vibration"]
    speeds = []
    for level in CONTROL_LEVELS:
        cfg = vib.replace(**{"command.omega_Md": vib.command.omega_Md * math.sqrt(level)})
        ens = bimodal.simulate_ensemble(cfg, phases=2)
        if all(m.mode in ("crawling", "micro-hopping", "wheelie") for m in ens.metrics):
            speeds.append(ens.metric_stats()["velocity_ground"]["mean"])
    assert len(speeds) >= 2, ev.details["control_speeds"]   # the case the test is about
    assert ev.values["controllability"] == max(speeds) - min(speeds) > 0


def test_the_both_modes_band_is_what_its_four_edges_give():
    """mode_margin: the fraction of the band's four edges (vibration F_Md x 1 -+ m as an
    ensemble, the hop's T_Md x 1 -+ m as a run) that fail their mode, from the very runs
    bimodal.simulate_ensemble / simulate give; without a margin there is no such
    constraint and no band run. The design hops at 5.5 N with 20 mN m: at 4 mN m (the band's
    low edge at m = 0.8) it only micro-hops, so one edge of four fails."""
    from bimodal.design.objectives import evaluate

    v = bimodal.vibration_preset()
    params = {"m_e": v.motor.m_e, "r_e": v.motor.r_e, "omega_vib": v.command.omega_Md,
              "T_hop": 0.02, "omega_hop": 2 * math.pi * 10.0}
    tables = {**TINY, "objectives": ["vibration_speed"],
              "variables": {n: True for n in params}}
    plain = parse_design(tables, gravity=G)
    assert plain.constraints == ("unbalance", "vibration_mode", "hop_mode")
    assert "margin" not in plain.identity()
    assert "mode_margin" not in evaluate(plain, params).constraints
    spec = parse_design({**tables, "constraints": {"margin": 0.8}}, gravity=G)
    assert spec.constraints[-1] == "mode_margin" and spec.identity()["margin"] == 0.8
    ev = evaluate(spec, params)
    cfgs = spec.apply(params)
    vib, hop = cfgs["vibration"], cfgs["hop"]
    ok = []
    for f in (0.2, 1.8):
        cfg = vib.replace(**{"command.omega_Md": vib.command.omega_Md * math.sqrt(f)})
        assert abs(cfg.F_Md / vib.F_Md - f) < 1e-12
        ens = bimodal.simulate_ensemble(cfg, phases=2)
        ok.append(all(m.mode in ("crawling", "micro-hopping", "wheelie") for m in ens.metrics))
    for f in (0.2, 1.8):
        m = bimodal.simulate(hop.replace(**{"command.T_Md": hop.command.T_Md * f})).metrics()
        ok.append(m.mode == "rotational-hopping" and m.hop.get("landing_time") is not None)
    assert ok == [True, True, False, True], ev.details["margin_modes"]
    # a design over the envelope's unbalance is not simulated, yet has every constraint
    heavy = evaluate(spec, {**params, "m_e": 0.599, "r_e": 0.0138})   # 8.3e-3 kg m
    assert heavy.constraints["unbalance"] > 0 and heavy.constraints["mode_margin"] == 1.0
    assert set(heavy.constraints) == set(spec.constraints)
    assert ev.constraints["mode_margin"] == 0.25
    assert ev.constraints["vibration_mode"] == ev.constraints["hop_mode"] == 0.0
    assert not ev.feasible   # the commands' modes hold, the band's do not


def test_the_report_is_a_self_contained_page_of_the_search(tmp_path):
    import re

    from bimodal.sweep import decode, load_map

    a = bimodal.design(gravity=G, budget=3, seed=5, out=tmp_path / "a", design=TINY,
                       objectives="vibration_speed,hop_cot", executor="serial", maps=1)
    page = (tmp_path / "a" / "report.html").read_text()
    assert not re.search(r"""(src|href)=["'](?!data:)""", page)   # nothing fetched
    assert page.count("data:image/png;base64,") == 3   # front, objectives, one map
    # the first front design's map: its hop run from 0 to twice its hop command, both
    # commands inside, both modes
    k = a.pareto[0]["design"]
    m = load_map(tmp_path / "a" / "designs" / f"design_{k:03d}_map.nc")
    cfgs = a.spec.apply({v.name: a.pareto[0][v.name] for v in a.spec.variables})
    hop, vib = cfgs["hop"], cfgs["vibration"]
    f, t = m["force"].values, m["torque"].values
    assert f.max() == pytest.approx(2 * hop.F_Md, rel=1e-5) and f[0] == t[0] == 0.0
    assert f[1] <= vib.F_Md and t.max() == pytest.approx(2 * hop.command.T_Md, rel=1e-5)
    modes = set(decode(m["mode"]).values.ravel().tolist())
    assert "rotational-hopping" in modes and modes & {"crawling", "micro-hopping"}, modes
    assert "--maps 1" in page and f"Design {k}: its map" in page
    assert (f"bimodal design --gravity 0.00125 --budget 3 --seed 5 --out {tmp_path / 'a'}"
            " --design FILE") in page
    for r in a.pareto:
        assert f"designs/design_{r['design']:03d}_hop.toml" in page
    assert len(a.trials) == 3 and f"{len(a.trials)} designs" in page


def test_terrain_reaches_both_runs_and_its_file_is_in_the_identity(tmp_path):
    prof = tmp_path / "ground.csv"
    prof.write_text("x,y\n-0.5,0.0\n1.0,0.0\n2.5,0.01\n")
    t = tmp_path / "ground.toml"
    t.write_text('[terrain]\nkind = "profile"\nfile = "ground.csv"\n')
    spec, _ = prepare(gravity=G, out=tmp_path / "o", design=TINY, terrain=t)
    for cfg in spec.configs().values():
        assert cfg.terrain.kind == "profile" and cfg.terrain.file == str(prof.resolve())
    before = spec.identity()
    assert any("terrain.file" in k for k in before["inputs"])
    prof.write_text("x,y\n-0.5,0.0\n1.0,0.0\n2.5,0.02\n")   # the same name, other ground
    assert prepare(gravity=G, out=tmp_path / "o", design=TINY, terrain=t)[0].identity() \
        != before
    # without input files the identity is what older searches stored
    assert "inputs" not in parse_design(TINY, gravity=G).identity()
    bad = tmp_path / "bad.toml"
    bad.write_text('[terrain]\nkind = "slope"\nslope_deg = 95.0\n')
    with pytest.raises(ConfigError, match=r"terrain\.slope_deg = 95\.0"):
        prepare(gravity=G, out=tmp_path / "o", terrain=bad)


@pytest.mark.parametrize("executor", ["process", pytest.param("dask", marks=pytest.mark.slow)])
def test_a_generation_at_a_time_on_workers_gives_the_same_designs(executor, tmp_path):
    # NSGA-II's generation of 2 asked together, run on 2 workers, told in order
    kw = {"gravity": G, "budget": 5, "seed": 11, "design": TINY}
    a = bimodal.design(out=tmp_path / "a", executor="serial", **kw)
    b = bimodal.design(out=tmp_path / "b", executor=executor, max_workers=2, **kw)
    assert b.trials == a.trials and b.new_trials == 5
    for name in ("trials.csv", "pareto.csv", "pareto.nc"):
        assert filecmp.cmp(tmp_path / "a" / name, tmp_path / "b" / name, shallow=False), name


def test_cli_perturb_is_checked_before_any_work(tmp_path):
    out = tmp_path / "o"
    r = runner.invoke(app, ["design", "--gravity", "1.25e-3", "--out", str(out),
                            "--objectives", "robustness", "--perturb", "body.com_x"])
    assert r.exit_code == 2 and r.output.startswith("error: --perturb 'body.com_x': expected"
                                                    " KEY=SD"), r.output
    r = runner.invoke(app, ["design", "--gravity", "1.25e-3", "--out", str(out),
                            "--draws", "2"])
    assert r.exit_code == 2 and "robustness.draws = 2 needs robustness.perturb" in r.output
    r = runner.invoke(app, ["design", "--gravity", "1.25e-3", "--out", str(out),
                            "--margin", "1.5"])
    assert r.exit_code == 2 and r.output.startswith("error: --margin = 1.5 is out of range:"
                                                    " must be a number from 0 to 0.9"), r.output
    assert not out.exists()


def test_the_design_file_in_the_docs_is_valid(tmp_path):
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "docs" / "design.md").read_text()
    f = tmp_path / "ryugu.toml"
    f.write_text(re.search(r"```toml\n(.*?)```", text, re.S).group(1))
    spec = load_design(f, gravity=1.5e-5)
    assert [v.name for v in spec.variables] == ["m_e", "r_e", "k1", "phi0", "omega_vib"]
    assert spec.objectives == ("vibration_speed", "hop_distance", "vibration_cot")
    assert spec.phases == 4 and spec.population == 8 and spec.margin == 0.25


@pytest.mark.slow
def test_ctrl_c_keeps_the_finished_designs_and_sigkill_resumes_identically(tmp_path):
    """As a user runs it: SIGINT stops after the current design (status 130, the outputs of
    the finished ones kept); a search killed with SIGKILL and resumed writes the outputs an
    uninterrupted one does, byte for byte."""
    import os
    import signal
    import subprocess
    import sys
    import time
    from pathlib import Path

    src = str(Path(__file__).resolve().parents[1] / "src")
    env = {**os.environ, "PYTHONPATH": src}
    f = tmp_path / "tiny.toml"
    f.write_text(TINY_TOML)

    def cmd(out, budget, *extra):
        return [sys.executable, "-m", "bimodal", "design", "--gravity", "1.25e-3", "--budget",
                str(budget), "--seed", "7", "--design", str(f), "--out", str(out),
                "--no-progress", *extra]

    def wait_for(out, n):
        for _ in range(600):
            p = out / "trials.csv"
            if p.exists() and len(p.read_text().splitlines()) - 1 >= n:
                return
            time.sleep(0.1)
        raise AssertionError("no designs written")

    # Ctrl-C as in a terminal, even if this test run (an xdist worker) ignores SIGINT
    proc = subprocess.Popen(cmd(tmp_path / "int", 40), env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    wait_for(tmp_path / "int", 1)
    proc.send_signal(signal.SIGINT)
    _out, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    n = len((tmp_path / "int" / "trials.csv").read_text().splitlines()) - 1
    assert 1 <= n < 40 and f"interrupted after {n} of 40 designs" in err

    subprocess.run(cmd(tmp_path / "a", 6), env=env, check=True, capture_output=True)
    proc = subprocess.Popen(cmd(tmp_path / "b", 6), env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    wait_for(tmp_path / "b", 2)
    proc.kill()
    proc.wait()
    subprocess.run(cmd(tmp_path / "b", 6, "--resume"), env=env, check=True,
                   capture_output=True)
    for name in ("trials.csv", "pareto.csv", "pareto.nc"):
        assert filecmp.cmp(tmp_path / "a" / name, tmp_path / "b" / name, shallow=False), name
    # the report too, but for the folder its rerun command names
    assert (tmp_path / "b" / "report.html").read_text() == (
        tmp_path / "a" / "report.html").read_text().replace(str(tmp_path / "a"),
                                                             str(tmp_path / "b"))


def test_the_search_recovers_a_known_front(tmp_path, monkeypatch):
    """NSGA-II as the search runs it (samplers, seeds, constraints) on a ZDT1-like problem
    with two variables (g = 1 + v instead of ZDT1's 1 + 9 v), where the front is known:
    f2 = 1 - sqrt(f1) at v = 0. The designs' scores are replaced by the synthetic ones, so
    nothing is simulated."""
    from bimodal.design import search
    from bimodal.design.objectives import Evaluation
    from bimodal.design.outputs import pareto_front

    spec = parse_design({"variables": {"h0": [0.01, 0.04], "phi0": [0.8, 1.4]},
                         "objectives": ["vibration_cot", "hop_distance"],
                         "search": {"population": 10}}, gravity=G)

    def zdt1(spec, params):
        u = (params["h0"] - 0.01) / 0.03
        v = (params["phi0"] - 0.8) / 0.6
        g = 1.0 + v
        f2 = g * (1.0 - math.sqrt(u / g))
        # f1 minimised as a cost, f2 minimised as minus a distance
        return Evaluation({"vibration_cot": u, "hop_distance": -f2},
                          {"unbalance": -1.0, "vibration_mode": 0.0, "hop_mode": 0.0})

    monkeypatch.setattr(search, "evaluate", zdt1)
    state = search.run_search(spec, budget=100, seed=0, out=tmp_path, progress=False)
    front = pareto_front(state.rows, spec)
    f1 = [r["vibration_cot"] for r in front]
    f2 = [-r["hop_distance"] for r in front]
    # on the true front within 0.05 of f2 (mean; 0.046 measured, and 0.039-0.043 with seeds
    # 1-2, where 100 uniform random designs give 0.047-0.19), spread over most of f1's range
    err = [abs(b - (1.0 - math.sqrt(a))) for a, b in zip(f1, f2, strict=True)]
    assert len(front) >= 10
    assert sum(err) / len(err) < 0.05, (sum(err) / len(err), len(front))
    assert min(f1) < 0.05 and max(f1) > 0.9


def test_ctrl_c_during_a_design_stops_it_at_once_and_the_resume_asks_the_same(tmp_path,
                                                                           monkeypatch,
                                                                           tiny_a):
    # issue 22, class 2: the first Ctrl-C used to let the running design finish (25 s at a
    # load of 10); now it interrupts the evaluation, which --resume redoes under the same k
    import os
    import signal
    import time

    import bimodal.design.search as search

    real, calls, sent = search.evaluate, [], []

    def evaluate(spec, params):
        calls.append(1)
        if len(calls) == 3:                        # during the third design's runs
            sent.append(time.monotonic())
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(30)                         # stands for minutes of simulation
        return real(spec, params)

    monkeypatch.setattr(search, "evaluate", evaluate)
    b = bimodal.design(gravity=G, budget=4, seed=3, out=tmp_path / "b", design=TINY,
                       executor="serial")   # one at a time, in this process
    took = time.monotonic() - sent[0]
    assert b.interrupted and len(b.trials) == 2 and took < 20, took   # not the 30 s sleep
    monkeypatch.setattr(search, "evaluate", real)
    b = bimodal.design(gravity=G, budget=4, seed=3, out=tmp_path / "b", design=TINY,
                       resume=True, executor="serial")
    a, _ = tiny_a   # the same search uninterrupted
    assert b.new_trials == 2 and b.trials == a.trials
