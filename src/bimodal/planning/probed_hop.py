"""A hop command probed from a state a trip reached, and what the probes saw of it (issue 24).

The planner probes hops from where the robot actually is, on the trip's own ground, from a
few rotor angles: at a stall of its crawls (:mod:`.stall`) and in front of (or across) an
obstacle it must hop over (:mod:`.course_hops`). Both keep one :class:`ProbedHop` per
command: the probes' advances and successes, their mean and spread, the mean energy drawn
and duration. Which probe counts as a success is the prober's: upright and far enough
ahead at a stall, upright with both rod tips past the face at an obstacle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class ProbedHop:
    """A hop command (a full ramp to ``F_Md``'s speed at ``T_Md``, braked at ``t_brake``;
    with ``landing`` the landing controller) and its probes from one state."""

    F_Md: float
    T_Md: float
    t_brake: float
    landing: bool
    p_success: float
    advance_m: float
    advance_sd_m: float
    energy_J: float
    duration_s: float
    advances: tuple[float, ...] = ()
    """Each probe's advance (m)."""
    successes: tuple[bool, ...] = ()
    """Each probe's success (the prober's rule)."""

    @property
    def command(self) -> tuple[float, float, bool]:
        """(F_Md, T_Md, landing)."""
        return (self.F_Md, self.T_Md, self.landing)

    def cost_per_m(self, minimize: str) -> float:
        """Duration (s) or energy (J) per metre of mean advance."""
        c = self.duration_s if minimize == "time" else self.energy_J
        return c / self.advance_m if self.advance_m > 0 else math.inf

    def upper(self, sd: float | None = None) -> float:
        """Mean advance + 2 sd (``sd``: this spread, None: the probes' own) (m)."""
        return self.advance_m + 2.0 * (self.advance_sd_m if sd is None else sd)
