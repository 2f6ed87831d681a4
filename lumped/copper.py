"""The copper shell (docs/model.md, docs/fem.md): data, its Mises hardening, and eq. (3).

Hardening used by both models: ``sigma_y(eps_p) = 10 K sqrt(eps0 + eps_p)`` (shear yield
``sigma_y / sqrt(3)``), ``K = 54.15 MPa``, ``eps0 = 0.01``, ``rho_c = 8960 kg/m^3``.
Elastic data for the FE only: ``E = 125 GPa``, ``nu = 0.34``.
"""

import numpy as np

from base.compiled import njit

rho_c = 8960.0  # kg/m^3
K = 54.15e6  # Pa
eps0 = 0.01
E = 125e9  # Pa (FE only)
nu = 0.34  # (FE only)


@njit(cache=True, error_model="numpy")
def sigma_y(eps_p):
    """Mises yield stress ``10 K sqrt(eps0 + eps_p)`` (Pa); scalars or arrays."""
    return 10.0 * K * (eps0 + eps_p) ** 0.5


@njit(cache=True, error_model="numpy")
def dsigma_y(eps_p):
    """Derivative of :func:`sigma_y` with respect to the equivalent plastic strain."""
    return 5.0 * K / (eps0 + eps_p) ** 0.5


@njit(cache=True, error_model="numpy")
def p_c_el(R, R_c, R0):
    """Eq. (3): the part of ``p_c`` compensated by the shell, inner surface at yield with the
    equivalent strain ``(2/sqrt 3) ln(R0/R)``:
    ``(1 - R^2/R_c^2) (10 K/sqrt 3) sqrt(eps0 + (2/sqrt 3) ln(R0/R))``."""
    return (1.0 - (R / R_c) ** 2) * sigma_y(2.0 / np.sqrt(3.0) * np.log(R0 / R)) / np.sqrt(3.0)
