"""Limit forms of eq. (1) that the code offers beside it (docs/model.md, "Limits"), for checks and
quick estimates. Tests show that (1) approaches each in its limit.

- (12) no rod, ``r_m -> 0``: :func:`lumped.motion.acceleration_no_rod` (used by (1) itself).
- Thin layer, ``r_m -> R0``: :func:`thin_layer_acceleration` (13); the uniaxial ``Gamma0`` and
  ``p_el / tau0`` are :func:`lumped.hardening.uniaxial_Gamma0` and
  :func:`lumped.hardening.uniaxial_pressure_factor`.
- Thin shell, ``Delta0 << R0``: :func:`thin_shell_terms` (first-order form of (3) and of the
  shell's inertia), to be passed to :func:`lumped.motion.acceleration`.
- Thick shell, ``R_c -> inf``: :func:`thick_shell_acceleration` (14).
"""
import math

from . import copper
from .hardening import uniaxial_Gamma0, uniaxial_pressure_factor  # noqa: F401  (re-exported)
from .motion import acceleration_no_rod  # noqa: F401  (re-exported: eq. (12))


def thin_layer_acceleration(R0, R_c, dp, rho_c=copper.rho_c):
    """Eq. (13): ``rho_c R0 ln(R_c/R0) h0 x'' = -dp``; returns ``R'' = h0 x''`` (the powder's
    inertia has dropped out)."""
    return -dp / (rho_c * R0 * math.log(R_c / R0))


def thin_shell_terms(R, R0, Delta0):
    """Thin shell (docs/model.md): ``Delta = Delta0 R0 / R``, ``p_c,el = sqrt(2) tau0,c Delta / R`` with
    ``tau0,c = sqrt(2/3) sigma_y`` at the inner strain of (3). Returns ``(p_c_el, S1, S2)`` for
    :func:`lumped.motion.acceleration`: the shell's inertia ``rho_c Delta a0`` is ``S1 = 2 Delta / R``,
    and its convective term is of second order (``S2 = 0``)."""
    Delta = Delta0 * R0 / R
    tau0_c = math.sqrt(2.0 / 3.0) * copper.sigma_y(2.0 / math.sqrt(3.0) * math.log(R0 / R))
    return math.sqrt(2.0) * tau0_c * Delta / R, 2.0 * Delta / R, 0.0


def thick_shell_acceleration(R, v, R_c, dp, rho_c=copper.rho_c):
    """Eq. (14): ``rho_c (R a0 + v0^2) ln(R_c/R) = -dp``; returns ``a0``."""
    return (-dp / (rho_c * math.log(R_c / R)) - v * v) / R
