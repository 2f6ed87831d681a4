"""The dimensionless groups that decide where the lumped model holds (docs/lumped.md, "Validity"):
the validity atlas collapses on them, the criterion is written in them, and
:mod:`lumped.validity` interpolates the atlas in them.

All from the scene's inputs (SI), for a ``sin^2`` pulse train of period ``T``, amplitude ``p_m``
and decrement ``decrement`` (1: the paper's endless train; docs/model.md, "Pulses as presses make
them"):

- ``period_wave = T / (h0 sqrt(rho0 / p_m))``: the period over the compaction wave's transit time
  of the layer (``h0 = R0 - r_m``, ``rho0`` the loose density; the front speed at a pressure
  ``p_m`` scales as ``sqrt(p_m / rho0)``): short periods compact as a front, not uniformly;
- ``period_elastic = T / (h0 / c_p)``: the period over the elastic (longitudinal) transit time of the
  layer, ``c_p`` from the FE's moduli of the loose powder (:func:`longitudinal_speed`, docs/fem.md);
- ``shell_transit = (R_c0 - R0) / c_cu / T``: the copper shell's elastic transit time over the period
  (0 without a shell): a thick shell carries the load in as a wave, not as the lumped model's
  incompressible body;
- ``mass_ratio = rho_c (R_c0^2 - R0^2) / (rho0 (R0^2 - r_m^2))``: shell over powder mass;
- ``amplitude = p_m / p_m0*``: the amplitude over the powder's lowest threshold amplitude
  (the minimum of ``p_m0(T)``, Fig. 1 of docs/model.md; given, the atlas records it);
- ``thickness = h0 / R0``: the layer's relative thickness;
- ``period_damping = -ln(decrement)``: the period over the damped train's decay time (``decrement =
  exp(-2 beta T)``: ``2 beta T``; 0 for the endless train): how much weaker each later hump is.
"""
import math

from . import copper
from .porosity import phi

GROUPS = ("period_wave", "period_elastic", "shell_transit", "mass_ratio", "amplitude", "thickness",
          "period_damping")
#: The groups that vanish (without a shell; for the endless train): their coordinate is
#: ``log10(1 + x)`` (:func:`features`).
VANISHING = ("shell_transit", "mass_ratio", "period_damping")


def longitudinal_speed(E, nu, rho):
    """The longitudinal elastic wave speed ``sqrt((K + 4 G / 3) / rho)`` (m/s), the FE's
    (:func:`fem.elements.wave_speed`) for an isotropic body of Young modulus ``E`` and Poisson ratio
    ``nu``."""
    return math.sqrt(E * (1.0 - nu) / ((1.0 + nu) * (1.0 - 2.0 * nu)) / rho)


def groups(r_m, R0, R_c0, powder, p_m, T, p_m0_star, decrement=1.0):
    """The groups of :data:`GROUPS` (a dict) of the radii ``r_m``, ``R0``, ``R_c0`` and the powder
    (:class:`lumped.powders.Powder`) driven at ``p_m``, ``T``, ``decrement``; ``p_m0_star``: the
    powder's lowest threshold amplitude (Pa). A powder without elastic data (``E_s``, ``nu_s``) has
    no ``period_elastic`` (nan)."""
    h0 = R0 - r_m
    rho0 = powder.rho0
    if powder.E_s is not None and powder.nu_s is not None:
        c_p = longitudinal_speed(powder.E_s * float(phi(powder.theta0)), powder.nu_s, rho0)
        period_elastic = T * c_p / h0
    else:
        period_elastic = math.nan
    c_cu = longitudinal_speed(copper.E, copper.nu, copper.rho_c)
    return {"period_wave": T / (h0 * math.sqrt(rho0 / p_m)),
            "period_elastic": period_elastic,
            "shell_transit": (R_c0 - R0) / c_cu / T,
            "mass_ratio": copper.rho_c * (R_c0 ** 2 - R0 ** 2) / (rho0 * (R0 ** 2 - r_m ** 2)),
            "amplitude": p_m / p_m0_star,
            "thickness": h0 / R0,
            "period_damping": -math.log(decrement)}


def features(g):
    """The coordinates the criterion and the interpolation use, one per group: ``log10`` of the
    group, ``log10(1 + x)`` for those that vanish (:data:`VANISHING`)."""
    return {k: math.log10(1.0 + v) if k in VANISHING else math.log10(v) for k, v in g.items()}


def design(*coords):
    """The criterion's terms in the coordinates of two or three groups (arrays): the linear terms,
    then their squares and products (``a, b, a a, a b, b b`` for two); the boundary of a cause's
    1 % region is ``w . terms + c = 0`` on standardized terms (:func:`score`), a conic (quadric)."""
    import numpy as np

    x = [np.asarray(c, dtype=float) for c in coords]
    quad = [x[i] * x[j] for i in range(len(x)) for j in range(i, len(x))]
    return np.column_stack(x + quad)


def score(boundary, *coords):
    """The criterion's score of points with these coordinates (one array per group, in the order
    of ``boundary["groups"]``) under a cause's fitted ``boundary`` (``mean``, ``scale``,
    ``weights``, ``intercept``): > 0 where the cause exceeds the threshold."""
    import numpy as np

    D = (design(*coords) - np.asarray(boundary["mean"])) / np.asarray(boundary["scale"])
    return D @ np.asarray(boundary["weights"]) + boundary["intercept"]
