"""Uniform compaction: kinematics (6), the powder's resistance (4) and its hardening path (5).

Under uniform compaction of the powder and an incompressible shell everything is a function of
the interface radius ``R`` for a given scene: ``theta(R)``, ``R_c(R)``, ``Gamma0(theta)``, ``p_el``.
"""

import numpy as np
from scipy.interpolate import CubicHermiteSpline

from base.compiled import njit

from .porosity import Psi, phi


@njit(cache=True, error_model="numpy")
def theta_of_R(R, r_m, R0, theta0):
    """Porosity at interface radius ``R``, eq. (6): ``1 - (R0^2 - r_m^2)(1 - theta0)/(R^2 - r_m^2)``."""
    return 1.0 - (R0 * R0 - r_m * r_m) * (1.0 - theta0) / (R * R - r_m * r_m)


@njit(cache=True, error_model="numpy")
def R_of_theta(theta, r_m, R0, theta0):
    """Interface radius at porosity ``theta``, eq. (6)."""
    return (r_m * r_m + (R0 * R0 - r_m * r_m) * (1.0 - theta0) / (1.0 - theta)) ** 0.5


@njit(cache=True, error_model="numpy")
def R_c_of_R(R, R0, R_c0):
    """Outer shell radius of the incompressible shell, eq. (6): ``sqrt(R_c0^2 + R^2 - R0^2)``."""
    return (R_c0 * R_c0 + R * R - R0 * R0) ** 0.5


def powder_point_radius(r0, R, r_m, R0):
    """Current radius of the powder point that started at ``r0`` under uniform compaction (6):
    ``(r^2 - r_m^2)/(r0^2 - r_m^2) = (R^2 - r_m^2)/(R0^2 - r_m^2)``."""
    return np.sqrt(r_m * r_m + (r0 * r0 - r_m * r_m) * (R * R - r_m * r_m) / (R0 * R0 - r_m * r_m))


def uniform_velocity(r, R, v0, r_m):
    """Velocity field of uniform compaction (docs/model.md): ``v(r) = R v0 (r - r_m^2/r)/(R^2 - r_m^2)``
    in the powder, ``R v0 / r`` in the incompressible shell (``r > R``)."""
    r = np.asarray(r, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        powder = R * v0 * (r - r_m * r_m / np.where(r > 0, r, 1.0)) / (R * R - r_m * r_m)
        return np.where(r <= R * (1 + 1e-12), powder, R * v0 / r)


@njit(cache=True, error_model="numpy")
def p_el(theta, R, r_m, tau0):
    """Pressure compensated by the uniformly compacting powder at ``R``, eq. (4)."""
    a = 2.0 * Psi(theta) + phi(theta) / 3.0
    f = phi(theta)
    R2, m2 = R * R, r_m * r_m  # the fourth powers as numba computes R ** 4, (R R)(R R), in numpy too
    return (np.sqrt(0.5 * (1.0 - theta)) * (a * R * R + f * r_m * r_m)
            / np.sqrt(a * (R2 * R2) + f * (m2 * m2)) * tau0)


@njit(cache=True, error_model="numpy")
def dGamma0_dtheta(theta, R, r_m):
    """Integrand of eq. (5): ``-sqrt(Psi + (phi/6)(1 + 3 r_m^4/R^4)) / (1 - theta)^(3/2)``
    (Gamma0 grows as theta falls)."""
    q2 = (r_m / R) * (r_m / R)  # (r_m/R)^4 as numba computes it, in numpy too
    return -np.sqrt(Psi(theta) + phi(theta) / 6.0 * (1.0 + 3.0 * (q2 * q2))) / (1.0 - theta) ** 1.5


#: nodes added, geometrically graded, inside the last uniform interval of the path (towards theta0)
N_CLUSTER = 30


class UniformPath:
    """``Gamma0(theta)`` (eq. 5) and ``tau0(Gamma0(theta))`` along the uniform path of one scene.

    Computed once: in ``s = sqrt(theta)`` the integrand of (5) is smooth (it grows like
    ``theta^(-1/2)`` in ``theta``), so a 10-point Gauss-Legendre rule per interval on a grid in
    ``s`` (graded geometrically towards ``theta0``, where ``tau0`` has an infinite slope for
    ``n < 1``) gives ``Gamma0`` to round-off; both are stored as cubic Hermite splines with exact
    end derivatives. ``coefficients`` exposes them to compiled code (:func:`ppoly_eval`).
    """

    def __init__(self, r_m, R0, theta0, hardening, n=1200):
        self.r_m, self.R0, self.theta0, self.hardening = r_m, R0, theta0, hardening
        s0 = np.sqrt(theta0)
        h = s0 / n
        self.s_uniform = np.linspace(0.0, s0, n + 1)
        s = np.unique(np.r_[self.s_uniform, s0 - h * np.geomspace(1e-10, 0.5, N_CLUSTER)])
        xg, wg = np.polynomial.legendre.leggauss(10)
        a, b = s[:-1], s[1:]
        sq = 0.5 * (b - a)[:, None] * (xg[None, :] + 1.0) + a[:, None]
        parts = (0.5 * (b - a)[:, None] * wg[None, :] * self._dG_ds(sq)).sum(axis=1)
        G = np.r_[-np.cumsum(parts[::-1])[::-1], 0.0]  # Gamma0(s_i) = -int_{s_i}^{s0} dGamma0/ds
        dG = self._dG_ds(np.maximum(s, 1e-12))
        self.s = s
        self.Gamma0_spline = CubicHermiteSpline(s, G, dG)
        tau = hardening.tau0(G)
        dtau = hardening.dtau0(G) * dG
        # infinite slope at theta0 (Gamma0 = 0, n < 1): use the secant of the last tiny interval
        bad = ~np.isfinite(dtau)
        dtau[bad] = ((tau[-1] - tau[-2]) / (s[-1] - s[-2]))
        self.tau0_spline = CubicHermiteSpline(s, tau, dtau)

    def _dG_ds(self, s):
        th = s * s
        R = R_of_theta(th, self.r_m, self.R0, self.theta0)
        return 2.0 * s * dGamma0_dtheta(th, R, self.r_m)

    def Gamma0(self, theta):
        """Gamma0 reached at porosity ``theta`` (0 at ``theta0``), eq. (5)."""
        return self.Gamma0_spline(np.sqrt(np.clip(theta, 0.0, self.theta0)))

    def tau0(self, theta):
        """``tau0(Gamma0(theta))`` along the path."""
        return self.tau0_spline(np.sqrt(np.clip(theta, 0.0, self.theta0)))

    @property
    def coefficients(self):
        """``(x, c)`` of the tau0 spline in ``s`` for :func:`ppoly_eval` (``c`` contiguous, (4, n))."""
        return np.ascontiguousarray(self.tau0_spline.x), np.ascontiguousarray(self.tau0_spline.c)


@njit(cache=True, error_model="numpy")
def ppoly_interval(x, s):
    """``(i, s - x[i])``: the interval of breakpoints ``x`` holding ``s`` (end intervals extended)."""
    i = np.searchsorted(x, s) - 1
    if i < 0:
        i = 0
    elif i > x.size - 2:
        i = x.size - 2
    return i, s - x[i]


@njit(cache=True, error_model="numpy")
def cubic(k, d):
    """``((k0 d + k1) d + k2) d + k3``: one interval's cubic in scipy's PPoly order."""
    return ((k[0] * d + k[1]) * d + k[2]) * d + k[3]


@njit(cache=True, error_model="numpy")
def ppoly_value(c, i, d):
    """Value of a cubic piecewise polynomial (scipy's PPoly layout ``c[4, n]``) at offset ``d`` in
    interval ``i``."""
    return cubic(c[:, i], d)


@njit(cache=True, error_model="numpy")
def ppoly_eval(x, c, s):
    """Evaluate a cubic piecewise polynomial in scipy's PPoly layout at scalar ``s``."""
    i, d = ppoly_interval(x, s)
    return ppoly_value(c, i, d)
