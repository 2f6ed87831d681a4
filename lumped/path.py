"""Eq. (1) of docs/model.md along the uniform path, compiled: the scene as a named bundle
(:data:`Path`), the pressures and the acceleration evaluated directly (:func:`pressures`,
:func:`resistance`, :func:`accel`, with the ``tau0`` path spline ``(x, c)``) and from the path
tables ``(xs, C)`` of :mod:`lumped.tables` (:func:`path_terms`, :func:`path_accel`, what
:mod:`lumped.kernel` integrates), and the quasi-static radius where the resistance meets a
pressure. The pulse is the bundle of :mod:`lumped.pulse`.
"""
import math
from collections import namedtuple

from base.compiled import njit

from .copper import p_c_el
from .motion import acceleration
from .pulse import p_c
from .tables import G1, G2, SK, TAU0
from .uniform import N_CLUSTER, R_c_of_R, R_of_theta, cubic, p_el, ppoly_eval, ppoly_interval, theta_of_R

#: The uniform path of one scene as compiled code takes it: the radii ``r_m``, ``R0``, ``R_c0``
#: (m), ``theta0``, the densities ``rho_max``, ``rho_c`` (kg/m^3), the ``tau0`` path spline
#: ``(x, c)`` (:class:`lumped.uniform.UniformPath`), the path tables ``(xs, C)``
#: (:func:`lumped.tables.path_tables`) and ``s_step``, the spacing of their uniform nodes in
#: ``s = sqrt(theta)`` (uniform up to ``s0 - s_step``); its end: the hand-over to the
#: low-porosity solution (10) at ``R_sw`` (the porosity ``lumped.solver.THETA_SWITCH``) towards
#: ``R_min`` (zero porosity), with the coefficients ``alpha``, ``gamma`` of (8)
#: (:func:`lumped.zero_porosity.alpha_gamma`).
Path = namedtuple("Path", "r_m R0 R_c0 theta0 rho_max rho_c x c xs C s_step R_sw R_min alpha gamma")


@njit(cache=True, error_model="numpy")
def pressures(R, par):
    """``(theta, p_el, p_c_el, S1, S2)`` at interface radius ``R`` on the uniform path."""
    r_m = par.r_m
    theta = theta_of_R(R, r_m, par.R0, par.theta0)
    tau0 = ppoly_eval(par.x, par.c, math.sqrt(theta)) if theta > 0.0 else ppoly_eval(par.x, par.c, 0.0)
    P_el = p_el(theta, R, r_m, tau0)
    if par.R_c0 > par.R0:
        R_c = R_c_of_R(R, par.R0, par.R_c0)
        S1 = 2.0 * math.log(R_c / R)
        return theta, P_el, p_c_el(R, R_c, par.R0), S1, S1 - 1.0 + (R / R_c) ** 2
    return theta, P_el, 0.0, 0.0, 0.0


@njit(cache=True, error_model="numpy")
def resistance(R, par):
    """``p_el + p_c,el`` at ``R``: what the pulse must exceed to move the body."""
    _, P_el, P_c_el, _, _ = pressures(R, par)
    return P_el + P_c_el


@njit(cache=True, error_model="numpy")
def accel(t, R, v, pulse, par):
    """``d^2R/dt^2`` from eq. (1) during inward motion under ``pulse`` (:data:`lumped.pulse.Load`)."""
    theta, P_el, P_c_el, S1, S2 = pressures(R, par)
    dp = p_c(t, pulse) - P_c_el - P_el
    return acceleration(R, v, theta, par.rho_max * (1.0 - theta), par.rho_c, par.r_m, dp, S1, S2)


@njit(cache=True, error_model="numpy", inline="always")
def path_terms(R, par):
    """``(p_el + p_c,el, g1, g2)`` at ``R`` from the path tables (:mod:`lumped.tables`)."""
    xs = par.xs
    s = math.sqrt(theta_of_R(R, par.r_m, par.R0, par.theta0))  # NaN beyond zero porosity
    i = int(s / par.s_step) if s >= 0.0 else -1  # the uniform nodes: no search needed
    if i < 0 or i >= xs.size - N_CLUSTER - 2:  # NaN, or the last uniform interval (the cluster at theta0)
        i, d = ppoly_interval(xs, s)
    else:
        d = s - xs[i]
    c = par.C[i]
    P = cubic(c[SK], d) / s * cubic(c[TAU0], d)
    if par.R_c0 > par.R0:
        P += p_c_el(R, R_c_of_R(R, par.R0, par.R_c0), par.R0)
    return P, cubic(c[G1], d), cubic(c[G2], d)


@njit(cache=True, error_model="numpy", inline="always")
def path_resistance(R, par):
    """``p_el + p_c,el`` at ``R`` from the path tables."""
    return path_terms(R, par)[0]


@njit(cache=True, error_model="numpy", inline="always")
def path_accel(t, R, v, pulse, par):
    """Eq. (1) from the path tables: ``g1 (p_c - p_el - p_c,el) + g2 v^2``."""
    return path_accel_at(p_c(t, pulse), R, v, par)


@njit(cache=True, error_model="numpy", inline="always")
def path_accel_at(pc, R, v, par):
    """:func:`path_accel` with the pressure ``p_c`` given."""
    P, g1, g2 = path_terms(R, par)
    return g1 * (pc - P) + g2 * v * v


@njit(cache=True, error_model="numpy")
def quasi_static_radius(R_hi, pressure, par):
    """The radius where ``p_el + p_c,el = pressure`` below ``R_hi`` (bisection in ``sqrt(theta)``;
    the resistance grows without bound as ``theta -> 0``)."""
    r_m, R0_, th0 = par.r_m, par.R0, par.theta0
    lo, hi = 0.0, math.sqrt(theta_of_R(R_hi, r_m, R0_, th0))
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if path_resistance(R_of_theta(mid * mid, r_m, R0_, th0), par) > pressure:
            lo = mid
        else:
            hi = mid
        if hi - lo <= 1e-15 * hi:
            break
    return R_of_theta(hi * hi, r_m, R0_, th0)
