"""Terrain (issue 14): the ground as a profile; docs/terrain.md.

The strong checks: a uniform slope is the flat model with gravity tilted by the same
angle (the local-frame contact code against a case that needs none); a rough profile
of RMS 0 runs the profile code path and must give the flat run bit for bit; a motor-off
drop onto rough ground never gains energy; the contact forces on a curved profile are
the gradients of the energies the output reports.
"""

import math

import numpy as np
import pytest

from bimodal.analysis.energy import LOSS_VARS
from bimodal.core import layout as L
from bimodal.core.ground import corner_energy, corner_force_on, vertex_depth, vertex_force
from bimodal.core.terrain import surface
from bimodal.model.params import Config, ConfigError, hopping_preset, vibration_preset
from bimodal.model.terrain import build_terrain, to_ground
from bimodal.simulation import pack, simulate, static_equilibrium
from bimodal.sweep.grid import canonical_key


def tilted(cfg, deg):
    """The flat model with gravity tilted as on a slope of ``deg`` (uphill toward +X)."""
    a = math.radians(deg)
    g = cfg.environment.gravity
    return cfg.replace(**{"environment.gravity": g * math.cos(a),
                          "environment.gravity_x": -g * math.sin(a)})


def on_slope(cfg, deg):
    return cfg.replace(**{"terrain.kind": "slope", "terrain.slope_deg": deg})


def rel(a, b):
    return abs(a - b) / max(abs(a), abs(b), 1e-300)


# --- flat and RMS 0 --------------------------------------------------------------------

def test_default_terrain_is_flat_and_packs_kind_zero():
    inp = pack(Config())
    assert Config().terrain.kind == "flat"
    assert inp.p[L.P_TKIND] == L.TERRAIN_FLAT


def test_rough_profile_of_rms_zero_is_flat_bit_for_bit(vib):
    # the rough kind runs the profile code (core/tip_terrain.py, corner_force_on) on a grid
    # of zero heights; flat runs the paper's code: every output must be identical
    cfg = vib.replace(**{"sim.duration": 3.0})
    rough = cfg.replace(**{"terrain.kind": "rough", "terrain.rms": 0.0})
    assert pack(rough).p[L.P_TKIND] == L.TERRAIN_GRID
    a, b = simulate(cfg).data, simulate(rough).data
    for name in a.data_vars:
        assert np.array_equal(a[name].values, b[name].values), name


def test_level_hop_on_a_zero_slope_is_flat_bit_for_bit():
    cfg = hopping_preset().replace(**{"sim.duration": 1.0})
    a = simulate(cfg).data
    b = simulate(on_slope(cfg, 0.0)).data
    for name in a.data_vars:
        assert np.array_equal(a[name].values, b[name].values), name


# --- slope = tilted gravity ------------------------------------------------------------

CRAWL = {"F_Md": 0.092, "environment.gravity": 1.25e-3, "motor.theta_M0": math.pi / 2}


@pytest.mark.parametrize("state,deg", [
    ("crawling", 6.0), ("crawling", -8.0),
    ("micro-hopping", 6.0),
    ("micro-hopping", -8.0),
])
def test_vibration_on_a_slope_equals_flat_with_tilted_gravity(vib, state, deg):
    # crawling: 0.092 N at 1.25e-3 G from phase pi/2 (at 1e-3 G the presets' robot micro-hops
    # at -8 deg); micro-hopping: the preset at 7.5e-4 G (it crawls at 1.25e-3 G)
    cfg = vib.with_force(CRAWL["F_Md"]).replace(
        **{k: v for k, v in CRAWL.items() if k != "F_Md"}) if state == "crawling" else \
        vib.replace(**{"environment.gravity": 7.5e-4})
    cfg = cfg.replace(**{"sim.duration": 5.0})
    flat, slope = simulate(tilted(cfg, deg)), simulate(on_slope(cfg, deg))
    a = math.radians(deg)
    # the whole motion in the slope's frame: progress, height and attitude from the ground
    x, y = flat["x"].values, flat["y"].values
    s, d = slope["s"].values, slope["height"].values
    # round-off of the two frames, grown by the micro-hops: up to 1.5e-8 m measured (a frame
    # error would be of the motion's own size, millimetres)
    assert np.abs((s - s[0]) - (x - x[0])).max() < 5e-8
    assert np.abs(d - y).max() < 5e-8
    assert np.abs(slope["theta"].values - a - flat["theta"].values).max() < 1e-6
    mf, ms = flat.metrics(), slope.metrics()
    assert mf.mode == ms.mode == state
    assert rel(ms.velocity_ground, mf.velocity_x) < 1e-5     # measured: up to 2.3e-6
    # the highest tip, to the positions' round-off (5e-8 m above) or relative 1e-6
    assert abs(ms.max_tip_height - mf.max_tip_height) < max(1e-6 * mf.max_tip_height, 5e-8)
    assert ms.contact_fraction == pytest.approx(mf.contact_fraction, rel=1e-6)
    # the rod forces in the local frame (sharp at touch-downs, so relative to their peak): the
    # inextensible rod's penalty (1e6 N/m) turns the frames' 1e-9 m of round-off into up to
    # 9.2e-3 of the peak at a stick-slip event (measured: crawling at -8 deg on the presets'
    # robot); a frame error would be order 1
    for name in ("N", "F_f"):
        peak = float(np.abs(flat[name].values).max())
        assert float(np.abs(slope[name].values - flat[name].values).max()) < 2e-2 * peak


@pytest.mark.parametrize("deg", [5.0, 12.0])
def test_hop_on_a_slope_equals_flat_with_tilted_gravity(deg):
    # at 5 deg the front root is pressed to the floor during the strike: the rod must see the
    # floor in the slope's frame (docs/terrain.md, "Slope against tilted gravity")
    cfg = hopping_preset().replace(**{"sim.duration": 1.5})
    mf, ms = simulate(tilted(cfg, deg)).metrics(), simulate(on_slope(cfg, deg)).metrics()
    assert mf.mode == ms.mode == "rotational-hopping"
    for key in ("time", "contact_time"):
        assert ms.hop[key] == pytest.approx(mf.hop[key], abs=1.5e-3)  # same sample
    for key in ("velocity", "vx", "vy", "angle_deg", "contact_angle_deg"):
        assert rel(ms.hop[key], mf.hop[key]) < 1e-6, key


def test_rest_on_a_slope_is_the_tilted_rest_rotated(vib):
    deg = 10.0
    a = math.radians(deg)
    ef, es = static_equilibrium(tilted(vib, deg)), static_equilibrium(on_slope(vib, deg))
    assert es["theta"] - a == pytest.approx(ef["theta"], abs=1e-9)
    # height above the slope = the flat equilibrium height
    d = es["y"] * math.cos(a) - es["x"] * math.sin(a)
    assert d == pytest.approx(ef["y"], abs=1e-9)


def test_slope_measurements_are_the_rotation_into_the_slope_frame():
    t = on_slope(Config(), 20.0).terrain
    a = math.radians(20.0)
    x = np.array([0.0, 0.1, -0.3])
    y = np.array([0.05, 0.0, 0.2])
    s, d = to_ground(t, x, y)
    assert np.allclose(s, x * math.cos(a) + y * math.sin(a), rtol=0, atol=1e-15)
    assert np.allclose(d, y * math.cos(a) - x * math.sin(a), rtol=0, atol=1e-15)


def test_straight_csv_profile_equals_the_analytic_slope(vib, tmp_path):
    # the grid path (resampled CSV, C1 cubic, foot-point measurements) against the analytic
    deg = 7.0
    xs = np.linspace(-0.5, 1.0, 301)
    f = tmp_path / "line.csv"
    m = math.tan(math.radians(deg))
    f.write_text("x,y\n" + "".join(f"{float(x)!r},{float(x) * m!r}\n" for x in xs))
    cfg = vib.replace(**{"sim.duration": 3.0})
    a = simulate(on_slope(cfg, deg))
    b = simulate(cfg.replace(**{"terrain.kind": "profile", "terrain.file": str(f)}))
    assert np.abs(a["x"].values - b["x"].values).max() < 1e-7
    assert np.abs(a["height"].values - b["height"].values).max() < 1e-7
    assert rel(a.metrics().velocity_ground, b.metrics().velocity_ground) < 1e-4


# --- energy ----------------------------------------------------------------------------

def _drop_onto_rough_ground(vib, seed, rms, ell, height):
    """A motor-off drop onto rough ground, 40 s: the run, the drop energy M g h, the total
    losses booked and the residual E + losses - E(0) at every sample."""
    cfg = vib.replace(**{"command.omega_Md": 0.0, "terrain.kind": "rough", "terrain.rms": rms,
                         "terrain.seed": seed, "terrain.correlation_length": ell,
                         "sim.drop_height": height, "sim.duration": 40.0, "sim.output_dt": 1e-2})
    r = simulate(cfg)
    drop = cfg.body.M * cfg.environment.g * height
    e = r["energy"].values
    losses = sum(r[v].values for v in LOSS_VARS.values()) + r["tip_friction_negative"].values
    return r, drop, losses, e + losses - e[0]


def _check_drop(r, drop, losses, residual):
    e = r["energy"].values
    assert (e - np.minimum.accumulate(e)).max() < 1e-3 * drop      # never gains energy
    friction = r["friction_work"].values.sum(axis=1)
    assert (e + friction - e[0]).max() < 1e-3 * drop
    assert e[-1] < e[0] - 0.5 * drop
    # and the losses account for what it lost, at every sample (before the corner and edge
    # fixes of issue 20/24 the 10 cm drops missed 2-8 % of their losses, and a 3 cm drop onto
    # 5 mm RMS ground (seed 1) gained 1700 times its drop energy)
    assert np.abs(residual).max() < 0.01 * losses[-1]


@pytest.mark.parametrize(("seed", "rms", "ell", "height", "corners"), [
    (0, 1e-3, 1e-2, 0.01, False),
    # a rod touching down on a bump's flank slipped 3.3 mm past the first balance, through
    # ground where it sticks, and gained 4.9e-5 J (0.9 % of the drop energy) at 35.43 s
    (0, 3e-3, 5e-3, 0.1, True),
    (1, 5e-3, 5e-3, 0.03, True),
    (2, 2e-3, 1e-2, 0.1, True)])
def test_motor_off_drop_onto_rough_ground_never_gains_energy(vib, seed, rms, ell, height, corners):
    r, drop, losses, residual = _drop_onto_rough_ground(vib, seed, rms, ell, height)
    assert (r["corner_contacts"].values.max() > 0) == corners   # the case it is meant to be
    _check_drop(r, drop, losses, residual)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1, 2, 3])
@pytest.mark.parametrize(("rms", "ell"), [(3e-3, 5e-3), (2e-3, 1e-2), (5e-3, 5e-3)])
@pytest.mark.parametrize("height", [0.03, 0.1])
def test_motor_off_drops_onto_rough_ground_never_gain_energy(vib, seed, rms, ell, height):
    _check_drop(*_drop_onto_rough_ground(vib, seed, rms, ell, height))


def _curved():
    """A rough grid profile (p, prof) with curvature."""
    cfg = Config().replace(**{"terrain.kind": "rough", "terrain.rms": 2e-3,
                              "terrain.correlation_length": 5e-3})
    inp = pack(cfg)
    return inp.p, inp.prof


@pytest.mark.parametrize("x", [0.0123, 0.0371, -0.02])
def test_corner_spring_force_is_the_gradient_of_its_energy_on_a_curved_profile(x):
    p, prof = _curved()
    p = p.copy()
    p[L.P_KY], p[L.P_KX], p[L.P_DY], p[L.P_DX] = 1e4, 5e3, 0.0, 0.0
    p[L.P_MUES] = 10.0      # stuck, so the tangential spring acts
    h, dh, d2h = surface(x, p, prof)
    assert abs(d2h) > 1.0   # really curved here
    xc = x - 2e-5
    ye = h - 3e-5

    def energy(xe, yv):
        return corner_energy(xe, yv, xc, p, *surface(xe, p, prof))

    cs = np.zeros(L.NCS)
    cs[L.C_ON] = 1.0
    cs[L.C_XC] = xc
    fx, fy = corner_force_on(x, ye, 0.0, 0.0, p, cs, h, dh, d2h, 1e-4)
    eps = 1e-9
    gx = -(energy(x + eps, ye) - energy(x - eps, ye)) / (2 * eps)
    gy = -(energy(x, ye + eps) - energy(x, ye - eps)) / (2 * eps)
    # the normal spring exactly; the tangential spring to its linearised anchor height
    assert fy == pytest.approx(gy, rel=1e-4)
    assert fx == pytest.approx(gx, rel=2e-2, abs=1e-4 * abs(fy))


def test_step_edge_force_is_the_gradient_of_its_energy():
    cfg = Config().replace(**{"terrain.kind": "step", "terrain.step_height": 0.02})
    inp = pack(cfg)
    p = inp.p.copy()
    p[L.P_DY] = 0.0
    corners = inp.corners
    vx_, vy_ = p[L.P_TVX], p[L.P_TVY]
    # the step's corner 4 mm inside the body, above its bottom edge, body tilted 0.1 rad
    th = 0.1
    bottom = min(cy for _cx, cy in corners)
    bx, by = 0.02, bottom + 0.004
    x = vx_ - (bx * math.cos(th) - by * math.sin(th))
    y = vy_ - (bx * math.sin(th) + by * math.cos(th))

    def energy(x_, y_, th_):
        d = vertex_depth(vx_, vy_, x_, y_, math.cos(th_), math.sin(th_), corners)[0]
        return 0.5 * p[L.P_KY] * max(d, 0.0) ** 2

    assert energy(x, y, th) > 0.0
    fx, fy, _ = vertex_force(vx_, vy_, x, y, math.cos(th), math.sin(th), 0.0, 0.0, 0.0,
                             corners, p)
    eps = 1e-8
    assert fx == pytest.approx(-(energy(x + eps, y, th) - energy(x - eps, y, th)) / (2 * eps),
                               rel=1e-5)
    assert fy == pytest.approx(-(energy(x, y + eps, th) - energy(x, y - eps, th)) / (2 * eps),
                               rel=1e-5)
    torque = (vx_ - x) * fy - (vy_ - y) * fx
    gth = -(energy(x, y, th + eps) - energy(x, y, th - eps)) / (2 * eps)
    assert torque == pytest.approx(gth, rel=1e-5)


# --- profiles --------------------------------------------------------------------------

def test_rough_profile_has_its_rms_and_is_set_by_the_seed():
    t = Config().replace(**{"terrain.kind": "rough", "terrain.rms": 2e-3}).terrain
    a = build_terrain(t).prof[:, 0]
    b = build_terrain(t).prof[:, 0]
    c = build_terrain(t.__class__(**{**t.__dict__, "seed": 1})).prof[:, 0]
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)
    assert float(np.sqrt(np.mean(a ** 2))) == pytest.approx(2e-3, rel=1e-3)


@pytest.mark.parametrize("kind", ["rough", "plateau"])
def test_no_point_of_the_ground_is_above_its_top(kind, tmp_path):
    """P_TTOP, above which a corner needs no contact test, bounds the cubic between the
    knots too: next to a peak it rises above the highest knot (here 1.125 x a plateau's
    height, at rough peaks a few um), where a corner skipped by the highest knot would
    pass through the ground unseen."""
    if kind == "rough":
        terrains = [Config().replace(**{"terrain.kind": "rough", "terrain.rms": 1e-3,
                                        "terrain.correlation_length": 0.01,
                                        "terrain.seed": seed}).terrain for seed in range(3)]
    else:
        csv = tmp_path / "plateau.csv"
        csv.write_text("x,y\n" + "".join(f"{0.01 * k:.2f},{1e-3 if k in (3, 4) else 0.0}\n"
                                         for k in range(9)))
        terrains = [Config().replace(**{"terrain.kind": "profile",
                                        "terrain.file": str(csv)}).terrain]
    for t in terrains:
        td = build_terrain(t)
        p = np.zeros(L.NP)
        for i, v in td.params.items():
            p[i] = v
        xs = p[L.P_TX0] + np.linspace(0.0, (td.prof.shape[0] - 1) * p[L.P_TDX], 100_001)
        hs = np.array([surface(x, p, td.prof)[0] for x in xs])
        assert hs.max() > td.prof[:, 0].max()      # the cubic's crest is above the knots
        assert hs.max() <= p[L.P_TTOP]
    if kind == "plateau":
        assert hs.max() == pytest.approx(1.125e-3, rel=1e-6)


def test_ground_is_C1_and_the_measurements_follow_it():
    p, prof = _curved()
    xs = np.linspace(-0.1, 0.1, 2001)
    hs = np.array([surface(x, p, prof)[0] for x in xs])
    # height and slope continuous across the knots (C1): left and right limits agree
    knots = p[L.P_TX0] + p[L.P_TDX] * np.arange(prof.shape[0])
    knots = knots[(knots > -0.1) & (knots < 0.1)]
    eps = 1e-10
    left = np.array([surface(k - eps, p, prof)[:2] for k in knots])
    right = np.array([surface(k + eps, p, prof)[:2] for k in knots])
    assert np.abs(left[:, 0] - right[:, 0]).max() < 1e-9     # 2 eps times the slope
    assert np.abs(left[:, 1] - right[:, 1]).max() < 1e-6
    assert np.abs(np.diff(left[:, 1])).max() > 0.01      # and it does bend
    s, d = to_ground(Config().replace(**{"terrain.kind": "rough", "terrain.rms": 2e-3,
                                         "terrain.correlation_length": 5e-3}).terrain, xs, hs)
    assert np.abs(d).max() < 1e-9            # points on the ground are at height 0
    ds = np.diff(s)
    dx = np.diff(xs)
    assert (ds >= dx * (1 - 1e-9)).all()     # arc length grows at least as fast as x
    assert ds.sum() == pytest.approx(np.hypot(dx, np.diff(hs)).sum(), rel=1e-4)


def test_vibration_climbs_a_small_step_and_stays_on_top(vib):
    cfg = vib.replace(**{"terrain.kind": "step", "terrain.step_height": 1e-3,
                         "terrain.step_x": 0.09, "sim.duration": 30.0})
    r = simulate(cfg)
    tips = r["tip_x"].values[-1]
    assert (tips > 0.09 + 1e-3).all()        # both rods on the upper level
    assert (r["tip_y"].values[-1] >= 1e-3 - 1e-4).all()


def test_tall_step_is_met_by_the_body_edge_not_passed_through(vib):
    # a 30 mm wall ahead: the crawling robot's front face runs into the step's corner
    cfg = vib.replace(**{"terrain.kind": "step", "terrain.step_height": 0.03,
                         "terrain.step_x": 0.085, "sim.duration": 25.0})
    r = simulate(cfg)
    assert r["edge_contacts"].values.max() == 1 or r["corner_contacts"].values.max() > 0
    # whatever touches, no corner of the body ever gets inside the wall
    th = r["theta"].values
    x = r["x"].values
    y = r["y"].values
    for cx, cy in cfg.body.corners:
        xe = x + cx * np.cos(th) - cy * np.sin(th)
        ye = y + cx * np.sin(th) + cy * np.cos(th)
        inside = (xe > 0.085 + 1e-3) & (ye < 0.03 - 2e-3)
        assert not inside.any()


# --- configuration ---------------------------------------------------------------------

@pytest.mark.parametrize(("content", "needle"), [
    ("x,y\n0,0\n", "has 1 points: must have at least 2"),
    ("x,y\n0,0\n0.2,0\n0.1,0\n", "out of order"),
    ("x,y\n0,0\n0.1,nan\n", "must be finite"),
    ("x,y\n0,0\n0.1,abc\n", "is not two numbers"),
])
def test_bad_profile_csv_is_a_one_line_error(tmp_path, content, needle):
    f = tmp_path / "p.csv"
    f.write_text(content)
    cfg = Config().replace(**{"terrain.kind": "profile", "terrain.file": str(f)})
    with pytest.raises(ConfigError) as err:
        pack(cfg)
    msg = str(err.value)
    assert "terrain.file" in msg and needle in msg and "\n" not in msg


def test_profile_without_a_file_and_bad_values_are_refused(tmp_path):
    with pytest.raises(ConfigError, match=r"terrain\.file"):
        pack(Config().replace(**{"terrain.kind": "profile"}))
    with pytest.raises(ConfigError, match="does not exist"):
        pack(Config().replace(**{"terrain.kind": "profile",
                                 "terrain.file": str(tmp_path / "none.csv")}))
    with pytest.raises(ConfigError, match=r"terrain\.slope_deg = 75\.0 is out of range"):
        Config().replace(**{"terrain.slope_deg": 75.0})
    with pytest.raises(ConfigError, match=r"terrain\.kind = 'hilly' is not allowed"):
        Config().replace(**{"terrain.kind": "hilly"})
    with pytest.raises(ConfigError, match=r"terrain\.x_max"):
        Config().replace(**{"terrain.x_max": -1.0})


def test_terrain_keys_are_sweep_axes():
    assert canonical_key("terrain.slope_deg") == "terrain.slope_deg"
    assert canonical_key("terrain.rms") == "terrain.rms"
    cfg = vibration_preset().replace(**{"terrain.kind": "rough", "terrain.rms": 2e-3})
    assert cfg.terrain.rms == 2e-3


def test_a_terrain_axis_on_flat_ground_switches_to_its_kind():
    from bimodal.sweep.grid import apply_assignments

    base = vibration_preset()
    cfg = apply_assignments(base, [("terrain.slope_deg", 10.0)])
    assert cfg.terrain.kind == "slope" and cfg.terrain.slope_deg == 10.0
    assert apply_assignments(base, [("terrain.rms", 1e-3)]).terrain.kind == "rough"
    chosen = base.replace(**{"terrain.kind": "profile"})
    assert apply_assignments(chosen, [("terrain.rms", 1e-3)]).terrain.kind == "profile"


def test_study_findings_come_from_the_ensemble_means():
    from bimodal.apps.terrain_study import summarise

    recs = []
    for value, vs in ((0.0, [0.010, 0.012]), (10.0, [0.004, 0.002]), (20.0, [-0.002, -0.004])):
        for v in vs:
            recs.append({"study": "slope", "mode": "vibration", "value": value, "status": "ok",
                         "locomotion": "crawling", "velocity_ground": v,
                         "hop_distance": math.nan})
    for value, cleared in ((0.001, [True, True]), (0.005, [True, False]), (0.01, [False, False])):
        for c in cleared:
            recs.append({"study": "step", "mode": "vibration", "value": value, "status": "ok",
                         "locomotion": "crawling", "velocity_ground": 0.0,
                         "hop_distance": math.nan, "cleared": c})
    f = summarise(recs)["findings"]
    # mean 3 mm/s at 10 deg, -3 mm/s at 20 deg: the zero crossing is at 15 deg
    assert f["vibration_stops_climbing_deg"] == pytest.approx(15.0)
    assert f["vibration_highest_step_all_members_m"] == 0.001
    assert f["vibration_highest_step_any_member_m"] == 0.005


@pytest.mark.slow
def test_terrain_study_runs_end_to_end(tmp_path):
    from bimodal.apps.terrain_study import run_study

    s = run_study(tmp_path, phases=1, workers=1, quick=True)
    assert {p.name for p in tmp_path.iterdir()} >= {"terrain_study.json", "terrain_slope.png",
                                                     "terrain_rough.png", "terrain_step.png"}
    assert all(r["status"] == "ok" for r in s["records"])
