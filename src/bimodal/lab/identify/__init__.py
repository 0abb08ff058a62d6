"""Identification of model parameters from measurements (Secs. 3.3 and 4.3.3).

One module a concept, every name importable from here (``bimodal.lab.identify``):

- :mod:`.restitution`: :func:`damping_from_restitution`, d_y from a restitution
  coefficient (Eq. 25), with :func:`contact_restitution` /
  :func:`damping_for_contact_restitution` for the restitution the model's contact law
  really gives (it lets go when the force would pull, which Eq. 25 does not assume);
  :func:`effective_normal_mass` and :data:`STRIKE_LEVER_ARM`;
  :func:`restitution_from_bounce`, the restitution coefficient of a measured free fall
  and bounce, from parabolas fitted to the flight arcs;
- :mod:`.friction`: :func:`static_friction`, :func:`kinetic_friction`, the slip-slope
  method, mu_s = tan(inclination at which sliding starts) and
  mu_k = (g sin(beta) - a) / (g cos(beta)) from the acceleration of a slide;
  :func:`slope_config` for a simulated slope;
- :mod:`.fit`: :func:`fit_parameter`, one named parameter fitted so that a simulated
  metric matches a measured one, with the residual and the sensitivity at the optimum
  (:func:`metric_value` names the metrics).

The geometry's identification from the paper's claims is :mod:`bimodal.lab.identify_geometry`.
"""

from bimodal.errors import IdentificationError

from .fit import Metric, ParameterFit, fit_parameter, metric_value
from .friction import (
    KineticFriction,
    StaticFriction,
    kinetic_friction,
    slope_config,
    static_friction,
)
from .restitution import (
    STRIKE_LEVER_ARM,
    Bounce,
    contact_restitution,
    damping_for_contact_restitution,
    damping_from_restitution,
    effective_normal_mass,
    restitution_from_bounce,
)

__all__ = [
    "STRIKE_LEVER_ARM",
    "Bounce",
    "IdentificationError",
    "KineticFriction",
    "Metric",
    "ParameterFit",
    "StaticFriction",
    "contact_restitution",
    "damping_for_contact_restitution",
    "damping_from_restitution",
    "effective_normal_mass",
    "fit_parameter",
    "kinetic_friction",
    "metric_value",
    "restitution_from_bounce",
    "slope_config",
    "static_friction",
]
