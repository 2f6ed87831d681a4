"""Eq. (1) of docs/model.md along the uniform path, compiled: the scene as a parameter vector
(indices below), the pressures and the acceleration evaluated directly (:func:`pressures`,
:func:`resistance`, :func:`accel`, with the ``tau0`` path spline ``(x, c)``) and from the path
tables ``(xs, C)`` of :mod:`lumped.tables` (:func:`path_terms`, :func:`path_accel`, what
:mod:`lumped.kernel` integrates), and the quasi-static radius where the resistance meets ``p_m``.
"""
import math

from numba import njit

from .copper import p_c_el
from .motion import acceleration
from .pulse import p_c
from .tables import G1, G2, SK, TAU0
from .uniform import N_CLUSTER, R_c_of_R, R_of_theta, cubic, p_el, ppoly_eval, ppoly_interval, theta_of_R

# parameter vector layout
R_M, R0, RC0, THETA0, RHO_MAX, RHO_C, P_M, T, SHAPE, CYCLES, S_STEP, N_PAR = range(12)
# S_STEP: the spacing of the path tables' uniform nodes in s (they are uniform up to s0 - S_STEP)


@njit(cache=True, error_model="numpy")
def pressures(R, par, x, c):
    """``(theta, p_el, p_c_el, S1, S2)`` at interface radius ``R`` on the uniform path."""
    r_m = par[R_M]
    theta = theta_of_R(R, r_m, par[R0], par[THETA0])
    tau0 = ppoly_eval(x, c, math.sqrt(theta)) if theta > 0.0 else ppoly_eval(x, c, 0.0)
    P_el = p_el(theta, R, r_m, tau0)
    if par[RC0] > par[R0]:
        R_c = R_c_of_R(R, par[R0], par[RC0])
        S1 = 2.0 * math.log(R_c / R)
        return theta, P_el, p_c_el(R, R_c, par[R0]), S1, S1 - 1.0 + (R / R_c) ** 2
    return theta, P_el, 0.0, 0.0, 0.0


@njit(cache=True, error_model="numpy")
def resistance(R, par, x, c):
    """``p_el + p_c,el`` at ``R``: what the pulse must exceed to move the body."""
    _, P_el, P_c_el, _, _ = pressures(R, par, x, c)
    return P_el + P_c_el


@njit(cache=True, error_model="numpy")
def accel(t, R, v, par, x, c):
    """``d^2R/dt^2`` from eq. (1) during inward motion."""
    theta, P_el, P_c_el, S1, S2 = pressures(R, par, x, c)
    dp = p_c(t, par[P_M], par[T], int(par[SHAPE]), par[CYCLES]) - P_c_el - P_el
    return acceleration(R, v, theta, par[RHO_MAX] * (1.0 - theta), par[RHO_C], par[R_M], dp, S1, S2)


@njit(cache=True, error_model="numpy")
def path_terms(R, par, xs, C):
    """``(p_el + p_c,el, g1, g2)`` at ``R`` from the path tables (:mod:`lumped.tables`)."""
    s = math.sqrt(theta_of_R(R, par[R_M], par[R0], par[THETA0]))  # NaN beyond zero porosity
    i = int(s / par[S_STEP]) if s >= 0.0 else -1  # the uniform nodes: no search needed
    if i < 0 or i >= xs.size - N_CLUSTER - 2:  # NaN, or the last uniform interval (the cluster at theta0)
        i, d = ppoly_interval(xs, s)
    else:
        d = s - xs[i]
    c = C[i]
    P = cubic(c[SK], d) / s * cubic(c[TAU0], d)
    if par[RC0] > par[R0]:
        P += p_c_el(R, R_c_of_R(R, par[R0], par[RC0]), par[R0])
    return P, cubic(c[G1], d), cubic(c[G2], d)



@njit(cache=True, error_model="numpy")
def path_resistance(R, par, xs, C):
    """``p_el + p_c,el`` at ``R`` from the path tables."""
    return path_terms(R, par, xs, C)[0]


@njit(cache=True, error_model="numpy")
def path_accel(t, R, v, par, xs, C):
    """Eq. (1) from the path tables: ``g1 (p_c - p_el - p_c,el) + g2 v^2``."""
    return path_accel_at(p_c(t, par[P_M], par[T], int(par[SHAPE]), par[CYCLES]), R, v, par, xs, C)


@njit(cache=True, error_model="numpy")
def path_accel_at(pc, R, v, par, xs, C):
    """:func:`path_accel` with the pressure ``p_c`` given."""
    P, g1, g2 = path_terms(R, par, xs, C)
    return g1 * (pc - P) + g2 * v * v


@njit(cache=True, error_model="numpy")
def quasi_static_radius(R_hi, par, xs, C):
    """The radius where ``p_el + p_c,el = p_m`` below ``R_hi`` (bisection in ``sqrt(theta)``;
    the resistance grows without bound as ``theta -> 0``)."""
    r_m, R0_, th0 = par[R_M], par[R0], par[THETA0]
    lo, hi = 0.0, math.sqrt(theta_of_R(R_hi, r_m, R0_, th0))
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if path_resistance(R_of_theta(mid * mid, r_m, R0_, th0), par, xs, C) > par[P_M]:
            lo = mid
        else:
            hi = mid
        if hi - lo <= 1e-15 * hi:
            break
    return R_of_theta(hi * hi, r_m, R0_, th0)
