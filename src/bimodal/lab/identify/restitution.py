"""Normal contact damping and restitution (Sec. 3.3, Eq. 25).

- :func:`damping_from_restitution`: d_y from a restitution coefficient (Eq. 25),
  with :func:`contact_restitution` / :func:`damping_for_contact_restitution` for the
  restitution the model's contact law really gives (it lets go when the force
  would pull, which Eq. 25 does not assume);
- :func:`effective_normal_mass`: the mass an off-centre corner strike decelerates;
- :func:`restitution_from_bounce`: the restitution coefficient of a measured
  free fall and bounce, from parabolas fitted to the flight arcs.
"""

from __future__ import annotations

import itertools
import math
import numbers
from dataclasses import dataclass

import numpy as np

from bimodal.errors import IdentificationError
from bimodal.model.params import ConfigError
from bimodal.model.params import damping_from_restitution as _eq25

from ._series import paired, runs


def damping_from_restitution(restitution: float, mass: float, stiffness: float) -> float:
    """Normal ground damping d_y from a restitution coefficient, Eq. 25.

    Parameters
    ----------
    restitution : float
        Coefficient of restitution R_ey (-), 0 < R_ey <= 1.
    mass : float
        Robot mass M (kg).
    stiffness : float
        Normal ground stiffness k_y (N/m).

    Returns
    -------
    float
        d_y = |ln R| 2 sqrt(M k_y) / sqrt(pi^2 + ln^2 R) (N s/m).
    """
    _check_positive(mass=mass, stiffness=stiffness)
    if not 0.0 < restitution <= 1.0:
        raise ConfigError(f"restitution = {restitution!r} is out of range: must be > 0 and <= 1")
    return _eq25(restitution, mass, stiffness)


def _check_positive(**values: float) -> None:
    for name, v in values.items():
        if isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(v) \
                or v <= 0:
            raise ConfigError(f"{name} = {v!r} is out of range: must be > 0")


STRIKE_LEVER_ARM = 0.0535
"""Horizontal distance (m) from the CoM to the striking corner at first edge contact in the
hopping preset (0.132 N m, phase 0; 53.5 mm for the presets' robot, identification edition 2;
58.9 mm for edition 1, 52.8 mm for the geometry before it): the lever arm of the corner's
effective normal mass."""


def effective_normal_mass(mass: float, inertia: float, lever_arm: float) -> float:
    """Effective mass of a rigid body for a normal impulse at a point (kg).

    1 / m_eff = 1 / M + a^2 / I, with a the horizontal distance from the CoM to the
    contact point: a corner that strikes off-centre turns the body as it stops, so it
    decelerates less mass than M (2.39 kg for the hopping strike, a = 53.5 mm).
    """
    _check_positive(mass=mass, inertia=inertia)
    return 1.0 / (1.0 / mass + lever_arm * lever_arm / inertia)


def contact_restitution(mass: float, stiffness: float, damping: float,
                        contacts: int = 1, gravity: float = 0.0, speed: float = 1.0) -> float:
    """Restitution of the model's normal contact (Eq. 23 with F_gy >= 0) for a normal impact.

    A mass on ``contacts`` parallel spring-dashpots that lets go as soon as the
    contact force would become a pull. Eq. 25 assumes it lets go when the
    penetration returns to zero instead, so this is larger than the R_ey that
    Eq. 25 was fed (0.394 instead of 0.296 for the paper's values). Without
    gravity the result holds for any impact speed; with it, the weight acting
    during the contact lowers the rebound of slow impacts, as a trajectory
    measurement sees it (speeds taken where the body crosses the contact height).

    Parameters
    ----------
    mass : float
        Robot mass (kg).
    stiffness, damping : float
        k_y (N/m) and d_y (N s/m) of one contact.
    contacts : int
        Number of corners hitting at once.
    gravity : float
        Gravity acting during the impact (m/s^2).
    speed : float
        Impact speed (m/s); matters only with gravity.

    Returns
    -------
    float
        Rebound speed over impact speed (-).
    """
    from scipy.integrate import solve_ivp

    _check_positive(mass=mass, stiffness=stiffness, speed=speed)
    k = contacts * stiffness
    d = contacts * damping

    def rhs(_t, s):
        f = -k * s[0] - d * s[1]
        return [s[1], max(f, 0.0) / mass - gravity]

    def release(_t, s):
        return -k * s[0] - d * s[1]

    release.terminal = True
    release.direction = -1
    period = 2 * math.pi * math.sqrt(mass / k)
    sol = solve_ivp(rhs, [0.0, 50 * period], [0.0, -speed], events=release, rtol=1e-10,
                    atol=1e-13 * speed, max_step=period / 200)
    y_r, v_r = sol.y[0, -1], sol.y[1, -1]
    # after the release the body still flies up from y_r < 0 to the contact height
    v2 = v_r * v_r + 2.0 * gravity * y_r
    return float(math.sqrt(v2) / speed) if v2 > 0 and v_r > 0 else 0.0


def damping_for_contact_restitution(restitution: float, mass: float, stiffness: float,
                                    contacts: int = 1) -> float:
    """d_y that makes :func:`contact_restitution` equal ``restitution`` (N s/m).

    Parameters
    ----------
    restitution : float
        Measured coefficient of restitution (-), 0 < R < 1.
    mass : float
        Robot mass (kg).
    stiffness : float
        k_y of one contact (N/m).
    contacts : int
        Number of corners hitting at once in the measurement.

    Returns
    -------
    float
    """
    from scipy.optimize import brentq

    if not 0.0 < restitution < 1.0:
        raise ConfigError(f"restitution = {restitution!r} is out of range: must be > 0 and < 1")
    d0 = 2.0 * math.sqrt(mass * stiffness)

    def f(d):
        return contact_restitution(mass, stiffness, d, contacts) - restitution

    hi = d0
    while f(hi) > 0:
        # a contact that lets go on a pull keeps bouncing when overdamped: widen the bracket
        hi *= 4.0
        if hi > 1e6 * d0:
            raise IdentificationError(f"no damping gives a restitution as low as {restitution:g}")
    return float(brentq(f, 0.0, hi, xtol=1e-10 * d0))


# --- restitution from a bounce trajectory -----------------------------------------------

@dataclass(frozen=True)
class Bounce:
    """Restitution of each impact of a measured bounce (SI units)."""

    restitution: float
    """Of the first impact (the fastest, best resolved) (-)."""
    restitutions: list[float]
    """Of every impact with a fitted arc on either side (-)."""
    impact_times: list[float]
    """Time of each impact, the crossing of the contact height by the incoming arc (s)."""
    speeds_in: list[float]
    """Normal speed just before each impact (m/s)."""
    speeds_out: list[float]
    """Normal speed just after each impact (m/s)."""
    gravity: list[float]
    """Downward acceleration of each fitted arc (m/s^2), a check of the fit."""


def restitution_from_bounce(time: np.ndarray, height: np.ndarray, contact_height: float = 0.0,
                            min_samples: int = 6, fit_above: float = 0.0) -> Bounce:
    """Restitution coefficients of a measured free fall and bounce.

    The flight arcs are the runs of samples above ``contact_height``. A parabola
    fitted to each arc gives the arc's speed where it meets the contact height;
    each impact's restitution is the outgoing over the incoming speed. Fitting
    whole arcs averages the measurement noise out, which differencing the
    samples next to the impact would not.

    Parameters
    ----------
    time : array
        Sample times (s), increasing.
    height : array
        Height of the body's lowest point, or of its CoM, above the ground (m).
    contact_height : float
        Height at which the body touches the ground (m): 0 for the lowest
        point, the CoM's height at touch-down for the CoM (half the body's
        height for a level square).
    min_samples : int
        Arcs with fewer samples are not fitted.
    fit_above : float
        Only samples higher than ``contact_height + fit_above`` (m) enter the
        fits, to keep out the last approach (e.g. soft rods touching first).

    Returns
    -------
    Bounce
    """
    for name, v in (("contact_height", contact_height), ("fit_above", fit_above)):
        if isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(v) \
                or (name == "fit_above" and v < 0):
            raise IdentificationError(f"{name} = {v!r} is out of range: must be a finite"
                                      f" number{' >= 0' if name == 'fit_above' else ''} (m)")
    t, y = paired(time, height, 2 * min_samples, "a bounce needs time and height of the same"
                  f" length and at least {2 * min_samples} samples")
    if not (np.isfinite(t).all() and np.isfinite(y).all()):
        raise IdentificationError("the bounce trajectory has missing values")
    if (np.diff(t) <= 0).any():
        raise IdentificationError("the bounce trajectory's time is not increasing")
    segs = [(a, b) for a, b in runs(y > contact_height)]
    fits = []
    for a, b in segs:
        sel = np.arange(a, b)
        sel = sel[y[sel] > contact_height + fit_above]
        if sel.size < min_samples:
            fits.append(None)
            continue
        tc = 0.5 * (t[sel[0]] + t[sel[-1]])
        c2, c1, c0 = np.polyfit(t[sel] - tc, y[sel] - contact_height, 2)
        fits.append((a, b, tc, c2, c1, c0))
    r_all, t_imp, v_in, v_out = [], [], [], []
    for f_in, f_out in itertools.pairwise(fits):
        if f_in is None or f_out is None:
            continue
        t1, s1 = _crossing(f_in, t, last=True)
        _t2, s2 = _crossing(f_out, t, last=False)
        if s1 >= 0 or s2 <= 0:
            continue
        r_all.append(-s2 / s1)
        t_imp.append(t1)
        v_in.append(-s1)
        v_out.append(s2)
    g = [-2.0 * f[3] for f in fits if f is not None]
    if not r_all:
        raise IdentificationError(f"no impact between two fitted flight arcs: {len(segs)} arc(s)"
                                  f" above contact height {contact_height:g} m, of which"
                                  f" {sum(f is not None for f in fits)} have {min_samples}"
                                  " samples or more")
    return Bounce(restitution=r_all[0], restitutions=r_all, impact_times=t_imp, speeds_in=v_in,
                  speeds_out=v_out, gravity=g)


def _crossing(fit: tuple, t: np.ndarray, last: bool) -> tuple[float, float]:
    """Time where a fitted arc meets the contact height, and its vertical speed there."""
    a, b, tc, c2, c1, c0 = fit
    roots = np.roots([c2, c1, c0])
    roots = np.sort(roots[np.isreal(roots)].real) + tc
    if roots.size:
        # the crossing nearest the arc's end (incoming) or start (outgoing)
        edge = t[b - 1] if last else t[a]
        tr = float(roots[np.argmin(np.abs(roots - edge))])
    else:
        # the fit never reaches the ground: take the arc's edge sample
        tr = float(t[b - 1] if last else t[a])
    return tr, float(2.0 * c2 * (tr - tc) + c1)
