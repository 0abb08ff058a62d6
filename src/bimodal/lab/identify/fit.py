"""One model parameter fitted so that a simulated metric matches a measured one, with the
residual and the sensitivity at the optimum."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from bimodal.errors import IdentificationError
from bimodal.model.params import Config, ConfigError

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
