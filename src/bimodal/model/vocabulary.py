"""The words every layer shares: locomotion modes, rod contact states, and the measured
quantities with their units and meanings.

Each is defined once, here. The sweep's variables and their ``long_name``/``units``, the
map legends, the CLI's metric rows and the report are generated from these tables, so a
quantity added here reaches all of them (``tests/test_vocabulary.py`` checks it).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum, StrEnum
from typing import TYPE_CHECKING

import numpy as np

from bimodal.core import layout as L

if TYPE_CHECKING:
    import xarray as xr


class Mode(StrEnum):
    """Locomotion mode of a run (Sec. 3.1.2, 4.1, 5.3.2; ``ballistic``, ``tumbling``,
    ``tilted`` and ``undetermined`` ours). The rules: :func:`bimodal.analysis.metrics.analyse`
    and docs/model.md, "Locomotion modes"."""

    STATIONARY = "stationary"
    CRAWLING = "crawling"
    MICRO_HOPPING = "micro-hopping"
    """Rods lose contact while the attitude stays within the micro-hop band."""
    ROTATIONAL_HOPPING = "rotational-hopping"
    """A lift-off launched by the reaction torque's rotation, from a corner or a rod."""
    BALLISTIC = "ballistic"
    TUMBLING = "tumbling"
    """The body turned over (beyond the tumble angle) without a hop the hop metrics describe."""
    WHEELIE = "wheelie"
    """Vibration propulsion with one rod held off the ground (Sec. 5.3.2, "like a motorcycle
    wheelie")."""
    TILTED = "tilted"
    """Rods lose contact with the attitude outside the micro-hop band, short of a tumble,
    and no hop: neither micro-hopping nor a hop."""
    UNDETERMINED = "undetermined"

    @property
    def is_vibration(self) -> bool:
        """True for the vibration-propulsion modes: the region outlined in Fig. 17."""
        return self in (Mode.CRAWLING, Mode.MICRO_HOPPING, Mode.WHEELIE)



MODES = tuple(m.value for m in Mode if m is not Mode.UNDETERMINED)
"""Modes of a simulated run, in map code order (0, 1, ...); code -1 is ``none`` (the cell
diverged or failed). ``undetermined`` (a measurement that cannot tell) gets the next code
when a map or table holds it."""

VIBRATION_MODES = tuple(m.value for m in Mode if m.is_vibration)
"""The vibration-propulsion modes."""


class Contact(IntEnum):
    """Contact state of a rod tip; the codes are the compiled core's (``core.layout``)."""

    AIR = L.CONTACT_AIR
    STICK = L.CONTACT_STICK
    SLIP_FORWARD = L.CONTACT_SLIP_FWD
    SLIP_BACKWARD = L.CONTACT_SLIP_BWD

    @property
    def label(self) -> str:
        return self.name.lower().replace("_", " ")


UNKNOWN_CONTACT = -1
"""Contact code of a tip a measurement did not see."""

CONTACT_FLAGS = " ".join(c.name.lower() for c in Contact)
"""CF ``flag_meanings`` of the contact codes 0, 1, 2, 3."""


@dataclass(frozen=True)
class Quantity:
    """A measured quantity: its name in records and maps, unit and meaning."""

    name: str
    unit: str
    description: str


RUN_QUANTITIES = (
    Quantity("velocity_x", "m/s", "steady mean CoM velocity along X over the analysis window"),
    Quantity("velocity_ground", "m/s", "steady mean velocity along the ground over the analysis"
                                       " window (docs/terrain.md; velocity_x on flat ground)"),
    Quantity("hop_distance", "m", "progress along the ground from a hop's lift-off to its"
                                  " landing"),
    Quantity("max_tip_height", "m", "highest rod tip above the ground in the window"),
    Quantity("energy_J", "J", "energy drawn over the run: mechanical work for the ideal motor,"
                              " electrical for pid (docs/energy.md)"),
    Quantity("cost_of_transport", "J/m", "energy_J per metre of |x(end) - x(start)|"),
    Quantity("cost_of_transport_mgd", "-", "energy_J / (M g d), dimensionless"),
)
"""Scalars of :class:`bimodal.analysis.metrics.Metrics` (besides ``mode``)."""

ROD_QUANTITIES = (
    Quantity("contact_fraction", "-", "fraction of the window each rod tip touches the ground"),
    Quantity("stick_slip_hz", "Hz", "stick-slip frequency of each rod: the largest peak of the"
                                    " spectrum of its stick indicator over the window"),
    Quantity("stick_rate_hz", "Hz", "stick phases per second of each rod (at least"
                                    " MIN_STICK_PERIODS motor periods long, ending in a slip)"),
)
"""Per-rod lists of :class:`bimodal.analysis.metrics.Metrics`."""

HOP_QUANTITIES = (
    Quantity("contact_time", "s", "time of the first edge contact, from the motor start"),
    Quantity("time", "s", "time of lift-off, from the motor start"),
    Quantity("velocity", "m/s", "hop velocity at lift-off (mean over one motor period)"),
    Quantity("vx", "m/s", "hop velocity along X at lift-off"),
    Quantity("vy", "m/s", "hop velocity along Y at lift-off"),
    Quantity("angle_deg", "deg", "hop angle from the ground"),
    Quantity("contact_angle_deg", "deg", "angle between the ground and the line from the CoM"
                                         " to the striking corner at the first edge contact"),
    Quantity("apex_height", "m", "apex height of the hop"),
    Quantity("apex_reached", "-", "1 when the apex came before the run ended"),
    Quantity("landing_time", "s", "time of landing (NaN if the run ended in flight)"),
    Quantity("landing_x", "m", "CoM x at landing"),
    Quantity("from_corner", "-", "1 when the hop was launched from a corner (an edge strike),"
                                 " 0 from a rod"),
    Quantity("launch_tilt_deg", "deg", "attitude at lift-off, from the rest attitude"),
    Quantity("landing_theta", "rad", "attitude on the local ground at landing, in [-pi, pi)"),
    Quantity("end_theta", "rad", "attitude on the local ground at the end of the run (after"
                                 " the landing), in [-pi, pi)"),
    Quantity("tipped", "-", "1 when the attitude at the end of the run is more than"
                            " TIP_ANGLE (0.6 rad) from upright"),
)
"""Keys of ``Metrics.hop`` (:func:`bimodal.analysis.hop.detect_hop`)."""


def fields(quantities: tuple[Quantity, ...]) -> dict[str, tuple[str, str]]:
    """name -> (unit, description), the form the map builder takes."""
    return {q.name: (q.unit, q.description) for q in quantities}


AXIS_SHORT_NAMES: dict[str, str] = {
    "force": "command.F_Md",
    "torque": "command.T_Md",
    "gravity": "environment.gravity",
}
"""Short sweep-axis names and the config keys they stand for (force is applied by
:meth:`~bimodal.model.params.Config.with_force`, so through ``command.force_via``)."""


# --- categorical variables in datasets (CF flag_values / flag_meanings) ---------------

def flag_names(da: xr.DataArray) -> dict[int, str]:
    """Code -> name of a categorical variable (``mode``, ``status``, ``contact``)."""
    return {int(v): s for v, s in zip(np.atleast_1d(da.attrs["flag_values"]),
                                      str(da.attrs["flag_meanings"]).split(), strict=True)}


def decode(da: xr.DataArray) -> xr.DataArray:
    """A categorical variable as names instead of codes (``?`` for an unknown code)."""
    import xarray as xr

    names = flag_names(da)
    out = np.vectorize(lambda c: names.get(int(c), "?"), otypes=[object])(da.values)
    return xr.DataArray(out, dims=da.dims, coords=da.coords, name=da.name)
