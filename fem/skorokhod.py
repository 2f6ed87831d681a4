"""The powder's Skorokhod return mapping (docs/fem.md, "Powder: elastic-plastic Skorokhod body").

Backward Euler from the elastic trial state (moduli, :mod:`fem.materials`, at the start of the step);
the unknown of the scalar solve is the hardening increment ``dGamma0`` (the calibrated law has an
infinite slope at ``Gamma0 = 0``, where a Newton iteration on ``dlambda`` stalls). Two forms:

- :func:`powder_update` (the implicit integrator's): the yield surface at the end-of-step porosity,
  ``phi(theta)``, ``Psi(theta)``, ``(1 - theta)``, with ``theta`` itself an unknown (fully backward
  Euler), and the consistent tangent ``d sig / d deps`` of that map (the porosity's response
  included), so that Newton converges quadratically. A surface frozen at the start-of-step porosity
  lags the compaction by a step: the stress of a step is the yield stress of the porosity the step
  started from, which makes the implicit answer first order in the step with a large constant
  (docs/fem.md, "Accuracy of the implicit integrator").
- :func:`powder_return` (the explicit integrator's): the surface at the start-of-step porosity, from
  the point's cached quantities (:func:`powder_cache`). A CFL step changes the porosity by a tiny
  fraction of what an implicit step does, and the explicit steps stay cheap.

One point per call: the element loops of :mod:`fem.elements` call it for all points.
"""
import math
from collections import namedtuple

import numpy as np
from numba import njit

from lumped.porosity import Psi, phi

from .materials import (
    bulk_shear,
    elastic_answer,
    elastic_trial,
    knot_interval,
    powder_young,
    tau0_eval,
    tau0_taylor,
)
from .series import exp

THETA_DENSE = 1e-12  # below this porosity the powder is a dense solid (Psi -> inf, docs/fem.md)
#: Porosity iterations of :func:`powder_update` at most (Newton, bisection-safeguarded).
POROSITY_ITERATIONS = 60
THIRD = 1.0 / 3.0


@njit(cache=True, error_model="numpy", inline="always")
def porosity_log_slopes(theta):
    """``(d ln phi / d theta, d ln Psi / d theta)`` of eq. (2) of docs/model.md
    (``phi = (1 - theta)^(5/3)``, ``Psi = (2/3) (1 - theta + theta^2/2) phi / theta``)."""
    lphi = -(5.0 / 3.0) / (1.0 - theta)
    return lphi, (theta - 1.0) / (1.0 - theta + 0.5 * theta * theta) + lphi - 1.0 / theta


@njit(cache=True, error_model="numpy", inline="always")
def surface_terms(theta):
    """``(phi, 1/Psi)`` of the yield surface at porosity ``theta`` (``1/Psi = 0`` for the dense solid)."""
    return phi(theta), (1.0 / Psi(theta) if theta > THETA_DENSE else 0.0)


@njit(cache=True, error_model="numpy")
def _powder_residual(g, Gn, ss, m2, K, G, ph, iPs, sq1t, hx, hc, G_hi):
    """``f(g) = |stress|_F(dlambda(g)) - sqrt(1 - theta) tau0(Gamma0_n + g)`` and ``df/dg``,
    with ``dlambda = g / (2 tau0)`` (docs/fem.md: the hardening increment as the unknown); also
    ``dlambda`` and ``(tau0, dtau0/dGamma0)`` at ``Gamma0_n + g``."""
    tau, dtau = tau0_eval(hx, hc, G_hi, Gn + g)
    if tau <= 0.0:
        dl, ddl = 0.0, 0.0
        if g > 0.0:
            return -1.0, -1.0, 0.0, tau, dtau  # no strength at all: cannot happen for a yielding point
    else:
        dl = g / (2.0 * tau)
        ddl = (tau - g * dtau) / (2.0 * tau * tau)
    a = ph / (ph + 4.0 * G * dl)
    b = 1.0 / (1.0 + 2.0 * K * dl * iPs)
    Q = a * a * ss / ph + b * b * m2 * iPs
    N = math.sqrt(Q)
    da = -4.0 * G * a * a / ph
    db = -2.0 * K * b * b * iPs
    dQ = 2.0 * a * da * ss / ph + 2.0 * b * db * m2 * iPs
    dN = dQ / (2.0 * N) if N > 0.0 else 0.0
    f = N - sq1t * tau
    df = dN * ddl - sq1t * dtau
    return f, df, dl, tau, dtau


@njit(cache=True, error_model="numpy")
def powder_moduli(theta, E_s, nu_s):
    """``(K, G, phi, 1/Psi)`` of a powder point at porosity ``theta`` (``1/Psi = 0`` for the dense
    solid): what changes only when it yields, besides ``tau0``."""
    K, G = bulk_shear(powder_young(E_s, theta), nu_s)
    ph, iPs = surface_terms(theta)
    return K, G, ph, iPs


@njit(cache=True, error_model="numpy")
def powder_cache(theta, Gamma0, E_s, nu_s, hx, hc, G_hi):
    """Quantities of a powder point that change only when it yields: ``(K, G, phi, 1/Psi,
    tau0)`` at ``(theta, Gamma0)`` (:func:`powder_moduli` and the hardening law)."""
    K, G, ph, iPs = powder_moduli(theta, E_s, nu_s)
    tau, _ = tau0_eval(hx, hc, G_hi, Gamma0)
    return K, G, ph, iPs, tau


@njit(cache=True, error_model="numpy")
def powder_update(sig_n, theta_n, Gamma_n, deps, E_s, nu_s, hx, hc, G_hi, want_tangent, sig, D, depsp):
    """Skorokhod return mapping at one point with the yield surface at the end-of-step porosity (the
    implicit integrator's; docs/fem.md, "Powder: elastic-plastic Skorokhod body").

    Elastic trial ``sig_tr = sig_n + C(theta_n) : deps``; yield
    ``F = s:s/phi + sigma_m^2/Psi - (1 - theta) tau0(Gamma0)^2`` at the new ``theta`` and
    ``Gamma0``; return ``s = s_tr / (1 + 4 G dlambda/phi)``,
    ``sigma_m = sigma_m,tr / (1 + 2 K dlambda/Psi)``; porosity from the plastic volume change,
    ``1 - theta = (1 - theta_n) exp(-tr deps^p)`` (exact mass balance of the log strains). For a
    given ``theta`` the unknown is the hardening increment ``g = dGamma0``
    (``dlambda = g / (2 tau0(Gamma0_n + g))``), the root of a monotone scalar equation; ``theta`` is
    the root of ``theta - theta_1(theta)`` (Newton with the exact slope, safeguarded by the bracket
    ``(0, theta_n)`` under compression, ``(theta_n, 1)`` under tension). The pores close only in the
    limit (``1/Psi -> 0`` as ``theta -> 0``).

    Writes the new stress ``sig`` (3), the plastic strain increment ``depsp`` (3) and, if
    ``want_tangent``, the consistent tangent ``D = d sig / d deps`` (3x3). Returns
    ``(theta, Gamma0, dlambda, g)``.
    """
    K, G, ph, iPs, tau_n = powder_cache(theta_n, Gamma_n, E_s, nu_s, hx, hc, G_hi)
    s_n, j, _, T1, T2, T3 = spline_start(Gamma_n, hx, hc, G_hi)
    sp = (s_n, j, T1, T2, T3)
    th1, g, dl, dg, tau, dtau = _powder_core(sig_n, theta_n, Gamma_n, deps, K, G, theta_n, ph, iPs, tau_n, sp,
                                             hx, hc, G_hi, want_tangent, sig, D, depsp)
    if dg == 0.0 or theta_n <= THETA_DENSE:  # elastic, or a dense solid (no plastic volume change)
        return th1, g, dl, dg
    lam = K - 2.0 * G / 3.0
    t0, t1, t2 = elastic_trial(sig_n[0], sig_n[1], sig_n[2], deps[0], deps[1], deps[2], lam, G)
    m = (t0 + t1 + t2) / 3.0
    s0, s1, s2 = t0 - m, t1 - m, t2 - m
    ss = s0 * s0 + s1 * s1 + s2 * s2
    if m < 0.0:
        lo, hi = 0.0, theta_n
    else:
        lo, hi = theta_n, 1.0
    th = min(max(th1, lo), hi)
    if not lo < th < hi:
        th = 0.5 * (lo + hi)
    tol = max(1e-14 * theta_n, 4e-16)
    for _ in range(POROSITY_ITERATIONS):
        ph, iPs = surface_terms(th)
        th1, g, dl, dg, tau, dtau = _powder_core(sig_n, theta_n, Gamma_n, deps, K, G, th, ph, iPs, tau_n, sp,
                                                 hx, hc, G_hi, False, sig, D, depsp)
        h = th - th1
        if abs(h) <= tol or hi - lo <= tol:
            break
        if h > 0.0:
            hi = th
        else:
            lo = th
        F1_dl, F1_th, X_dl, X_th = _porosity_partials(ss, m, K, G, th, dl, tau, dtau)[:4]
        slope = 1.0 - (1.0 - th1) * (X_th - X_dl * F1_th / F1_dl)
        tn = th - h / slope if slope > 0.0 else -1.0
        th = tn if lo < tn < hi else 0.5 * (lo + hi)
    if want_tangent:
        _porosity_tangent(s0, s1, s2, m, ss, K, G, th1, dl, tau, dtau, D)
    return th1, g, dl, dg


@njit(cache=True, error_model="numpy", inline="always")
def _porosity_partials(ss, m, K, G, theta, dl, tau, dtau):
    """Partial derivatives of the two equations of :func:`powder_update` in ``(dlambda, theta)``:
    the yield condition ``F1 = Q - (1 - theta) tau0^2`` (``Q = a^2 s:s/phi + b^2 m^2/Psi`` of the
    trial state, ``a = phi / (phi + 4 G dlambda)``, ``b = 1 / (1 + 2 K dlambda / Psi)``,
    ``g = 2 tau0 dlambda``) and the plastic volume change ``X = tr deps^p = 2 dlambda b m / Psi``.
    Returns ``(F1_dl, F1_th, X_dl, X_th, a, b, a_dl, b_dl, a_th, b_th)``."""
    ph, iPs = surface_terms(theta)
    lphi, lPsi = porosity_log_slopes(theta)
    diPs = -iPs * lPsi
    m2 = m * m
    a = ph / (ph + 4.0 * G * dl)
    b = 1.0 / (1.0 + 2.0 * K * dl * iPs)
    a_dl = -4.0 * G * a * a / ph
    b_dl = -2.0 * K * b * b * iPs
    a_th = a * (1.0 - a) * lphi
    b_th = -2.0 * K * dl * b * b * diPs
    Q_dl = 2.0 * a * a_dl * ss / ph + 2.0 * b * b_dl * m2 * iPs
    Q_th = 2.0 * a * a_th * ss / ph - a * a * ss * lphi / ph + 2.0 * b * b_th * m2 * iPs + b * b * m2 * diPs
    den = 1.0 - 2.0 * dl * dtau
    if den < 1e-12:
        den = 1e-12
    dg = 2.0 * tau / den
    F1_dl = Q_dl - 2.0 * (1.0 - theta) * tau * dtau * dg
    F1_th = Q_th + tau * tau
    X_dl = 2.0 * m * iPs * (b + dl * b_dl)
    X_th = 2.0 * dl * m * (b_th * iPs + b * diPs)
    return F1_dl, F1_th, X_dl, X_th, a, b, a_dl, b_dl, a_th, b_th


@njit(cache=True, error_model="numpy", inline="always")
def _porosity_tangent(s0, s1, s2, m, ss, K, G, theta, dl, tau, dtau, D):
    """The consistent tangent of :func:`powder_update`: ``sig = a s_tr + b m_tr I`` with ``dlambda``
    and ``theta`` responding to ``deps`` through the yield condition and the porosity equation
    ``theta = 1 - (1 - theta_n) exp(-X)`` (linearised, a 2x2 solve per strain component)."""
    F1_dl, F1_th, X_dl, X_th, a, b, a_dl, b_dl, a_th, b_th = _porosity_partials(ss, m, K, G, theta, dl, tau,
                                                                              dtau)
    ph, iPs = surface_terms(theta)
    one_t = 1.0 - theta
    F2_dl = -one_t * X_dl
    F2_th = 1.0 - one_t * X_th
    r2 = one_t * 2.0 * dl * b * iPs * K  # - dF2/deps_j (the same for every j: volumetric)
    det = F1_dl * F2_th - F1_th * F2_dl
    sv = (s0, s1, s2)
    for j in range(3):
        r1 = -((2.0 * a * a / ph) * 2.0 * G * sv[j] + 2.0 * b * b * iPs * m * K)  # - dF1/deps_j
        dl_j = (r1 * F2_th - F1_th * r2) / det
        th_j = (F1_dl * r2 - F2_dl * r1) / det
        for i in range(3):
            pd = (1.0 if i == j else 0.0) - 1.0 / 3.0
            D[i, j] = a * 2.0 * G * pd + b * K + sv[i] * (a_dl * dl_j + a_th * th_j) + m * (b_dl * dl_j
                                                                                           + b_th * th_j)


@njit(cache=True, error_model="numpy", inline="always")
def powder_return(sig_n, theta_n, Gamma_n, deps, K, G, ph, iPs, tau_n, hx, hc, G_hi, want_tangent, sig, D,
                  depsp):
    """The return mapping with the yield surface at the start-of-step porosity ``theta_n`` (the
    explicit integrator's, see the module), the point's :func:`powder_cache` given (explicit steps
    keep it per element and refresh it after plastic steps only). Same returns as
    :func:`powder_update`.

    Reaching zero porosity within a step (``Psi`` frozen at ``theta_n`` would take the plastic
    volume change past it): the step is redone with the plastic volume change fixed at what
    closes the pores, ``tr deps_p = ln(1 - theta_n)``, and a dense solid's return for the rest
    (``1/Psi = 0``), so that ``theta = 0`` exactly and no mass is lost in the porosity."""
    s_n, j, _, T1, T2, T3 = spline_start(Gamma_n, hx, hc, G_hi)
    sp = (s_n, j, T1, T2, T3)
    th, g, dl, dg, _, _ = _powder_core(sig_n, theta_n, Gamma_n, deps, K, G, theta_n, ph, iPs, tau_n, sp, hx,
                                       hc, G_hi, want_tangent, sig, D, depsp)
    if th >= 0.0:
        return th, g, dl, dg
    trp = math.log(1.0 - theta_n)
    d2 = np.empty(3)
    for i in range(3):
        d2[i] = deps[i] - trp / 3.0
    th, g, dl, dg, _, _ = _powder_core(sig_n, theta_n, Gamma_n, d2, K, G, theta_n, ph, 0.0, tau_n, sp, hx, hc,
                                       G_hi, want_tangent, sig, D, depsp)
    for i in range(3):
        depsp[i] += trp / 3.0
    return 0.0, g, dl, dg


#: A powder point's quantities that change only when it yields (the explicit steps keep them per
#: element, :func:`powder_point`): moduli ``K``, ``G``, ``lam = K - 2 G / 3``; ``phi``, ``1/phi``,
#: ``1/Psi``; ``tau0``; ``R2 = (1 - theta) tau0^2``, the yield surface's radius squared;
#: ``sq1t = sqrt(1 - theta)``; and where the compiled law stands, :func:`spline_start`: ``s``, the
#: interval ``j`` and the cubic's coefficients ``T1..T3`` about ``s`` (``T0`` is ``tau``).
PowderPoint = namedtuple("PowderPoint", "K G lam ph iph iPs tau R2 sq1t s j T1 T2 T3")


@njit(cache=True, error_model="numpy", inline="always")
def spline_start(Gamma0, hx, hc, G_hi):
    """Where the compiled law (:func:`fem.materials.compile_hardening`) stands at ``Gamma0``:
    ``(s, j, t0, t1, t2, t3)``, ``s = sqrt(Gamma0 / Gamma_hi)``, its interval ``j`` and the interval's
    cubic about ``s`` (:func:`fem.materials.tau0_taylor`; ``t0 = tau0``); beyond ``Gamma_hi`` the
    saturated law (``tau0_max``, no slope)."""
    s = math.sqrt(max(Gamma0, 0.0) * (1.0 / G_hi))
    if Gamma0 >= G_hi:
        return s, hx.size - 2, tau0_eval(hx, hc, G_hi, Gamma0)[0], 0.0, 0.0, 0.0
    j, _ = knot_interval(hx, s)
    t0, t1, t2, t3 = tau0_taylor(hx, hc, j, s)
    return s, j, t0, t1, t2, t3


@njit(cache=True, error_model="numpy", inline="always")
def powder_point(theta, s, j, E_s, nu_s, hx, hc, G_hi):
    """The :data:`PowderPoint` of a point at porosity ``theta`` whose hardening stands at ``s`` in
    the compiled law's interval ``j`` (``s >= 1``: saturated)."""
    if s >= 1.0:
        t0, t1, t2, t3 = tau0_eval(hx, hc, G_hi, G_hi)[0], 0.0, 0.0, 0.0
    else:
        t0, t1, t2, t3 = tau0_taylor(hx, hc, j, s)
    K, G, ph, iPs = powder_moduli(theta, E_s, nu_s)
    one_t = 1.0 - theta
    return PowderPoint(K, G, K - 2.0 * G * THIRD, ph, 1.0 / ph, iPs, t0, one_t * t0 * t0, math.sqrt(one_t), s,
                       j, t1, t2, t3)


@njit(cache=True, error_model="numpy", inline="always")
def powder_yield(sn0, sn1, sn2, m, s0, s1, s2, ss, theta_n, Gamma_n, d0, d1, d2, P, hx, hc, G_hi):
    """:func:`powder_return` on scalars for the explicit steps' loop over the yielding elements (no
    arrays in or out but the law's; inline: no call, no reference counting), which has found the
    trial stress outside the surface (:func:`yield_check`; start stress ``sn``, trial mean ``m`` and
    deviator ``s``, strain increment ``d``), the point's :data:`PowderPoint` ``P`` given:
    :func:`yield_return` and the state it gives, with the closing of the pores within the step as
    :func:`powder_return` treats it. Returns ``(sig0, sig1, sig2, p0, p1, p2, theta, Gamma0, g, s,
    j)``, ``s``, ``j`` where the law stands at the new ``Gamma0`` (:func:`spline_start`)."""
    one_t = 1.0 - theta_n
    sp = (P.s, P.j, P.T1, P.T2, P.T3)
    g, dl, tau, _, a, b, s_new, j_new = yield_return(m, s0, s1, s2, ss, d0, d1, d2, Gamma_n, P.K, P.G,
                                                     one_t, P.sq1t, P.ph, P.iph, P.iPs, P.tau, sp, hx, hc,
                                                     G_hi)
    n0, n1, n2, p0, p1, p2, theta = plastic_state(m, s0, s1, s2, dl, a, b, P.iph, P.iPs, theta_n)
    if theta >= 0.0:
        return n0, n1, n2, p0, p1, p2, theta, Gamma_n + g, g, s_new, j_new
    # the pores close within the step: the plastic volume change that closes them, a dense solid's
    # return (1/Psi = 0) for the rest
    trp = math.log(one_t)
    e0, e1, e2 = d0 - trp / 3.0, d1 - trp / 3.0, d2 - trp / 3.0
    t0, t1, t2 = elastic_trial(sn0, sn1, sn2, e0, e1, e2, P.lam, P.G)
    inside, m, s0, s1, s2, ss = yield_check(t0, t1, t2, P.iph, 0.0, P.R2)
    if inside:
        n0, n1, n2, p0, p1, p2, g, s_new, j_new = t0, t1, t2, 0.0, 0.0, 0.0, 0.0, P.s, P.j
    else:
        g, dl, tau, _, a, b, s_new, j_new = yield_return(m, s0, s1, s2, ss, e0, e1, e2, Gamma_n, P.K, P.G,
                                                         one_t, P.sq1t, P.ph, P.iph, 0.0, P.tau, sp, hx, hc,
                                                         G_hi)
        n0, n1, n2, p0, p1, p2, _ = plastic_state(m, s0, s1, s2, dl, a, b, P.iph, 0.0, theta_n)
    return n0, n1, n2, p0 + trp / 3.0, p1 + trp / 3.0, p2 + trp / 3.0, 0.0, Gamma_n + g, g, s_new, j_new


@njit(cache=True, error_model="numpy", inline="always")
def yield_check(t0, t1, t2, iph, iPs, R2):
    """The trial stress ``(t0, t1, t2)`` against the yield surface
    ``F = s:s/phi + sigma_m^2/Psi - (1 - theta) tau0^2`` (``iph = 1/phi``, ``R2 = (1 - theta)
    tau0^2``): ``(inside, m, s0, s1, s2, s:s)`` with its mean and deviatoric parts; ``inside`` also
    for a zero stress."""
    m = (t0 + t1 + t2) * THIRD
    s0, s1, s2 = t0 - m, t1 - m, t2 - m
    ss = s0 * s0 + s1 * s1 + s2 * s2
    Fs = ss * iph + m * m * iPs
    inside = Fs - R2 <= 1e-24 * Fs or (ss + m * m) == 0.0
    return inside, m, s0, s1, s2, ss


#: The spline form of the return's scalar solve (:func:`yield_return`) iterates at most this often.
SPLINE_ITERATIONS = 30
#: ... and is used from this ``s = sqrt(Gamma0 / Gamma_hi)`` and ``tau0`` (Pa) on (below: the loose
#: powder's first steps, where the bracketing solve, :func:`bracket_return`, takes over).
SPLINE_S_MIN = 1e-6
SPLINE_TAU_MIN = 1.0


@njit(cache=True, error_model="numpy", inline="always")
def yield_return(m, s0, s1, s2, ss, d0, d1, d2, Gamma_n, K, G, one_t, sq1t, ph, iph, iPs, tau_n, sp, hx, hc,
                 G_hi):
    """The scalar solve of the return mapping for a yielding trial state (mean ``m``, deviator
    ``s``, ``s:s``; strain increment ``d``; surface ``phi``, ``1/phi``, ``1/Psi``,
    ``one_t = 1 - theta``, ``sq1t = sqrt(one_t)`` of the porosity it is taken at; ``sp = (s, j, t1,
    t2, t3)`` where the law stands at ``Gamma0_n``, :func:`spline_start`): the hardening
    increment ``g``, root of
    ``|stress|_F(dlambda(g)) = sqrt(1 - theta) tau0(Gamma0_n + g)`` (docs/fem.md), to the same
    tolerance either way: :func:`spline_return` (fast, on the spline's own variable), or where it
    does not apply or fails, :func:`bracket_return`. Returns ``(g, dlambda, tau0, dtau0, a, b, s,
    j)`` at ``Gamma0_n + g``, with ``a = phi / (phi + 4 G dlambda)`` and
    ``b = 1 / (1 + 2 K dlambda / Psi)`` the factors on the deviator and the mean, ``s``, ``j``
    where the law stands there."""
    s_n, j, T1, T2, T3 = sp
    if tau_n >= SPLINE_TAU_MIN and Gamma_n < G_hi and s_n >= SPLINE_S_MIN:
        out = spline_return(m, ss, s_n, j, tau_n, T1, T2, T3, K, G, sq1t, iph, iPs, hx, hc, G_hi)
        if out[0] >= 0.0:
            return out
    g, dl, tau, dtau, a, b = bracket_return(m, s0, s1, s2, ss, d0, d1, d2, Gamma_n, K, G, one_t, ph, iPs,
                                             tau_n, hx, hc, G_hi)
    s_new, j_new = spline_start(Gamma_n + g, hx, hc, G_hi)[:2]
    return g, dl, tau, dtau, a, b, s_new, j_new


@njit(cache=True, error_model="numpy", inline="always")
def _spline_point(u, s_n, T0, T1, T2, T3, G_hi, ka, kb):
    """The return at ``u = s - s_n`` (:func:`spline_return`): ``(tau0, dtau0/ds, g, dg/du, a, b,
    1/tau0)`` with ``a = 1 / (1 + 4 G dlambda / phi)``, ``b = 1 / (1 + 2 K dlambda / Psi)``,
    ``dlambda = g / (2 tau0)`` (``ka = 4 G / phi``, ``kb = 2 K / Psi``), from one division."""
    tau = ((T3 * u + T2) * u + T1) * u + T0
    dtau_s = (3.0 * T3 * u + 2.0 * T2) * u + T1
    g = G_hi * u * (2.0 * s_n + u)
    dg = 2.0 * G_hi * (s_n + u)
    ea = 2.0 * tau + ka * g
    eb = 2.0 * tau + kb * g
    w = 1.0 / (tau * ea * eb)
    t2 = 2.0 * tau * tau * w
    return tau, dtau_s, g, dg, t2 * eb, t2 * ea, ea * eb * w


@njit(cache=True, error_model="numpy", inline="always")
def spline_return(m, ss, s_n, j, T0, T1, T2, T3, K, G, sq1t, iph, iPs, hx, hc, G_hi):
    """:func:`yield_return` on ``u = s - s_n``, the increment of the compiled law's own variable
    ``s = sqrt(Gamma0 / Gamma_hi)`` (:func:`fem.materials.compile_hardening`), in which ``tau0`` is
    one cubic per interval (:func:`fem.materials.tau0_taylor`: no square root, no search while
    ``s`` stays in it; the cubic of the interval it enters when it leaves, either way) and
    ``g = Gamma_hi u (2 s_n + u)`` has no cancellation. The equation is written as
    ``P(u) = sqrt(1 - theta) tau0 / |stress|_F - 1 = 0`` (the return's ``|stress|_F`` is nearly the
    reciprocal of a linear function of ``dlambda``: ``P`` is nearly linear). A Halley step from
    ``u = 0`` (the derivatives there in closed form) and one Newton step from where it lands
    usually meet the tolerance: the root is taken at ``|P| <= 1e-14`` (as tight as the bracketing
    solve's), or after a Newton step whose predicted residual ``P' kappa step^2`` is that small
    (``kappa = P'' / (2 P')`` from ``u = 0``; ``P`` is nearly linear, ``kappa`` hardly changes up
    to the root). Returns ``g = -1`` where it does
    fails (beyond ``Gamma_hi``, or no convergence). The law at the start is given: ``s_n``, its
    interval ``j``, the cubic's coefficients ``T0..T3`` about ``s_n`` (:func:`spline_start`).
    Returns ``(g, dlambda, tau0, dtau0, a, b, s, j)`` (:func:`yield_return`)."""
    fail = (-1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0)
    last = hx.size - 1
    x_hi = hx[j + 1]
    A = ss * iph
    B = m * m * iPs
    ka = 4.0 * G * iph
    kb = 2.0 * K * iPs
    # P and its first two derivatives at u = 0 (dlambda = 0, a = b = 1)
    H = 1.0 / math.sqrt(A + B)
    r0 = 1.0 / T0
    P = sq1t * T0 * H - 1.0  # < 0: the trial state yields
    g1 = 2.0 * G_hi * s_n  # dg/du, d2g/du2 = 2 Gamma_hi
    l1 = 0.5 * g1 * r0  # ddlambda/du
    l2 = (G_hi - g1 * T1 * r0) * r0  # d2dlambda/du2
    Ql = -2.0 * (ka * A + kb * B)  # dQ/ddlambda (Q = |stress|_F^2)
    Qll = 6.0 * (ka * ka * A + kb * kb * B)
    H3 = H * H * H
    Hl = -0.5 * H3 * Ql
    Hll = 0.75 * H3 * H * H * Ql * Ql - 0.5 * H3 * Qll
    Hp = Hl * l1
    dP = sq1t * (T1 * H + T0 * Hp)
    d2P = sq1t * (2.0 * T2 * H + 2.0 * T1 * Hp + T0 * (Hll * l1 * l1 + Hl * l2))
    kappa = abs(d2P) / (2.0 * dP) if dP > 0.0 else math.inf
    den = 2.0 * dP * dP - P * d2P
    u_first = -2.0 * P * dP / den if den > 0.0 else -P / dP
    lo, hi = 0.0, math.inf
    u = 0.0
    newton = True  # no bisection and no change of interval so far (kappa holds)
    for it in range(SPLINE_ITERATIONS):
        un = u_first if it == 0 else (u - P / dP if dP > 0.0 else -1.0)
        if not lo < un < hi:
            newton = False
            un = 0.5 * (lo + hi) if hi < math.inf else 2.0 * u
            if not un > 0.0:
                return fail
        step = un - u
        u = un
        if not hx[j] < s_n + u <= x_hi:  # another interval's cubic (the search's convention)
            while s_n + u > hx[j + 1] and j < last - 1:
                j += 1
            while s_n + u <= hx[j] and j > 0:
                j -= 1
            if s_n + u > hx[j + 1]:  # beyond Gamma_hi (the law's saturation)
                return fail
            newton = False
            T0, T1, T2, T3 = tau0_taylor(hx, hc, j, s_n)
            x_hi = hx[j + 1]
        tau, dtau_s, g, dg, a, b, r = _spline_point(u, s_n, T0, T1, T2, T3, G_hi, ka, kb)
        if newton and it >= 1 and abs(P) <= 1e-6 and dP * kappa * step * step <= 1e-14:
            break  # the last Newton step's residual is below the tolerance: u is the root
        H = 1.0 / math.sqrt(a * a * A + b * b * B)
        P = sq1t * tau * H - 1.0
        if abs(P) <= 1e-14:
            break
        if P < 0.0:
            lo = u
        else:
            hi = u
        ddl = 0.5 * r * (dg - g * dtau_s * r)
        dP = sq1t * (dtau_s * H + tau * (ka * a * a * a * A + kb * b * b * b * B) * H * H * H * ddl)
    else:
        return fail
    return g, 0.5 * g * r, tau, dtau_s / dg, a, b, s_n + u, j


@njit(cache=True, error_model="numpy")
def bracket_return(m, s0, s1, s2, ss, d0, d1, d2, Gamma_n, K, G, one_t, ph, iPs, tau_n, hx, hc, G_hi):
    """:func:`yield_return` from a bracket (the rigid-plastic rate's estimate, then doubling),
    regula falsi and a safeguarded Newton iteration on ``g`` (the loose powder, ``Gamma0 -> 0``,
    where ``tau0`` has an infinite slope; the fallback of :func:`spline_return`)."""
    sq1t = math.sqrt(one_t)
    m2 = m * m
    # bracket: estimate from the rigid-plastic rate (docs/fem.md hardening rate), then expand
    tr = d0 + d1 + d2
    dev_tr = tr / 3.0
    e0, e1, e2 = d0 - dev_tr, d1 - dev_tr, d2 - dev_tr
    est = math.sqrt(ph * (e0 * e0 + e1 * e1 + e2 * e2) + (tr * tr / iPs if iPs > 0.0 else 0.0)) / sq1t
    lo, hi = 0.0, max(est, 1e-14)
    flo = math.sqrt(ss / ph + m2 * iPs) - sq1t * tau_n  # f(0) > 0 (the trial state yields)
    for _ in range(200):
        fhi, df, dl, tau, dtau = _powder_residual(hi, Gamma_n, ss, m2, K, G, ph, iPs, sq1t, hx, hc, G_hi)
        if fhi < 0.0:
            break
        lo = hi
        flo = fhi
        hi *= 2.0
    g = lo + (hi - lo) * flo / (flo - fhi)  # regula falsi start, then safeguarded Newton
    if not (lo < g < hi):
        g = 0.5 * (lo + hi)
    scale = sq1t * max(tau_n, 1.0) + math.sqrt(ss / ph + m2 * iPs)
    at_g = False  # tau, dtau are the law's at Gamma_n + g (the last residual was evaluated at g)
    for _ in range(100):
        f, df, dl, tau, dtau = _powder_residual(g, Gamma_n, ss, m2, K, G, ph, iPs, sq1t, hx, hc, G_hi)
        if f > 0.0:
            lo = g
        else:
            hi = g
        if abs(f) <= 1e-14 * scale or (hi - lo) <= 1e-15 * hi:
            at_g = True
            break
        gn = g - f / df if df < 0.0 else -1.0
        if gn <= lo or gn >= hi:
            gn = 0.5 * (lo + hi)
        g = gn
    if not at_g:
        tau, dtau = tau0_eval(hx, hc, G_hi, Gamma_n + g)
    dl = g / (2.0 * tau)
    a = ph / (ph + 4.0 * G * dl)
    b = 1.0 / (1.0 + 2.0 * K * dl * iPs)
    return g, dl, tau, dtau, a, b


@njit(cache=True, error_model="numpy", inline="always")
def plastic_state(m, s0, s1, s2, dl, a, b, iph, iPs, theta_n):
    """The state the return gives: the stress ``a s_tr + b m_tr I``, the plastic strain increment
    ``dlambda (2 s / phi + (2 sigma_m / (3 Psi)) I)`` and the porosity from its trace,
    ``1 - theta = (1 - theta_n) exp(-tr deps^p)``: ``(sig0, sig1, sig2, p0, p1, p2, theta)``."""
    sm = b * m
    vol = 2.0 * THIRD * sm * iPs
    ka = 2.0 * a * iph
    p0 = dl * (ka * s0 + vol)
    p1 = dl * (ka * s1 + vol)
    p2 = dl * (ka * s2 + vol)
    trp = p0 + p1 + p2
    theta = 1.0 - (1.0 - theta_n) * exp(-trp)
    return a * s0 + sm, a * s1 + sm, a * s2 + sm, p0, p1, p2, theta


@njit(cache=True, error_model="numpy", inline="always")
def _powder_core(sig_n, theta_n, Gamma_n, deps, K, G, theta_s, ph, iPs, tau_n, sp, hx, hc, G_hi, want_tangent,
                 sig, D, depsp):
    """The return mapping proper with the yield surface at porosity ``theta_s`` (``ph``, ``iPs`` its
    ``phi``, ``1/Psi``; ``sp`` where the law stands at ``Gamma_n``, :func:`spline_start`); the
    porosity from ``theta_n`` and the plastic volume change. Returns ``(theta, Gamma0, dlambda, g,
    tau0, dtau0)``, a negative porosity if the pores would close. The tangent (if wanted) holds
    ``theta_s`` fixed."""
    lam = K - 2.0 * G / 3.0
    t0, t1, t2 = elastic_trial(sig_n[0], sig_n[1], sig_n[2], deps[0], deps[1], deps[2], lam, G)
    one_t = 1.0 - theta_s
    iph = 1.0 / ph
    inside, m, s0, s1, s2, ss = yield_check(t0, t1, t2, iph, iPs, one_t * tau_n * tau_n)
    depsp[0] = depsp[1] = depsp[2] = 0.0
    if inside:
        elastic_answer(t0, t1, t2, lam, G, want_tangent, sig, D)
        s_n, T1 = sp[0], sp[2]  # the law's slope at Gamma_n from the spline start (tau0_eval's)
        return theta_n, Gamma_n, 0.0, 0.0, tau_n, (T1 / (2.0 * G_hi * s_n) if s_n > 0.0 else 1e300)
    g, dl, tau, dtau, a, b, _, _ = yield_return(m, s0, s1, s2, ss, deps[0], deps[1], deps[2], Gamma_n, K, G,
                                                one_t, math.sqrt(one_t), ph, iph, iPs, tau_n, sp, hx, hc,
                                                G_hi)
    sig[0], sig[1], sig[2], depsp[0], depsp[1], depsp[2], theta = plastic_state(m, s0, s1, s2, dl, a, b, iph,
                                                                                iPs, theta_n)
    if want_tangent:
        # consistency: Q(dl, s_tr, m_tr) = (1 - theta) tau0(Gamma_n + g)^2, g = 2 tau0 dl
        m2 = m * m
        da = -4.0 * G * a * a / ph
        db = -2.0 * K * b * b * iPs
        dQ = 2.0 * a * da * ss / ph + 2.0 * b * db * m2 * iPs
        den = 1.0 - 2.0 * dl * dtau
        if den < 1e-12:
            den = 1e-12
        dg = 2.0 * tau / den
        H = dQ - 2.0 * one_t * tau * dtau * dg
        sv = (s0, s1, s2)
        nvec = np.empty(3)
        avec = np.empty(3)
        for i in range(3):
            nvec[i] = (2.0 * a * a / ph) * 2.0 * G * sv[i] + 2.0 * b * b * iPs * m * K
            avec[i] = da * sv[i] + db * m
        for i in range(3):
            for j in range(3):
                pd = (1.0 if i == j else 0.0) - 1.0 / 3.0
                D[i, j] = a * 2.0 * G * pd + b * K - avec[i] * nvec[j] / H
    return theta, Gamma_n + g, dl, g, tau, dtau
