"""Friction by the slip-slope method (Sec. 4.3.3): mu_s = tan(inclination at which sliding
starts), mu_k = (g sin(beta) - a) / (g cos(beta)) from the acceleration of a slide, and the
config of a simulated slope."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from bimodal.errors import IdentificationError
from bimodal.model.gravity import G0, parse_gravity
from bimodal.model.params import Config

from ._series import check_finite, paired, runs


@dataclass(frozen=True)
class StaticFriction:
    """Static friction from the inclination at which sliding starts."""

    mu: float
    """tan of the midpoint between the last still and the first sliding inclination (-)."""
    mu_lo: float
    """tan of the last inclination that did not slide (-)."""
    mu_hi: float
    """tan of the first inclination that slid (-)."""
    onset_angle: float
    """The first inclination that slid (rad)."""


def _check_inclination(a: np.ndarray, lo_deg: float, what: str, lo_open: bool = False) -> None:
    """Every inclination finite and in [lo_deg, 90) deg (lo_deg excluded with lo_open)."""
    for v in map(float, a.flat):
        deg = math.degrees(v) if math.isfinite(v) else v
        if not (math.isfinite(v) and (deg > lo_deg if lo_open else deg >= lo_deg)
                and deg < 90.0):
            sign = ">" if lo_open else ">="
            raise IdentificationError(f"{what} = {deg!r} deg is out of range: must be"
                                      f" {sign} {lo_deg:g} and < 90 deg")


def static_friction(angle: np.ndarray, displacement: np.ndarray,
                    threshold: float = 1e-4) -> StaticFriction:
    """Static friction coefficient by the slip-slope method, mu_s = tan(beta_slip).

    Parameters
    ----------
    angle : array
        Inclination of the ground (rad), increasing: the samples of a slowly
        tilted ground, or one value per trial.
    displacement : array
        Position along the slope relative to the start (m), at the same samples
        (or each trial's displacement).
    threshold : float
        A displacement larger than this (m) counts as sliding.

    Returns
    -------
    StaticFriction
    """
    a, d = paired(angle, displacement, 2, "static friction needs at least two inclinations"
                  " with a displacement each")
    check_finite("displacement", d)
    check_finite("threshold", np.array([threshold]))
    if threshold <= 0:
        raise IdentificationError(f"threshold = {threshold!r} is out of range: must be > 0 (m)")
    # tan() of 90 deg or more is no friction coefficient (it turns negative past 90 deg)
    _check_inclination(a, lo_deg=0.0, what="an inclination of the onset test")
    if (np.diff(a) < 0).any():
        raise IdentificationError("the inclinations must be in increasing order")
    moved = np.flatnonzero(np.abs(d - d[0]) > threshold)
    if moved.size == 0:
        raise IdentificationError(f"it never slid: mu_s > tan({math.degrees(a[-1]):.4g} deg) ="
                                  f" {math.tan(a[-1]):.4g}")
    i = int(moved[0])
    if i == 0 or np.abs(d[0]) > threshold:
        raise IdentificationError(f"it slid already at the smallest inclination"
                                  f" {math.degrees(a[0]):.4g} deg: start lower")
    lo, hi = a[i - 1], a[i]
    return StaticFriction(mu=math.tan(0.5 * (lo + hi)), mu_lo=math.tan(lo), mu_hi=math.tan(hi),
                          onset_angle=float(hi))


@dataclass(frozen=True)
class KineticFriction:
    """Kinetic friction from the acceleration of a slide."""

    mu: float
    """Kinetic friction coefficient (-)."""
    acceleration: float
    """Fitted acceleration along the slope, + downhill (m/s^2)."""
    start: float
    """Start of the fitted sliding segment (s)."""
    end: float
    """End of the fitted sliding segment (s)."""
    rms: float
    """RMS residual of the parabola fit (m)."""


def kinetic_friction(time: np.ndarray, position: np.ndarray, angle: float,
                     gravity: str | float, min_speed: float = 1e-4,
                     skip: float = 0.0) -> KineticFriction:
    """Kinetic friction coefficient from the acceleration of a slide.

    Along a slope inclined by ``angle``, with x downhill and friction against
    the motion: a = g sin(beta) - mu_k g cos(beta) sign(v), so
    mu_k = (g sin(beta) - a) / (g cos(beta) sign(v)). On level ground
    (beta = 0) this is the deceleration over g. On the rig, beta is the ground's
    angle in the plate's plane and g the planar gravity.

    Parameters
    ----------
    time : array
        Sample times (s).
    position : array
        Position along the slope, + downhill (m).
    angle : float
        Inclination of the ground (rad), + when x increases downhill.
    gravity : str or float
        Gravity in G, or a small body's name.
    min_speed : float
        Samples slower than this (m/s) are not part of the slide.
    skip : float
        Time (s) left out at the start of the slide (e.g. the onset transient).

    Returns
    -------
    KineticFriction
    """
    t, x = paired(time, position, 5, "a slide needs at least 5 samples of time and position")
    check_finite("time", t)
    check_finite("position", x)
    # cos(beta) -> 0 at 90 deg: mu_k = .../cos would be 1e16, and no slope is steeper
    _check_inclination(np.array([angle]), lo_deg=-90.0, what="the slide's inclination",
                       lo_open=True)
    for name, value in (("min_speed", min_speed), ("skip", skip)):
        if not math.isfinite(value) or value < 0:
            raise IdentificationError(f"{name} = {value!r} is out of range: must be finite and"
                                      " >= 0")
    if (np.diff(t) <= 0).any():
        raise IdentificationError("the slide's time is not increasing")
    g = parse_gravity(gravity) * G0
    if g <= 0:
        raise IdentificationError("kinetic friction needs a gravity > 0")
    v = np.gradient(x, t)
    moving = np.abs(v) > min_speed
    segs = [(a, b) for a, b in runs(moving) if b - a >= 5]
    if not segs:
        raise IdentificationError(f"no slide faster than {min_speed:g} m/s for 5 samples")
    a, b = max(segs, key=lambda s: t[s[1] - 1] - t[s[0]])
    sel = np.arange(a, b)
    sel = sel[t[sel] >= t[a] + skip]
    if sel.size < 5:
        raise IdentificationError("the slide is too short once the skipped start is removed")
    tc = t[sel].mean()
    coef = np.polyfit(t[sel] - tc, x[sel], 2)
    acc = 2.0 * coef[0]
    rms = float(np.sqrt(np.mean((np.polyval(coef, t[sel] - tc) - x[sel]) ** 2)))
    direction = np.sign(np.median(v[sel]))
    mu = (g * math.sin(angle) - acc) / (g * math.cos(angle) * direction)
    if not mu >= 0:
        # friction only opposes motion: a slide that gains speed faster than gravity alone
        # gives it is pushed, on a steeper slope, or under another gravity than given
        raise IdentificationError(
            f"the slide's acceleration {acc:.4g} m/s^2 gives mu_k = {mu:.4g} < 0: it speeds"
            f" up faster than gravity ({gravity} G) down a slope of"
            f" {math.degrees(angle):.4g} deg allows; check the angle, the gravity and the"
            " sign of x (downhill +)")
    return KineticFriction(mu=float(mu), acceleration=float(acc), start=float(t[sel[0]]),
                           end=float(t[sel[-1]]), rms=rms)


def slope_config(config: Config, angle: float, gravity: str | float | None = None) -> Config:
    """``config`` on ground inclined by ``angle`` (rad), for a simulated slip-slope test.

    The simulator's ground is level, so the slope is made by turning gravity:
    g cos(beta) along -Y and g sin(beta) along +X (downhill is +X).

    Parameters
    ----------
    config : Config
    angle : float
        Inclination (rad).
    gravity : str or float, optional
        Gravity in G (default ``config.environment.gravity``).

    Returns
    -------
    Config
    """
    g = config.environment.gravity if gravity is None else parse_gravity(gravity)
    return config.replace(**{"environment.gravity": g * math.cos(angle),
                             "environment.gravity_x": g * math.sin(angle)})
