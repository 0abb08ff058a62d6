"""Energy accounting of a run, from the cumulative terms the compiled core records.

>>> b = energy_budget(simulate(hopping_preset()))
>>> b.energy_J, b.cost_of_transport, b.residual_J

The core accumulates, with the same discretization as the motion (docs/energy.md):

- ``drive_work``: the net mechanical work of the motor on the robot, the integral of
  Q_M omega_M where Q_M is the torque on the rotor *including* the eccentric weight's
  gravity and inertial load (the rotor gets +Q_M, the body the reaction -Q_M; the pair's
  net power is Q_M times the rotor speed relative to the body);
- ``electrical_energy`` and ``copper_loss`` (PID motor): the integrals of V I and
  I^2 R_M with the held voltage V and the current I = (V - K_T omega_M) / R_M;
- the dissipations: rod joint damping (Eq. 11, plus rod energy released at lift-off),
  tip friction, corner dashpots (Eqs. 23-24) and the corner slider (Eq. 24, plus the
  spring energy released when a corner leaves the ground);
- ``energy_drawn``: what a supply without regeneration delivers, the integral of the
  positive part of the input power (drive power for the ideal motor, V I for the PID).

**Which energy is "the" energy.** ``energy_J`` is ``energy_drawn``: for the ideal
motor that is mechanical work only (the ideal motor has no electrical model); for the
PID motor it is electrical and includes the copper loss. Braking energy is not
recovered in it. The net input (``net_input_J``) is what the balance uses:

    E(end) - E(start) + losses = drive work          (``residual_J`` is the difference)

with E the recorded kinetic + gravitational + elastic energy. The PID motor's rotor
carries the eccentric weight's load (``motor.rotor_load = "coupled"``, docs/model.md),
so its electrical energy minus copper loss is the drive work (``pid_unmodelled_J`` ~ 0);
with ``"none"`` (T_r = 0 as printed) they differ by the load's work.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from bimodal.simulation.result import SimulationResult

LOSS_VARS = {
    "rod_damping": "rod_damping_loss",
    "tip_friction": "tip_friction_loss",
    "corner_damping": "corner_damping_loss",
    "corner_slide": "corner_slide_loss",
}
"""Name of each dissipation in the budget -> recorded variable."""

ENERGY_VARS = ("drive_work", "electrical_energy", "copper_loss", "energy_drawn",
               *LOSS_VARS.values())


@dataclass(frozen=True)
class EnergyBudget:
    """Energy terms of a run between two times (J, m; NaN where not defined).

    Attributes
    ----------
    energy_J : float
        Energy drawn (see the module docstring): mechanical for the ideal motor,
        electrical for the PID motor; braking is not recovered.
    net_input_J : float
        Net drive work (ideal) or net electrical energy (PID), braking recovered.
    drive_work_J, electrical_J, copper_loss_J : float
        The motor terms.
    losses : dict
        Dissipation by element (keys of :data:`LOSS_VARS`).
    delta_E_J : float
        Change of kinetic + gravitational + elastic energy.
    residual_J : float
        delta_E + losses - drive work: what the bookkeeping misses.
    pid_unmodelled_J : float
        PID only: drive work - (electrical - copper): about 0 with the rotor's load
        (``motor.rotor_load = "coupled"``), the load's work with ``"none"``.
    distance_m : float
        |x(end) - x(start)| of the CoM.
    cost_of_transport : float
        energy_J / distance_m (J/m).
    cost_of_transport_mgd : float
        energy_J / (M g distance_m), dimensionless (NaN without gravity).
    """

    energy_J: float
    net_input_J: float
    drive_work_J: float
    electrical_J: float
    copper_loss_J: float
    losses: dict[str, float]
    delta_E_J: float
    residual_J: float
    pid_unmodelled_J: float
    distance_m: float
    cost_of_transport: float
    cost_of_transport_mgd: float

    @property
    def total_loss_J(self) -> float:
        """Sum of the dissipations (J)."""
        return float(sum(self.losses.values()))

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["total_loss_J"] = self.total_loss_J
        return d


def has_energy(result: SimulationResult) -> bool:
    """True when the result carries the core's energy columns (simulations do)."""
    return all(v in result.data for v in ENERGY_VARS)


def _nan_budget() -> EnergyBudget:
    nan = math.nan
    return EnergyBudget(nan, nan, nan, nan, nan, {k: nan for k in LOSS_VARS}, nan, nan, nan,
                        nan, nan, nan)


def cost_of_transport(energy_J: float, distance_m: float, M: float, g: float
                      ) -> tuple[float, float]:
    """(J/m, dimensionless E / (M g d)); NaN where the distance or g is zero."""
    if not (distance_m > 0.0 and math.isfinite(energy_J)):
        return math.nan, math.nan
    per_m = energy_J / distance_m
    return per_m, (per_m / (M * g) if g > 0.0 else math.nan)


def energy_budget(result: SimulationResult, start: float | None = None,
                  end: float | None = None) -> EnergyBudget:
    """The energy budget between ``start`` and ``end`` (s; default: the whole run).

    Measured data has no energy columns: every field is then NaN.
    """
    if not has_energy(result) or len(result.time) == 0:
        return _nan_budget()
    t = result.time
    i0 = 0 if start is None else int(min(max(t.searchsorted(start), 0), len(t) - 1))
    i1 = len(t) - 1 if end is None else int(min(max(t.searchsorted(end, "right") - 1, i0),
                                                len(t) - 1))
    d = result.data

    def delta(name: str) -> float:
        v = d[name].values
        return float(v[i1] - v[i0])

    cfg = result.config
    pid = cfg.motor.model == "pid"
    drive = delta("drive_work")
    elec = delta("electrical_energy")
    copper = delta("copper_loss")
    losses = {k: delta(v) for k, v in LOSS_VARS.items()}
    de = delta("energy")
    residual = de + sum(losses.values()) - drive
    drawn = delta("energy_drawn")
    x = d["x"].values
    dist = float(abs(x[i1] - x[i0]))
    per_m, mgd = cost_of_transport(drawn, dist, cfg.body.M, cfg.environment.g)
    return EnergyBudget(
        energy_J=drawn, net_input_J=elec if pid else drive, drive_work_J=drive,
        electrical_J=elec if pid else math.nan, copper_loss_J=copper if pid else math.nan,
        losses=losses, delta_E_J=de, residual_J=residual,
        pid_unmodelled_J=drive - (elec - copper) if pid else math.nan,
        distance_m=dist, cost_of_transport=per_m, cost_of_transport_mgd=mgd)
