"""One vocabulary: every measured quantity reaches the map with its unit and description,
every mode can be drawn, and the contact codes are the core's."""

import math

import pytest

from bimodal.analysis.metrics import Metrics, Window
from bimodal.core import layout as L
from bimodal.model.params import Config
from bimodal.model.vocabulary import (
    HOP_QUANTITIES,
    MODES,
    ROD_QUANTITIES,
    RUN_QUANTITIES,
    VIBRATION_MODES,
    Contact,
    Mode,
)
from bimodal.sweep.cell import DurationPolicy, metrics_record
from bimodal.sweep.dataset import build_dataset
from bimodal.sweep.grid import Grid
from bimodal.views.plotting_map import MODE_MARKERS


def _metrics() -> Metrics:
    hop = {q.name: 0.5 for q in HOP_QUANTITIES}
    return Metrics(mode=Mode.ROTATIONAL_HOPPING.value, velocity_x=0.01, max_tip_height=0.002,
                   contact_fraction=[1.0, 0.9], stick_slip_hz=[2.0, 1.0], window=Window(0, 1),
                   hop=hop, stick_rate_hz=[1.5, 0.5], energy_J=0.3, cost_of_transport=3.0,
                   cost_of_transport_mgd=7.0, velocity_ground=0.02, hop_distance=0.4)


def test_every_quantity_reaches_the_map_with_unit_and_description():
    base = Config()
    grid = Grid.from_mapping({"torque": [0.1]})
    rec = {"status": "ok", "message": "", "capped": False}
    metrics_record(_metrics(), rec)
    ds = build_dataset(grid, {0: rec}, base, DurationPolicy())
    names = [(q, q.name) for q in RUN_QUANTITIES + ROD_QUANTITIES]
    names += [(q, f"hop_{q.name}") for q in HOP_QUANTITIES]
    for q, var in names:
        assert var in ds, var
        assert ds[var].attrs["long_name"] == q.description, var
        assert ds[var].attrs["units"] == q.unit, var
        assert not math.isnan(float(ds[var].values.ravel()[0])), var
    assert ds["stick_rate_hz"].values.ravel().tolist() == [1.5, 0.5]


def test_metrics_fields_are_all_described():
    described = {q.name for q in RUN_QUANTITIES + ROD_QUANTITIES}
    fields = set(Metrics.__dataclass_fields__) - {"mode", "window", "hop", "extra"}
    assert fields == described


@pytest.mark.parametrize("mode", list(Mode))
def test_every_mode_has_a_marker(mode):
    assert mode.value in MODE_MARKERS


def test_vibration_modes_are_the_enum_s():
    # the wheelie (one rod held up while the other crawls) is vibration propulsion (Sec. 5.3.2)
    assert VIBRATION_MODES == ("crawling", "micro-hopping", "wheelie")
    assert Mode.UNDETERMINED.value not in MODES and not Mode.UNDETERMINED.is_vibration


def test_contact_codes_are_the_core_s():
    assert [int(c) for c in Contact] == [L.CONTACT_AIR, L.CONTACT_STICK, L.CONTACT_SLIP_FWD,
                                         L.CONTACT_SLIP_BWD]
