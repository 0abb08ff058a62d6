"""Locomotion modes (docs/model.md, "Locomotion modes"): the vibration rules on their own,
constructed motions, and simulated map cells of each kind (issue 26)."""

import math

import numpy as np
import pytest

from bimodal.analysis.hop import HOP_TILT_DEG, attitude_deg, detect_hop, tilt_deg
from bimodal.analysis.metrics import (
    AIR_FRACTION,
    MICRO_HOP_BAND_DEG,
    STATIONARY_SPEED,
    TUMBLE_DEG,
    WHEELIE_CONTACT,
    analyse,
    front_rod,
    vibration_mode,
)
from bimodal.model.params import hopping_preset
from bimodal.model.vocabulary import VIBRATION_MODES, Contact, Mode
from bimodal.simulation import simulate
from bimodal.simulation.result import SimulationResult
from bimodal.sweep import decode, sweep

V = 0.01   # a moving robot (m/s), well above STATIONARY_SPEED


@pytest.mark.parametrize(("velocity", "contact", "tilt", "mode"), [
    (0.5 * STATIONARY_SPEED, [0.2, 0.3], 40.0, Mode.STATIONARY),   # speed decides first
    (V, [1.0, 1.0], 0.0, Mode.CRAWLING),
    (V, [1.0, 1.0 - 0.5 * AIR_FRACTION], 30.0, Mode.CRAWLING),     # touching: attitude moot
    (V, [WHEELIE_CONTACT, 1.0], 0.0, Mode.WHEELIE),                  # front (rod 0) held up
    (V, [0.0, 1.0], 20.0, Mode.WHEELIE),
    (V, [1.0, 0.0], 30.0, Mode.TILTED),            # the rear held up, pitched onto the front
    (V, [1.0, 0.0], 5.0, Mode.MICRO_HOPPING),
    (V, [0.0, 0.9], 0.0, Mode.MICRO_HOPPING),       # the other rod also leaves: no wheelie
    (V, [0.8, 0.9], MICRO_HOP_BAND_DEG, Mode.MICRO_HOPPING),
    (V, [0.8, 0.9], -MICRO_HOP_BAND_DEG - 1.0, Mode.TILTED),
    (-V, [0.8, 0.9], 2.0, Mode.MICRO_HOPPING),     # backwards is still a gait
])
def test_vibration_mode(velocity, contact, tilt, mode):
    assert vibration_mode(velocity, contact, tilt_deg=tilt, front=0) == mode.value


def test_no_wheelie_without_a_known_front():
    assert vibration_mode(V, [0.0, 1.0]) == Mode.MICRO_HOPPING.value


def test_the_front_rod_is_the_one_ahead(vib):
    assert vib.elastic.roots[0][0] > 0 > vib.elastic.roots[1][0]
    assert front_rod(vib) == 0 and front_rod(vib, -V) == 1


def test_vibration_region():
    """Fig. 17's vibration propulsion: crawling, micro-hopping and the wheelie (Sec. 5.3.2)."""
    assert set(VIBRATION_MODES) == {"crawling", "micro-hopping", "wheelie"}
    assert not Mode.TILTED.is_vibration and not Mode.TUMBLING.is_vibration


def test_thresholds_agree():
    """A lift-off beyond the micro-hop band is a hop, within it a micro-hop."""
    assert HOP_TILT_DEG == MICRO_HOP_BAND_DEG < TUMBLE_DEG


# --- constructed motions --------------------------------------------------------------

@pytest.fixture(scope="module")
def crawl(vib):
    """A short vibration-preset run made a crawl: every tip kept on the ground (its
    micro-hops' flights removed); tests overwrite theta."""
    r = simulate(vib.replace(**{"sim.duration": 10.0}))
    ds = r.data.copy(deep=True)
    contact = ds["contact"].values
    contact[contact == int(Contact.AIR)] = int(Contact.STICK)
    ds["air_time"].values[...] = 0.0
    r = SimulationResult(r.config, ds)
    assert detect_hop(r) is None
    assert analyse(r).mode == Mode.CRAWLING.value
    return r


def _turned(result: SimulationResult, degrees: float) -> SimulationResult:
    """The run with the body turning steadily by ``degrees`` after the ramp."""
    ds = result.data.copy(deep=True)
    t = result.time
    cfg = result.config
    ramp_end = cfg.command.t_start + cfg.ramp_time
    turn = np.radians(degrees) * np.clip((t - ramp_end) / (t[-1] - ramp_end), 0.0, 1.0)
    ds["theta"].values[...] = ds["theta"].values + turn
    return SimulationResult(cfg, ds)


def test_tilt_is_unwrapped_and_attitude_is_a_pose(crawl):
    r = _turned(crawl, 365.0)
    assert tilt_deg(r)[-1] == pytest.approx(365.0, abs=1.0)
    assert attitude_deg(r)[-1] == pytest.approx(5.0, abs=1.0)   # a turn on: nearly upright
    assert np.all((attitude_deg(r) >= -180.0) & (attitude_deg(r) < 180.0))


def test_a_body_that_turned_over_tumbled(crawl):
    m = analyse(_turned(crawl, -180.0))
    assert m.mode == Mode.TUMBLING.value
    assert any("deg from its rest attitude without a hop" in n for n in m.extra["notes"])
    # a full turn that ends upright is a tumble too: the turn counts, not the final pose
    assert analyse(_turned(crawl, 360.0)).mode == Mode.TUMBLING.value


def test_turning_less_than_the_tumble_angle_is_not_a_tumble(crawl):
    # every tip touching: a crawl, whatever the attitude
    assert analyse(_turned(crawl, 0.8 * TUMBLE_DEG)).mode == Mode.CRAWLING.value


# --- simulated cells ------------------------------------------------------------------

@pytest.fixture(scope="module")
def cells():
    """Map cells of each kind (the quick map's, docs/model.md), 4 initial phases each."""
    grid = {"force": [2.5, 7.5], "torque": [0.0, 0.0075, 0.0225]}
    return sweep(hopping_preset(), grid, phases=4, progress=False, executor="serial")


def _cell(ds, force, torque):
    c = ds.sel(force=force, torque=torque)
    return c, decode(c["mode"]).values.astype(str)


def test_micro_hopping_cell(cells):
    _, modes = _cell(cells, 2.5, 0.0)
    assert set(modes) == {"micro-hopping"}


def test_pitched_onto_the_front_rod_is_tilted_not_a_wheelie():
    """At 1.47 N, 12.6 mN m (one of the experiment's 25 conditions) the body pitches nose-down
    onto its front rod, the rear rod held up: the paper's wheelie lifts the front (Sec. 5.3.2),
    so this is ``tilted``. (Measured on the presets' robot: 3 of 4 phases keep the front rod
    down all the time, the fourth bounces on it, 43 % contact. Since issue 24's corner slider
    the phase-0 member, on its way there, leaves the ground from a corner at 4.24 s at
    4.9 mm/s and 23 deg, a small rotational hop the classifier counts; the other three are
    tilted, as before.)"""
    ds = sweep(hopping_preset(), {"force": [1.47], "torque": [0.0126]}, phases=4,
               progress=False, executor="serial")
    c, modes = _cell(ds, 1.47, 0.0126)
    assert np.sum(modes == "tilted") >= 3
    hopped = modes != "tilted"
    assert set(modes[hopped]) <= {"rotational-hopping"}
    assert np.all(c["hop_from_corner"].values[hopped] == 1.0)
    assert np.all(c["hop_velocity"].values[hopped] < 0.01)      # a small hop, not a launch
    cf = c["contact_fraction"].values          # (member, rod)
    assert np.all(cf[:, 1] <= WHEELIE_CONTACT)                  # the rear rod held up: no wheelie
    assert np.sum(cf[:, 0] > 1.0 - AIR_FRACTION) >= 3 and np.all(cf[:, 0] > 0.25)


def test_tilted_cell_rods_leave_out_of_the_band(cells):
    c, modes = _cell(cells, 2.5, 0.0225)
    tilted = modes == "tilted"
    assert tilted.sum() >= 2
    assert np.all(np.isnan(c["hop_time"].values[tilted]))     # no hop


def test_corner_hop_cell(cells):
    c, modes = _cell(cells, 7.5, 0.0075)
    assert set(modes) == {"rotational-hopping"}
    assert np.all(c["hop_from_corner"].values == 1.0)
    assert np.all(np.isfinite(c["hop_contact_angle_deg"].values))


def test_rod_hop_and_tumble_cell(cells):
    """At 7.5 N, 22.5 mN m some phases launch from a rod, the others tumble."""
    c, modes = _cell(cells, 7.5, 0.0225)
    hops = modes == "rotational-hopping"
    assert hops.any() and (modes == "tumbling").any()
    rod = hops & (c["hop_from_corner"].values == 0.0)
    assert rod.any()
    assert np.all(np.abs(c["hop_launch_tilt_deg"].values[rod]) > HOP_TILT_DEG)
    assert np.all(np.isnan(c["hop_contact_angle_deg"].values[rod]))   # no corner struck
    assert np.all(np.isnan(c["hop_time"].values[modes == "tumbling"]))


def test_a_tumble_turned_past_the_tumble_angle(cells):
    """The tumbling member of the cell above, run again as the sweep ran it: no hop, turned
    beyond TUMBLE_DEG."""
    from bimodal.simulation.ensemble import phases_over_a_turn
    from bimodal.sweep import DurationPolicy, apply_assignments

    c, modes = _cell(cells, 7.5, 0.0225)
    i = int(np.flatnonzero(modes == "tumbling")[0])
    cfg = apply_assignments(hopping_preset(), (("command.F_Md", 7.5), ("command.T_Md", 0.0225),
                                               ("motor.theta_M0", phases_over_a_turn(4)[i])))
    cfg = cfg.replace(**{"sim.duration": float(c["duration"].values[i]),
                         "sim.stop_after_hop": DurationPolicy().stop_after_hop(cfg),
                         "sim.stop_after_landing": "none"})
    r = simulate(cfg)
    assert detect_hop(r) is None
    assert float(np.abs(tilt_deg(r)).max()) > TUMBLE_DEG
    m = analyse(r)
    assert m.mode == Mode.TUMBLING.value
    assert math.isfinite(float(attitude_deg(r)[-1]))


def test_the_map_viewer_marks_every_mode():
    """The HTML map viewer draws the same markers as ``plot map`` (views/plotting_map.py)."""
    import re
    from pathlib import Path

    import bimodal.apps
    from bimodal.views.plotting_map import MODE_MARKERS

    js = (Path(bimodal.apps.__file__).parent / "viewer_assets" / "viewer_map.js").read_text()
    table = js[js.index("const MODE_MARK = {"):]
    table = table[:table.index("};")]
    marks = dict(re.findall(r'"?([a-z-]+)"?: "(.)"', table))
    assert marks == MODE_MARKERS
    for m in set(marks.values()) - {".", "x"}:   # "x" is drawMarker's fallback
        assert f'm === "{m}"' in js, m


def test_motion_without_drive_is_said_not_to_be_locomotion():
    """Soft, long, shallow rods (a design the design search met) cannot hold the body at
    rest: with the motor off it creeps and turns. The mode names the contacts (both tips
    touch), and a note says nothing drives it; the presets' robot stays at rest."""
    from bimodal import simulate, vibration_preset

    off = {"command.omega_Md": 0.0, "sim.duration": 6.0}
    soft = vibration_preset().replace(**off, **{"elastic.h0": 0.0329, "elastic.phi0": 1.03,
                                                "elastic.k1": 0.0026, "elastic.k2": 0.00245})
    m = simulate(soft).metrics()
    assert abs(m.velocity_ground) > 1e-3   # 3 mm/s: the case the note is for
    assert any("the motor did not turn in the window" in n for n in m.extra["notes"])
    rest = simulate(vibration_preset().replace(**off)).metrics()
    assert rest.mode == "stationary" and "notes" not in rest.extra
