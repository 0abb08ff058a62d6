"""Identification of model parameters from measurements (Secs. 3.3 and 4.3.3).

- :func:`damping_from_restitution`: d_y from a restitution coefficient (Eq. 25),
  with :func:`contact_restitution` / :func:`damping_for_contact_restitution` for the
  restitution the model's contact law really gives (it lets go when the force
  would pull, which Eq. 25 does not assume);
- :func:`restitution_from_bounce`: the restitution coefficient of a measured
  free fall and bounce, from parabolas fitted to the flight arcs;
- :func:`static_friction`, :func:`kinetic_friction`: the slip-slope method,
  mu_s = tan(inclination at which sliding starts) and
  mu_k = (g sin(beta) - a) / (g cos(beta)) from the acceleration of a slide;
- :func:`fit_parameter`: one named parameter fitted so that a simulated metric
  matches a measured one, with the residual and the sensitivity at the optimum.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from bimodal.errors import IdentificationError
from bimodal.model.gravity import G0, parse_gravity
from bimodal.model.params import Config, ConfigError
from bimodal.model.params import damping_from_restitution as _eq25

# --- normal damping from restitution ---------------------------------------------------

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
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) \
                or v <= 0:
            raise ConfigError(f"{name} = {v!r} is out of range: must be > 0")


STRIKE_LEVER_ARM = 0.0589
"""Horizontal distance (m) from the CoM to the striking corner at first edge contact in the
hopping preset (0.132 N m, phase 0; 58.9 mm for the identified robot, 52.8 mm for the
previous geometry): the lever arm of the corner's effective normal mass."""


def effective_normal_mass(mass: float, inertia: float, lever_arm: float) -> float:
    """Effective mass of a rigid body for a normal impulse at a point (kg).

    1 / m_eff = 1 / M + a^2 / I, with a the horizontal distance from the CoM to the
    contact point: a corner that strikes off-centre turns the body as it stops, so it
    decelerates less mass than M (2.19 kg for the hopping strike, a = 58.9 mm).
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


def _segments(mask: np.ndarray) -> list[tuple[int, int]]:
    """[start, stop) index ranges of the runs of True."""
    d = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1), strict=True))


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
    t = np.asarray(time, dtype=float)
    y = np.asarray(height, dtype=float)
    if t.shape != y.shape or t.size < 2 * min_samples:
        raise IdentificationError(f"a bounce needs time and height of the same length and at"
                                  f" least {2 * min_samples} samples")
    if not (np.isfinite(t).all() and np.isfinite(y).all()):
        raise IdentificationError("the bounce trajectory has missing values")
    if (np.diff(t) <= 0).any():
        raise IdentificationError("the bounce trajectory's time is not increasing")
    segs = [(a, b) for a, b in _segments(y > contact_height)]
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


# --- friction: the slip-slope method ------------------------------------------------------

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


def _check_finite(name: str, values: np.ndarray) -> None:
    if not np.isfinite(values).all():
        i = int(np.flatnonzero(~np.isfinite(values))[0])
        raise IdentificationError(f"{name}[{i}] = {values.flat[i]!r} is not finite")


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
    a = np.asarray(angle, dtype=float)
    d = np.asarray(displacement, dtype=float)
    if a.shape != d.shape or a.size < 2:
        raise IdentificationError("static friction needs at least two inclinations with a"
                                  " displacement each")
    _check_finite("displacement", d)
    _check_finite("threshold", np.array([threshold]))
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
    t = np.asarray(time, dtype=float)
    x = np.asarray(position, dtype=float)
    if t.shape != x.shape or t.size < 5:
        raise IdentificationError("a slide needs at least 5 samples of time and position")
    _check_finite("time", t)
    _check_finite("position", x)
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
    segs = [(a, b) for a, b in _segments(moving) if b - a >= 5]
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


# --- fitting a model parameter to a measured metric ---------------------------------------

Metric = str | Callable[[Any], float]


def metric_value(result: Any, metric: Metric) -> float:
    """A scalar metric of a run or a measurement.

    Parameters
    ----------
    result : SimulationResult
    metric : str or callable
        A callable ``f(result) -> float``, or a name: a field of
        :class:`bimodal.analysis.metrics.Metrics` (``velocity_x``, ``max_tip_height``),
        an element of a list field (``contact_fraction.0``, ``stick_slip_hz.1``),
        a key of the hop metrics (``hop.velocity``, ``hop.angle_deg``), or
        ``peak_speed`` (largest CoM speed, m/s), ``rise`` (highest CoM above its
        start, m), ``distance`` (final minus initial CoM x, m).

    Returns
    -------
    float
    """
    if callable(metric):
        return float(metric(result))
    name, _, sub = metric.partition(".")
    if name == "peak_speed":
        return float(np.nanmax(np.hypot(result["vx"].values, result["vy"].values)))
    if name == "rise":
        y = result["y"].values
        return float(np.nanmax(y) - y[0])
    if name == "distance":
        x = result["x"].values
        return float(x[-1] - x[0])
    from bimodal.analysis.metrics import analyse as analyse_measurement

    m = analyse_measurement(result)
    if name == "hop":
        if not m.hop or sub not in m.hop or m.hop[sub] is None:
            raise IdentificationError(f"metric {metric!r}: the run has no hop value {sub!r}"
                                      f" (hop metrics: {', '.join(m.hop or {}) or 'none'})")
        return float(m.hop[sub])
    if not hasattr(m, name) or name in ("mode", "window", "extra", "hop"):
        raise IdentificationError(f"metric {metric!r} is not known: use velocity_x,"
                                  " max_tip_height, contact_fraction.I, stick_slip_hz.I,"
                                  " hop.KEY, peak_speed, rise or distance")
    value = getattr(m, name)
    if isinstance(value, list):
        try:
            return float(value[int(sub)])
        except (ValueError, IndexError):
            raise IdentificationError(f"metric {metric!r}: give an index 0-{len(value) - 1},"
                                      f" e.g. {name}.0") from None
    return float(value)


@dataclass(frozen=True)
class ParameterFit:
    """Result of :func:`fit_parameter` (units those of the parameter and the metric)."""

    key: str
    value: float
    """Fitted parameter value."""
    metric: str
    target: float
    """Measured metric value."""
    simulated: float
    """Simulated metric at the fitted value."""
    residual: float
    """simulated - target."""
    sensitivity: float
    """d metric / d parameter at the fitted value (central difference)."""
    bounds: tuple[float, float]
    evaluations: int
    scan: list[tuple[float, float]] = field(default_factory=list)
    """(parameter, metric) pairs of the coarse scan."""


def fit_parameter(config: Config, key: str, target: float, metric: Metric = "velocity_x",
                  bounds: tuple[float, float] = (0.0, 1.0), scan_points: int = 9,
                  xatol: float | None = None, step: float | None = None,
                  run: Callable[[Config], Any] | None = None) -> ParameterFit:
    """Fit one parameter so that a simulated metric matches a measured value.

    A coarse scan of ``scan_points`` values over ``bounds`` picks the best
    neighbourhood (simulated metrics are often not monotonic, e.g. through
    stick-slip); bounded Brent minimisation of (metric - target)^2 then refines
    it. The sensitivity is a central difference at the optimum.

    Parameters
    ----------
    config : Config
        The model to fit, e.g. a preset with the measured conditions.
    key : str
        Dotted parameter name, e.g. ``"ground.d_x"``.
    target : float
        The measured metric (its unit).
    metric : str or callable
        See :func:`metric_value`.
    bounds : (float, float)
        Search interval of the parameter (its unit).
    scan_points : int
        Values of the coarse scan (>= 3).
    xatol : float, optional
        Absolute tolerance on the parameter; default 1e-4 of the interval.
    step : float, optional
        Step of the sensitivity's central difference; default 5 % of the interval
        (simulated metrics wiggle on small scales, e.g. with the output step).
    run : callable, optional
        Runs a config and returns a result (default :func:`bimodal.simulation.engine.simulate`).

    Returns
    -------
    ParameterFit
    """
    from scipy.optimize import minimize_scalar

    if run is None:
        from bimodal.simulation.engine import simulate as run
    lo, hi = (float(b) for b in bounds)
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise ConfigError(f"bounds = {bounds!r}: need two finite numbers, low < high")
    if not math.isfinite(target):
        raise ConfigError(f"target = {target!r} must be a finite number")
    config.replace(**{key: lo})  # fail early on an unknown key or an out-of-range bound
    config.replace(**{key: hi})
    cache: dict[float, float] = {}

    def value(p: float) -> float:
        if p not in cache:
            cache[p] = metric_value(run(config.replace(**{key: float(p)})), metric)
        return cache[p]

    def cost(p: float) -> float:
        return (value(p) - target) ** 2

    grid = np.linspace(lo, hi, max(3, scan_points))
    costs = [cost(p) for p in grid]
    scan = [(float(p), value(p)) for p in grid]
    i = int(np.argmin(costs))
    a, b = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
    tol = xatol if xatol is not None else 1e-4 * (hi - lo)
    res = minimize_scalar(cost, bounds=(a, b), method="bounded", options={"xatol": tol})
    best = float(res.x) if res.fun <= costs[i] else float(grid[i])
    h = step if step is not None else 0.05 * (hi - lo)
    p1, p2 = max(lo, best - h), min(hi, best + h)
    sens = (value(p2) - value(p1)) / (p2 - p1)
    sim = value(best)
    return ParameterFit(key=key, value=best, metric=metric if isinstance(metric, str)
                        else getattr(metric, "__name__", "custom"), target=float(target),
                        simulated=sim, residual=sim - float(target), sensitivity=float(sens),
                        bounds=(lo, hi), evaluations=len(cache), scan=scan)
