"""The equation of motion of the interface, eq. (1) of docs/model.md, and its no-rod form (12).

The shell enters (1) through two terms only, passed in as ``S1`` and ``S2``:
``S1 = 2 ln(R_c/R)`` (the shell's inertia) and ``S2 = 2 ln(R_c/R) - 1 + R^2/R_c^2`` (its
convective term); both are 0 without a shell. The thin-shell form (lumped.limits) passes its own.
"""
import numpy as np

from base.compiled import njit

from .porosity import Psi, phi


@njit(cache=True, error_model="numpy")
def powder_terms(R, r_m, theta):
    """``(1 - r_m^2 D/(R^2 - r_m^2), B, C)`` of eq. (1) for a rod of radius ``r_m > 0``.

    With ``a = 6Psi + phi``, ``b = 6Psi + 4phi``, ``L = ln(R/r_m)``: ``D`` is written with ``log1p``
    (its argument's excess over 1 is ``a (R^2 - r_m^2) / (b r_m^2)``) so that thin layers keep
    their digits. ``B = (a/3phi)(C D - 2L) - 1 + r_m^2/R^2`` is evaluated in the identical form
    ``2L (C + r_m^2/R^2) + (C b/3phi) ln(1 - 3phi (R^2 - r_m^2)/(b R^2)) - 1 + r_m^2/R^2``
    (from ``D = (b/a)(2L + ln(1 - 3phi (R^2 - r_m^2)/(b R^2)))``), which avoids the cancellation
    in ``C D - 2L`` as ``theta -> 0`` (``a/3phi ~ 4/(3 theta)``)."""
    f = phi(theta)
    P6 = 6.0 * Psi(theta)
    a = P6 + f
    b = P6 + 4.0 * f
    m2 = r_m * r_m
    R2 = R * R
    h2 = R2 - m2
    C = 1.0 + 3.0 * f * m2 / (a * R2)
    D = b / a * np.log1p(a * h2 / (b * m2))
    B = (2.0 * np.log(R / r_m) * (C + m2 / R2) + C * b / (3.0 * f) * np.log1p(-3.0 * f * h2 / (b * R2))
         - 1.0 + m2 / R2)
    return 1.0 - m2 * D / h2, B, C


@njit(cache=True, error_model="numpy")
def acceleration_no_rod(R, v, rho, rho_c, dp, S1, S2):
    """Eq. (12), ``r_m = 0``: ``a0 R [rho/2 + rho_c ln(R_c/R)] = -dp - (rho_c/2) v^2 S2``."""
    return (-dp - 0.5 * rho_c * v * v * S2) / (R * (0.5 * rho + 0.5 * rho_c * S1))


@njit(cache=True, error_model="numpy")
def acceleration(R, v, theta, rho, rho_c, r_m, dp, S1, S2):
    """``a0 = d^2R/dt^2`` from eq. (1) with ``dp = p_c - p_c,el - p_el`` (uniform compaction).

    ``rho`` is the current powder density ``rho_max (1 - theta)``. For ``r_m = 0`` the rod terms
    are left out and (12) is used (never ``0 * inf``). Scenes refuse rods thinner than
    ``1e-6 R0`` (whose terms, of order ``(r_m/R)^2 ln(R/r_m)``, are below round-off but underflow).
    """
    if r_m == 0.0:
        return acceleration_no_rod(R, v, rho, rho_c, dp, S1, S2)
    A_p, B, C = powder_terms(R, r_m, theta)
    A = A_p + rho_c / rho * S1 / C
    h2 = R * R - r_m * r_m
    rhs = (-2.0 / rho * dp / C - v * v * r_m * r_m * R * R * B / (h2 * h2)
           - v * v / C * rho_c / rho * S2)
    return rhs / (R * A)
