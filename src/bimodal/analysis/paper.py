"""The paper's stated results, each with the band within which ours counts as reproducing it.

This is the one table of claims: ``bimodal reproduce`` checks it, the tests read their bands
from it, and ``bimodal identify geometry`` scores candidates against it. Each claim is reduced
to one number (the ``measure``) with a closed or open acceptance band, in the ``unit`` given;
booleans are numbers too (a strict decrease is "the largest step is < 0").

The bands were set from the paper's text before comparing with any result: a stated
tolerance where the paper gives one (hop angle: "3.1% at maximum", Sec. 4.4), the stated
range where it gives one (contact angle 55-56 deg, widened by the 1 deg resolution of a
camera-measured angle), about +-10% for a single stated value ("2 Hz", "0.28 s"), and
"about 2 mm" read as 1-3 mm.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

INF = math.inf


@dataclass(frozen=True)
class PaperClaim:
    """One stated result of the paper and its acceptance band."""

    key: str
    source: str
    """Section or figure of the paper."""
    statement: str
    paper: str
    """The paper's value, as it states it."""
    measure: str
    """What we compute and compare with the band."""
    unit: str
    lo: float = -INF
    hi: float = INF
    lo_open: bool = False
    hi_open: bool = False
    basis: str = ""
    """Whose result the claim states: ``"simulation"`` (the paper's simulation) or
    ``"experiment"`` (its experiment); empty where the paper states it of both or of the
    model (the older claims)."""

    def holds(self, value: float) -> bool:
        """Whether ``value`` (in :attr:`unit`) lies in the band; NaN never does."""
        if value is None or math.isnan(value):
            return False
        above = value > self.lo if self.lo_open else value >= self.lo
        below = value < self.hi if self.hi_open else value <= self.hi
        return bool(above and below)

    @property
    def band(self) -> str:
        """The band as text, e.g. ``"74.9-79.7 deg"`` or ``"> 0 mm/s"``."""
        u = f" {self.unit}" if self.unit not in ("", "-") else ""
        if self.lo != -INF and self.hi != INF:
            return f"{self.lo:.5g}-{self.hi:.5g}{u}"
        if self.lo != -INF:
            return f"{'>' if self.lo_open else '>='} {self.lo:g}{u}"
        if self.hi != INF:
            return f"{'<' if self.hi_open else '<='} {self.hi:g}{u}"
        return "any"


def _claims(*items: PaperClaim) -> dict[str, PaperClaim]:
    return {c.key: c for c in items}


CLAIMS: dict[str, PaperClaim] = _claims(
    # --- Sec. 3: vibration propulsion ----------------------------------------------------
    PaperClaim("velocity_positive", "Fig. 8", "velocity > 0 at every g (F_Md = 0.219 N)", "> 0",
               "smallest steady velocity over 7.5e-4 ... 1.5e-3 G", "mm/s", lo=0.0,
               lo_open=True),
    PaperClaim("decreasing_in_g_0.092", "Fig. 3",
               "velocity decreases as gravity increases (F_Md = 0.092 N)", "decreasing",
               "largest increase of the velocity from one gravity to the next", "mm/s",
               hi=0.0, hi_open=True),
    PaperClaim("decreasing_in_g_0.164", "Fig. 3",
               "velocity decreases as gravity increases (F_Md = 0.164 N)", "decreasing",
               "largest increase of the velocity from one gravity to the next", "mm/s",
               hi=0.0, hi_open=True),
    PaperClaim("decreasing_in_g_0.219", "Fig. 3, 8",
               "velocity decreases as gravity increases (F_Md = 0.219 N)", "decreasing",
               "largest increase of the velocity from one gravity to the next", "mm/s",
               hi=0.0, hi_open=True),
    PaperClaim("linear_in_g", "Fig. 3, 8", "velocity is linear in gravity (F_Md = 0.219 N)",
               "linear", "R^2 of a straight line through the four velocities", "-", lo=0.9),
    PaperClaim("increasing_in_force", "Fig. 3", "larger F_Md gives larger velocity (1e-3 G)",
               "increasing", "smallest increase from 0.092 to 0.164 to 0.219 N", "mm/s",
               lo=0.0, lo_open=True),
    PaperClaim("crawling_contact", "Sec. 3.3, Fig. 9", "crawling at 1.25e-3 G: tips keep contact",
               "crawling", "smallest fraction of the window a tip touches", "-", lo=0.99),
    PaperClaim("stick_slip_hz", "Fig. 4, 9", "front rod sticks and slips with the 2 Hz motor",
               "2 Hz", "dominant frequency of the front rod's stick indicator", "Hz",
               lo=1.8, hi=2.2),
    PaperClaim("micro_hopping", "Sec. 3.3, Fig. 10", "micro-hopping at 7.5e-4 G",
               "micro-hopping", "fraction of runs classified micro-hopping", "-", lo=0.5),
    PaperClaim("micro_hop_height", "Sec. 3.3, Fig. 10", "maximum micro-hop height at 7.5e-4 G",
               "about 2 mm", "highest tip in the steady window", "mm", lo=1.0, hi=3.0),
    # --- Sec. 4: rotational hopping ------------------------------------------------------
    PaperClaim("hop_velocity_linear", "Fig. 13, 15", "hop velocity linear in reaction torque",
               "linear", "R^2 of a line through the hop speeds at the four torques", "-",
               lo=0.98),
    PaperClaim("hop_angle", "Sec. 4.2.2, 4.4", "hop angle about constant at 77.3 deg",
               "77.3 deg", "hop angle at each of the four torques (all must hold)", "deg",
               lo=77.3 * (1 - 0.031), hi=77.3 * (1 + 0.031)),
    PaperClaim("contact_angle", "Sec. 4.2.2", "contact angle at collision", "55-56 deg",
               "angle of the CoM-to-corner line at first edge contact, each torque", "deg",
               lo=53.0, hi=58.0),
    PaperClaim("contact_time", "Sec. 4.2.2, Fig. 12", "first edge contact (T_Md = 0.132 N m)",
               "0.28 s", "time of the first corner contact after the motor start", "s",
               lo=0.26, hi=0.30),
    # --- Sec. 5: the map ---------------------------------------------------------------
    PaperClaim("map_vibration_below_5mNm", "Sec. 5.3.2",
               "vibration propulsion at every F_Md > 0 for T_Md <= 5 mN m", "all cells",
               "fraction of those cells in a vibration mode", "-", lo=1.0, basis="simulation"),
    PaperClaim("map_velocity_proportional", "Sec. 5.3.2",
               "vibration velocity proportional to F_Md (vibration cells of the T_Md = 1.5 mN m"
               " row)", "proportional", "R^2 of a straight-line fit", "-", lo=0.95,
               basis="simulation"),
    PaperClaim("map_hop_velocity_flat", "Sec. 5.3.2",
               "rotational-hopping velocity varies little (relative spread below the vibration"
               " modes')", "small", "CV of hopping velocities minus CV of vibration ones", "-",
               hi=0.0, hi_open=True),
    # the map's regions (issue 26); measured by bimodal.analysis.map_claims
    PaperClaim("map_regions_connected", "Sec. 5.3.2, Fig. 17(b)",
               "a clear boundary: the vibration region and the rotational-hopping region are"
               " each one connected set of cells (4-neighbour, majority map)", "clear boundary",
               "|connected sets of the vibration region - 1| + |those of the hopping region"
               " - 1|", "-", hi=0.0, basis="simulation"),
    PaperClaim("map_interior_agreement", "Sec. 5.3.2, Fig. 17(b)",
               "a clear boundary: away from it (cells whose 4 neighbours share their mode) at"
               " least 75 % of the phases agree on the mode", "clear boundary",
               "least mode probability over those cells", "-", lo=0.75, basis="simulation"),
    PaperClaim("map_hopping_above_vibration", "Sec. 5.3.2, Fig. 17(b)",
               "the rotational-hopping region lies above the vibration region in T_Md at every"
               " F_Md > 0", "above",
               "fraction of the forces F_Md > 0 with both regions and every hopping cell's"
               " T_Md above every vibration cell's", "-", lo=1.0, basis="simulation"),
    PaperClaim("exp_crawling_not_rising", "Sec. 5.3.1, Fig. 17(a)",
               "in the vibration region crawling gives way to micro-hopping as F_Md grows: the"
               " crawling fraction does not rise with F_Md along each T_Md (the 25 conditions)",
               "shifted to micro-hopping", "largest rise of the crawling fraction from one"
               " vibration cell to the next larger force's, each torque", "-", hi=0.0,
               basis="experiment"),
    PaperClaim("exp_crawling_at_0.37N", "Sec. 5.3.1, Fig. 17(a)",
               "crawling is the majority mode at F_Md = 0.37 N (vibration cells of the 25"
               " conditions)", "crawling", "fraction of those cells crawling by majority", "-",
               lo=1.0, basis="experiment"),
    PaperClaim("exp_micro_hopping_at_5.86_9.16N", "Sec. 5.3.1, Fig. 17(a)",
               "micro-hopping under F_Md = 5.86, 9.16 N (vibration cells of the 25 conditions)",
               "micro-hopping", "fraction of those cells micro-hopping by majority", "-",
               lo=1.0, basis="experiment"),
    PaperClaim("damping_eq25", "Eq. 25", "normal damping from R_ey = 0.296", "150.2 N s/m",
               "d_y by Eq. 25 with d_0y = 2 sqrt(M k_y)", "N s/m", lo=150.15, hi=150.25),
)
"""Every claim, by key."""
