"""The equation of motion of the interface, eq. (1) of model.md, and its no-rod form (12).

The shell enters (1) through two terms only, passed in as ``S1`` and ``S2``:
``S1 = 2 ln(R_c/R)`` (the shell's inertia) and ``S2 = 2 ln(R_c/R) - 1 + R^2/R_c^2`` (its
convective term); both are 0 without a shell. The thin-shell form (lumped.limits) passes its own.
"""
import numpy as np
from numba import njit

from .porosity import Psi, phi


@njit(cache=True, error_model="numpy")
def powder_terms(R, r_m, theta):
    """``(1 - r_m^2 D/(R^2 - r_m^2), B, C)`` of eq. (1) for a rod of radius ``r_m > 0``.

    ``D`` is written with ``log1p`` (its argument's excess over 1 is ``(6Psi+phi)(R^2-r_m^2)``
    over ``(6Psi+4phi) r_m^2``) so that thin layers keep their digits."""
    f = phi(theta)
    P6 = 6.0 * Psi(theta)
    a = P6 + f
    m2 = r_m * r_m
    h2 = R * R - m2
    C = (a + 3.0 * f * m2 / (R * R)) / a
    D = (P6 + 4.0 * f) / a * np.log1p(a * h2 / ((P6 + 4.0 * f) * m2))
    B = a / (3.0 * f) * (C * D - 2.0 * np.log(R / r_m)) - 1.0 + m2 / (R * R)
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
