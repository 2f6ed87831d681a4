"""Constitutive updates of the FE model (docs/fem.md, sections "Powder" and "Copper shell").

All material laws come from ``lumped/`` (one definition each): the porosity functions
``phi``, ``Psi`` (eq. 2, :mod:`lumped.porosity`), the powder's hardening law ``tau0(Gamma0)``
(:mod:`lumped.hardening`), the copper's ``sigma_y(eps_p)`` (:mod:`lumped.copper`). What is added
here is what a field model needs on top, and it is an **FE-only assumption**:

- isotropic hypo-elasticity, ``E(theta) = E_s phi(theta)``, constant ``nu_s`` for the powder;
  ``E = 125 GPa``, ``nu = 0.34`` for copper; both multiplied by the scene's ``elastic_scale``;
- backward-Euler return mappings with the porosity (and so ``phi``, ``Psi`` and the powder's
  moduli) frozen at the start of the step.

Stresses and strains are principal 3-vectors ``(r, theta, z)``; there is no rotation in the
problem (docs/fem.md, "Kinematics"). The updates are ``numba`` kernels working on one point; the
element loops of :mod:`fem.kernels` call them for all quadrature points.

Compiled form of the hardening law
----------------------------------
``numba`` cannot call the Python law object, so :func:`compile_hardening` samples the law once
(its own ``tau0`` and ``dtau0``) into a cubic Hermite spline in ``s = sqrt(Gamma0 / Gamma_hi)``
(the variable in which the calibrated law, ``tau0 ~ Gamma0^n`` at 0 with ``n < 1``, is smooth);
beyond ``Gamma_hi`` the law is at ``tau0_max``. The spline's error against the law is checked in
``tests/test_fem_materials.py`` (below 1e-7 ``tau0_max`` for the built-in powders).
"""
import math

import numpy as np
from numba import njit
from scipy.interpolate import CubicHermiteSpline

from lumped import copper as _copper
from lumped.porosity import Psi, phi
from lumped.uniform import cubic, ppoly_interval

THETA_DENSE = 1e-12  # below this porosity the powder is a dense solid (Psi -> inf, docs/fem.md)


# ---------------------------------------------------------------------------------------------
# hardening law, compiled
def compile_hardening(law, n=3000):
    """Sample a :mod:`lumped.hardening` law into ``(x, c, Gamma_hi)`` for :func:`tau0_eval`.

    ``Gamma_hi`` is where the law has saturated (``tau0_max - tau0 < 1e-13 tau0_max``, or the
    end of a table); the knots are uniform in ``s = sqrt(Gamma0/Gamma_hi)`` with a geometric
    cluster near 0, values and slopes taken from the law itself.
    """
    tmax = float(law.tau0_max)
    G_hi = 1.0
    for _ in range(60):
        if tmax - float(law.tau0(G_hi)) <= 1e-13 * tmax:
            break
        G_hi *= 1.5
    if hasattr(law, "Gamma0"):  # a table: cover its whole range
        G_hi = max(G_hi, float(law.Gamma0[-1]))
    s = np.unique(np.r_[np.linspace(0.0, 1.0, n + 1), np.geomspace(1e-9, 1.0 / n, 40)])
    G = G_hi * s * s
    tau = np.asarray(law.tau0(G), dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        dtau = np.asarray(law.dtau0(G), dtype=float) * 2.0 * G_hi * s
    bad = ~np.isfinite(dtau)
    dtau[bad] = (tau[1] - tau[0]) / (s[1] - s[0])  # only at s = 0
    spline = CubicHermiteSpline(s, tau, dtau)
    return np.ascontiguousarray(spline.x), np.ascontiguousarray(spline.c), G_hi


@njit(cache=True, error_model="numpy")
def tau0_eval(x, c, G_hi, G):
    """``(tau0, dtau0/dGamma0)`` of the compiled law at ``Gamma0 = G`` (the spline's cubics are
    :func:`lumped.uniform.cubic`; the slope in ``s`` is the cubic of the derivative's coefficients)."""
    if G >= G_hi:
        i = x.size - 2
        return cubic(c[:, i], x[i + 1] - x[i]), 0.0
    s = math.sqrt(max(G, 0.0) / G_hi)
    i, d = ppoly_interval(x, s)
    val = cubic(c[:, i], d)
    if s > 0.0:
        der = cubic((0.0, 3.0 * c[0, i], 2.0 * c[1, i], c[2, i]), d) / (2.0 * G_hi * s)
    else:
        der = 1e300
    return val, der


# ---------------------------------------------------------------------------------------------
# elastic moduli (FE-only assumption, docs/fem.md "Elastic moduli")
@njit(cache=True, error_model="numpy")
def bulk_shear(E, nu):
    """Bulk and shear moduli ``K = E / (3 (1 - 2 nu))``, ``G = E / (2 (1 + nu))``."""
    return E / (3.0 * (1.0 - 2.0 * nu)), E / (2.0 * (1.0 + nu))


@njit(cache=True, error_model="numpy")
def powder_young(E_s, theta):
    """``E(theta) = E_s phi(theta)`` (docs/fem.md; ``E_s`` already times ``elastic_scale``)."""
    return E_s * phi(theta)


# ---------------------------------------------------------------------------------------------
# powder: Skorokhod return mapping
@njit(cache=True, error_model="numpy")
def _powder_residual(g, Gn, ss, m2, K, G, ph, iPs, sq1t, hx, hc, G_hi):
    """``f(g) = |stress|_F(dlambda(g)) - sqrt(1 - theta) tau0(Gamma0_n + g)`` and ``df/dg``,
    with ``dlambda = g / (2 tau0)`` (docs/fem.md: the hardening increment as the unknown)."""
    tau, dtau = tau0_eval(hx, hc, G_hi, Gn + g)
    if tau <= 0.0:
        dl, ddl = 0.0, 0.0
        if g > 0.0:
            return -1.0, -1.0, 0.0  # no strength at all: cannot happen for a yielding point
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
    return f, df, dl


@njit(cache=True, error_model="numpy")
def powder_cache(theta, Gamma0, E_s, nu_s, hx, hc, G_hi):
    """Quantities of a powder point that change only when it yields: ``(K, G, phi, 1/Psi,
    tau0)`` at ``(theta, Gamma0)`` (``1/Psi = 0`` for the dense solid)."""
    K, G = bulk_shear(powder_young(E_s, theta), nu_s)
    iPs = 1.0 / Psi(theta) if theta > THETA_DENSE else 0.0
    tau, _ = tau0_eval(hx, hc, G_hi, Gamma0)
    return K, G, phi(theta), iPs, tau


@njit(cache=True, error_model="numpy")
def powder_update(sig_n, theta_n, Gamma_n, deps, E_s, nu_s, hx, hc, G_hi, want_tangent, sig, D, depsp):
    """Skorokhod return mapping at one point (docs/fem.md, "Powder: elastic-plastic Skorokhod body").

    Elastic trial ``sig_tr = sig_n + C(theta_n) : deps``; yield
    ``F = s:s/phi + sigma_m^2/Psi - (1 - theta) tau0(Gamma0)^2``; return
    ``s = s_tr / (1 + 4 G dlambda/phi)``, ``sigma_m = sigma_m,tr / (1 + 2 K dlambda/Psi)``; the
    unknown is the hardening increment ``g = dGamma0`` (``dlambda = g / (2 tau0(Gamma0_n + g))``),
    found by a safeguarded Newton (bracketing) solve of the monotone ``f(g) = 0``.

    Writes the new stress ``sig`` (3), the plastic strain increment ``depsp`` (3) and, if
    ``want_tangent``, the consistent tangent ``D = d sig / d deps`` (3x3). Returns
    ``(theta, Gamma0, dlambda, g)``; porosity from the plastic volume change,
    ``1 - theta = (1 - theta_n) exp(-tr deps^p)`` (exact mass balance of the log strains).
    """
    K, G, ph, iPs, tau_n = powder_cache(theta_n, Gamma_n, E_s, nu_s, hx, hc, G_hi)
    return powder_return(sig_n, theta_n, Gamma_n, deps, K, G, ph, iPs, tau_n, hx, hc, G_hi, want_tangent,
                         sig, D, depsp)


@njit(cache=True, error_model="numpy", inline="always")
def powder_return(sig_n, theta_n, Gamma_n, deps, K, G, ph, iPs, tau_n, hx, hc, G_hi, want_tangent, sig, D,
                  depsp):
    """:func:`powder_update` with the point's :func:`powder_cache` given (explicit steps keep it
    per element and refresh it after plastic steps only).

    Reaching zero porosity within a step (``Psi`` frozen at ``theta_n`` would take the plastic
    volume change past it): the step is redone with the plastic volume change fixed at what
    closes the pores, ``tr deps_p = ln(1 - theta_n)``, and a dense solid's return for the rest
    (``1/Psi = 0``), so that ``theta = 0`` exactly and no mass is lost in the porosity."""
    th, g, dl, dg = _powder_core(sig_n, theta_n, Gamma_n, deps, K, G, ph, iPs, tau_n, hx, hc, G_hi,
                                 want_tangent, sig, D, depsp)
    if th >= 0.0:
        return th, g, dl, dg
    trp = math.log(1.0 - theta_n)
    d2 = np.empty(3)
    for i in range(3):
        d2[i] = deps[i] - trp / 3.0
    th, g, dl, dg = _powder_core(sig_n, theta_n, Gamma_n, d2, K, G, ph, 0.0, tau_n, hx, hc, G_hi,
                                 want_tangent, sig, D, depsp)
    for i in range(3):
        depsp[i] += trp / 3.0
    return 0.0, g, dl, dg


@njit(cache=True, error_model="numpy", inline="always")
def elastic_trial(sig_n, deps, lam, G):
    """Isotropic elastic trial stress ``sig_n + lam tr(deps) I + 2 G deps`` (principal components)."""
    tr = deps[0] + deps[1] + deps[2]
    return (sig_n[0] + lam * tr + 2.0 * G * deps[0], sig_n[1] + lam * tr + 2.0 * G * deps[1],
            sig_n[2] + lam * tr + 2.0 * G * deps[2])


@njit(cache=True, error_model="numpy", inline="always")
def elastic_answer(t0, t1, t2, lam, G, want_tangent, sig, D):
    """Accept the trial stress (an elastic step): write ``sig`` and, if wanted, the elastic tangent."""
    sig[0] = t0
    sig[1] = t1
    sig[2] = t2
    if want_tangent:
        for i in range(3):
            for j in range(3):
                D[i, j] = lam
            D[i, i] += 2.0 * G


@njit(cache=True, error_model="numpy", inline="always")
def _powder_core(sig_n, theta_n, Gamma_n, deps, K, G, ph, iPs, tau_n, hx, hc, G_hi, want_tangent, sig, D,
                 depsp):
    """The return mapping proper; returns a negative porosity if the pores would close."""
    lam = K - 2.0 * G / 3.0
    tr = deps[0] + deps[1] + deps[2]
    t0, t1, t2 = elastic_trial(sig_n, deps, lam, G)
    m = (t0 + t1 + t2) / 3.0
    s0, s1, s2 = t0 - m, t1 - m, t2 - m
    ss = s0 * s0 + s1 * s1 + s2 * s2
    one_t = 1.0 - theta_n
    sq1t = math.sqrt(one_t)
    Ftr = ss / ph + m * m * iPs - one_t * tau_n * tau_n
    depsp[0] = depsp[1] = depsp[2] = 0.0
    if Ftr <= 1e-24 * (ss / ph + m * m * iPs) or (ss + m * m) == 0.0:
        elastic_answer(t0, t1, t2, lam, G, want_tangent, sig, D)
        return theta_n, Gamma_n, 0.0, 0.0
    m2 = m * m
    # bracket: estimate from the rigid-plastic rate (docs/fem.md hardening rate), then expand
    dev_tr = tr / 3.0
    e0, e1, e2 = deps[0] - dev_tr, deps[1] - dev_tr, deps[2] - dev_tr
    est = math.sqrt(ph * (e0 * e0 + e1 * e1 + e2 * e2) + (tr * tr / iPs if iPs > 0.0 else 0.0)) / sq1t
    lo, hi = 0.0, max(est, 1e-14)
    flo = math.sqrt(ss / ph + m2 * iPs) - sq1t * tau_n  # f(0) > 0 (the trial state yields)
    for _ in range(200):
        fhi, df, dl = _powder_residual(hi, Gamma_n, ss, m2, K, G, ph, iPs, sq1t, hx, hc, G_hi)
        if fhi < 0.0:
            break
        lo = hi
        flo = fhi
        hi *= 2.0
    g = lo + (hi - lo) * flo / (flo - fhi)  # regula falsi start, then safeguarded Newton
    if not (lo < g < hi):
        g = 0.5 * (lo + hi)
    scale = sq1t * max(tau_n, 1.0) + math.sqrt(ss / ph + m2 * iPs)
    for _ in range(100):
        f, df, dl = _powder_residual(g, Gamma_n, ss, m2, K, G, ph, iPs, sq1t, hx, hc, G_hi)
        if f > 0.0:
            lo = g
        else:
            hi = g
        if abs(f) <= 1e-14 * scale or (hi - lo) <= 1e-15 * hi:
            break
        gn = g - f / df if df < 0.0 else -1.0
        if gn <= lo or gn >= hi:
            gn = 0.5 * (lo + hi)
        g = gn
    tau, dtau = tau0_eval(hx, hc, G_hi, Gamma_n + g)
    dl = g / (2.0 * tau)
    a = ph / (ph + 4.0 * G * dl)
    b = 1.0 / (1.0 + 2.0 * K * dl * iPs)
    sm = b * m
    sig[0] = a * s0 + sm
    sig[1] = a * s1 + sm
    sig[2] = a * s2 + sm
    vol = 2.0 * sm * iPs / 3.0
    depsp[0] = dl * (2.0 * a * s0 / ph + vol)
    depsp[1] = dl * (2.0 * a * s1 / ph + vol)
    depsp[2] = dl * (2.0 * a * s2 / ph + vol)
    trp = depsp[0] + depsp[1] + depsp[2]
    theta = 1.0 - one_t * math.exp(-trp)
    if want_tangent:
        # consistency: Q(dl, s_tr, m_tr) = (1 - theta) tau0(Gamma_n + g)^2, g = 2 tau0 dl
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
    return theta, Gamma_n + g, dl, g


# ---------------------------------------------------------------------------------------------
# copper: Mises radial return
@njit(cache=True, error_model="numpy", inline="always")
def copper_update(sig_n, ep_n, deps, E, nu, hardening, want_tangent, sig, D, depsp):
    """Radial return of the copper shell (docs/fem.md, "Copper shell"): Mises yield with the isotropic
    hardening ``sigma_y(eps_p) = 10 K sqrt(eps0 + eps_p)`` of :mod:`lumped.copper`.

    ``hardening = False`` freezes ``sigma_y`` at ``sigma_y(0)`` (elastic-perfectly-plastic copper:
    for the verification test against the classical thick-cylinder solution only; no scene key).
    Returns ``deps_p`` (equivalent plastic strain increment); writes ``sig``, ``depsp``, ``D``.
    """
    K, G = bulk_shear(E, nu)
    lam = K - 2.0 * G / 3.0
    t0, t1, t2 = elastic_trial(sig_n, deps, lam, G)
    m = (t0 + t1 + t2) / 3.0
    s = (t0 - m, t1 - m, t2 - m)
    ns = math.sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2])
    q = math.sqrt(1.5) * ns
    sy = _copper.sigma_y(ep_n) if hardening else _copper.sigma_y(0.0)
    depsp[0] = depsp[1] = depsp[2] = 0.0
    if q <= sy:
        elastic_answer(t0, t1, t2, lam, G, want_tangent, sig, D)
        return 0.0
    dp = 0.0
    H = 0.0
    for _ in range(50):
        if hardening:
            sy = _copper.sigma_y(ep_n + dp)
            H = _copper.dsigma_y(ep_n + dp)
        r = q - 3.0 * G * dp - sy
        dp += r / (3.0 * G + H)
        if abs(r) <= 1e-13 * q:
            break
    if hardening:
        H = _copper.dsigma_y(ep_n + dp)
    beta = 1.0 - 3.0 * G * dp / q
    for i in range(3):
        sig[i] = m + beta * s[i]
        depsp[i] = 1.5 * dp * s[i] / q
    if want_tangent:
        gbar = 3.0 * G / (3.0 * G + H) - (1.0 - beta)
        for i in range(3):
            for j in range(3):
                pd = (1.0 if i == j else 0.0) - 1.0 / 3.0
                D[i, j] = K + 2.0 * G * beta * pd - 2.0 * G * gbar * s[i] * s[j] / (ns * ns)
    return dp
