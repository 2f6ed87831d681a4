"""The low-porosity limit, eqs. (7)-(10) of docs/model.md.

Near ``R_min`` eq. (1) reduces to (8) ``alpha R'' = gamma (R - R_min)^(-1/2)``; with
``R = R_min + L y``, ``L = (gamma/alpha)^(2/3)`` it is (9) ``y'' sqrt(y) = 1``, whose first
integral (10) ``y'^2 - 4 sqrt(y) = E`` decides the end: ``E >= 0`` reaches ``theta = 0`` with
impact speed ``L sqrt(E)``; ``E < 0`` stops short of it.

``gamma`` uses ``tau0`` at the end of the uniform path, ``tau0(Gamma0(0))``: that is the value the
full equation (1) approaches as ``theta -> 0`` (docs/model.md writes ``tau0_max``, which is the same for
a law that has saturated; for the calibrated law ``Gamma0(0)`` is finite and ``tau0(Gamma0(0))`` is
a few per cent below ``tau0_max``). Applied close to ``R_min`` the choice does not matter.
"""
import math

from base.compiled import njit


@njit(cache=True, error_model="numpy")
def alpha_gamma(r_m, R_min, R_c_min, rho_max, rho_c, tau0_end):
    """Coefficients ``alpha`` and ``gamma`` of eq. (8); the rod term is left out for ``r_m = 0``
    and the shell term for ``R_c_min = R_min``."""
    alpha = 1.0
    if r_m > 0.0:
        alpha -= 2.0 * r_m * r_m / (R_min * R_min - r_m * r_m) * math.log(R_min / r_m)
    if R_c_min > R_min:
        alpha += 2.0 * rho_c / rho_max * math.log(R_c_min / R_min)
    alpha *= R_min
    gamma = (2.0 * tau0_end * math.sqrt(R_min) / (math.sqrt(3.0) * rho_max)
             * math.sqrt(1.0 - (r_m / R_min) ** 2))
    return alpha, gamma


@njit(cache=True, error_model="numpy")
def finish(R, v, R_min, alpha, gamma, f=0.0):
    """Follow (10) from ``(R, v)`` (``v < 0``) to its end.

    ``f`` is the regular rest of the acceleration at ``R`` (the full (1) minus the singular
    ``(gamma/alpha)(R - R_min)^(-1/2)``), taken as constant over the short way left: it adds
    ``-2 f (R - R_min)`` to ``L^2 E`` (the energy it takes), which moves the criterion's error
    from ``O(sqrt(theta))`` to ``O(theta)`` of the hand-over porosity.

    Returns ``(reached_zero, R_end, impact_speed, dt)``: the radius where it stops (``R_min`` when it
    reaches zero porosity), the speed at ``theta = 0`` (0 if it stops short) and the time it takes.
    """
    L = (gamma / alpha) ** (2.0 / 3.0)
    y0 = (R - R_min) / L
    yp0 = v / L
    E = yp0 * yp0 - 4.0 * math.sqrt(y0) - 2.0 * f * (R - R_min) / (L * L)
    u0 = math.sqrt(y0)
    reached = E >= 0.0
    # time along (10): dt = dy / sqrt(4 sqrt(y) + E); with w = 4 sqrt(y) + E, dt = (sqrt(w) - E/sqrt(w)) dw/8,
    # from w1 (the start) down to w0 = E (theta = 0) or 0 (y' = 0, the stop)
    # = (a - b)^2 (a + 2b) / 12 with a = sqrt(w1), b = sqrt(E) (reached), a (2 u0 - E) / 6 (stop): the
    # forms without the difference of two large terms (a fast, nearly free approach has E >> 4 u0)
    a = math.sqrt(4.0 * u0 + E)
    if reached:
        b = math.sqrt(E)
        d = 4.0 * u0 / (a + b)  # a - b
        return True, R_min, L * b, d * d * (a + 2.0 * b) / 12.0
    dt = a * (2.0 * u0 - E) / 6.0
    us = u0 - yp0 * yp0 / 4.0  # sqrt(y) where y' = 0
    R_stop = R_min + L * us * us
    if R_stop <= R_min:  # stops within round-off of theta = 0: reached, with zero speed
        return True, R_min, 0.0, dt
    return False, R_stop, 0.0, dt
