"""Material data and the copper's return mapping of the FE model (docs/fem.md, sections "Powder",
"Elastic moduli" and "Copper shell"); the powder's Skorokhod return mapping is :mod:`fem.skorokhod`.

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
element loops of :mod:`fem.elements` call them for all quadrature points.

Compiled form of the hardening law
----------------------------------
``numba`` cannot call the Python law object, so :func:`compile_hardening` samples the law once
(its own ``tau0`` and ``dtau0``) into a cubic Hermite spline in ``s = sqrt(Gamma0 / Gamma_hi)``
(the variable in which the calibrated law, ``tau0 ~ Gamma0^n`` at 0 with ``n < 1``, is smooth);
beyond ``Gamma_hi`` the law is at ``tau0_max``. The spline's error against the law is checked in
the tests (against the law itself, for the built-in powders).
"""
import functools
import math

import numpy as np
from numba import njit
from scipy.interpolate import CubicHermiteSpline

from lumped import copper as _copper
from lumped.porosity import phi
from lumped.uniform import cubic, ppoly_interval


# ---------------------------------------------------------------------------------------------
# hardening law, compiled
def compile_hardening(law, n=3000):
    """Sample a :mod:`lumped.hardening` law into ``(x, c, Gamma_hi)`` for :func:`tau0_eval`.

    ``Gamma_hi`` is where the law has saturated (``tau0_max - tau0 < 1e-13 tau0_max``, or the
    end of a table); the knots are uniform in ``s = sqrt(Gamma0/Gamma_hi)`` with a geometric
    cluster near 0, values and slopes taken from the law itself. A law (immutable) is sampled once
    per process: the runs of a study share its arrays (which nothing writes to).
    """
    try:
        return _compiled_hardening(law, n)
    except TypeError:  # a law that cannot be hashed: sampled every time
        return _compile_hardening(law, n)


@functools.lru_cache(maxsize=64)
def _compiled_hardening(law, n):
    return _compile_hardening(law, n)


def _compile_hardening(law, n):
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


@njit(cache=True, error_model="numpy", inline="always")
def knot_interval(x, s):
    """:func:`lumped.uniform.ppoly_interval` on the knots of :func:`compile_hardening` (uniform in
    ``s`` above the cluster at 0), found without a search: the interval the uniform spacing of the
    last knots puts ``s`` in, checked (``x[i] < s <= x[i + 1]``, the search's own convention), and
    the search itself when the check fails (the cluster, the ends, a guess off by round-off)."""
    last = x.size - 1
    j = last - int((x[last] - s) / (x[last] - x[last - 1]))
    if 1 <= j <= last and x[j - 1] < s <= x[j]:
        return j - 1, s - x[j - 1]
    return ppoly_interval(x, s)


@njit(cache=True, error_model="numpy")
def tau0_eval(x, c, G_hi, G):
    """``(tau0, dtau0/dGamma0)`` of the compiled law at ``Gamma0 = G`` (the spline's cubics are
    :func:`lumped.uniform.cubic`; the slope in ``s`` is the cubic of the derivative's coefficients)."""
    if G >= G_hi:
        i = x.size - 2
        return cubic(c[:, i], x[i + 1] - x[i]), 0.0
    s = math.sqrt(max(G, 0.0) / G_hi)
    i, d = knot_interval(x, s)
    val = cubic(c[:, i], d)
    if s > 0.0:
        der = cubic((0.0, 3.0 * c[0, i], 2.0 * c[1, i], c[2, i]), d) / (2.0 * G_hi * s)
    else:
        der = 1e300
    return val, der


@njit(cache=True, error_model="numpy", inline="always")
def tau0_taylor(x, c, j, s_n):
    """The cubic of the compiled law's interval ``j`` re-expanded about ``s = s_n``:
    ``(t0, t1, t2, t3)`` with ``tau0 = t0 + t1 u + t2 u^2 + t3 u^3`` at ``s = s_n + u``, exact
    (the same polynomial) while ``s`` stays in the interval; the return mapping iterates on ``u``
    with no square root and no search (:func:`fem.skorokhod.yield_return`)."""
    d = s_n - x[j]
    c0, c1, c2, c3 = c[0, j], c[1, j], c[2, j], c[3, j]
    return ((c0 * d + c1) * d + c2) * d + c3, (3.0 * c0 * d + 2.0 * c1) * d + c2, 3.0 * c0 * d + c1, c0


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
# elastic trial state (both bodies)
@njit(cache=True, error_model="numpy", inline="always")
def elastic_trial(s0, s1, s2, d0, d1, d2, lam, G):
    """Isotropic elastic trial stress ``sig_n + lam tr(deps) I + 2 G deps`` (principal components
    ``sig_n = (s0, s1, s2)``, ``deps = (d0, d1, d2)``; scalars, so that the element loops keep them
    in registers)."""
    tr = d0 + d1 + d2
    return s0 + lam * tr + 2.0 * G * d0, s1 + lam * tr + 2.0 * G * d1, s2 + lam * tr + 2.0 * G * d2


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


# ---------------------------------------------------------------------------------------------
# copper: Mises radial return
@njit(cache=True, error_model="numpy")
def copper_plastic(q, ep_n, G, hardening):
    """The radial return's scalar solve for a trial stress outside the surface (Mises stress ``q``):
    ``(deps_p, beta, H)``, the equivalent plastic strain increment, the factor on the deviator and the
    hardening slope at the end of the step."""
    dp = 0.0
    H = 0.0
    sy = _copper.sigma_y(0.0)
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
    return dp, 1.0 - 3.0 * G * dp / q, H


@njit(cache=True, error_model="numpy", inline="always")
def copper_yield2(ep_n, hardening):
    """``sigma_y(eps_p)^2`` of the copper at plastic strain ``ep_n`` (``sigma_y(0)^2`` without
    hardening): the Mises surface's radius squared, ``3/2 s:s <= sigma_y^2``."""
    sy = _copper.sigma_y(ep_n) if hardening else _copper.sigma_y(0.0)
    return sy * sy


@njit(cache=True, error_model="numpy", inline="always")
def mises_check(t0, t1, t2, Y2):
    """The Mises check of a trial stress ``(t0, t1, t2)`` against ``3/2 s:s <= sigma_y^2 = Y2``:
    ``(inside, m, s0, s1, s2, s:s)`` with its mean and deviatoric parts."""
    m = (t0 + t1 + t2) / 3.0
    s0, s1, s2 = t0 - m, t1 - m, t2 - m
    ss = s0 * s0 + s1 * s1 + s2 * s2
    return 1.5 * ss <= Y2, m, s0, s1, s2, ss


@njit(cache=True, error_model="numpy", inline="always")
def copper_return(t0, t1, t2, Y2, ep_n, G, hardening):
    """The radial return of a copper trial stress ``(t0, t1, t2)`` (scalars, for the element loops;
    ``Y2`` is :func:`copper_yield2` at ``ep_n``): ``(inside, sig0, sig1, sig2, p0, p1, p2, deps_p,
    beta, H, s0, s1, s2, |s|)``: the stress, the plastic strain increment, its equivalent, the factor
    ``beta`` on the trial deviator ``s``, the hardening slope ``H`` (see :func:`copper_update`);
    ``inside``: the trial stress is the answer."""
    inside, m, s0, s1, s2, ss = mises_check(t0, t1, t2, Y2)
    if inside:
        return True, t0, t1, t2, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, s0, s1, s2, math.sqrt(ss)
    ns = math.sqrt(ss)
    q = math.sqrt(1.5) * ns
    dp, beta, H = copper_plastic(q, ep_n, G, hardening)
    return (False, m + beta * s0, m + beta * s1, m + beta * s2, 1.5 * dp * s0 / q, 1.5 * dp * s1 / q,
            1.5 * dp * s2 / q, dp, beta, H, s0, s1, s2, ns)


@njit(cache=True, error_model="numpy", inline="always")
def copper_update(sig_n, ep_n, deps, E, nu, hardening, want_tangent, sig, D, depsp):
    """Radial return of the copper shell (docs/fem.md, "Copper shell"): Mises yield with the isotropic
    hardening ``sigma_y(eps_p) = 10 K sqrt(eps0 + eps_p)`` of :mod:`lumped.copper`
    (:func:`copper_return`).

    ``hardening = False`` freezes ``sigma_y`` at ``sigma_y(0)`` (elastic-perfectly-plastic copper:
    for the verification test against the classical thick-cylinder solution only; no scene key).
    Returns ``deps_p`` (equivalent plastic strain increment); writes ``sig``, ``depsp``, ``D``.
    """
    K, G = bulk_shear(E, nu)
    lam = K - 2.0 * G / 3.0
    t0, t1, t2 = elastic_trial(sig_n[0], sig_n[1], sig_n[2], deps[0], deps[1], deps[2], lam, G)
    inside, sig[0], sig[1], sig[2], depsp[0], depsp[1], depsp[2], dp, beta, H, s0, s1, s2, ns = copper_return(
        t0, t1, t2, copper_yield2(ep_n, hardening), ep_n, G, hardening)
    if inside:
        elastic_answer(t0, t1, t2, lam, G, want_tangent, sig, D)
        return 0.0
    if want_tangent:
        s = (s0, s1, s2)
        gbar = 3.0 * G / (3.0 * G + H) - (1.0 - beta)
        for i in range(3):
            for j in range(3):
                pd = (1.0 if i == j else 0.0) - 1.0 / 3.0
                D[i, j] = K + 2.0 * G * beta * pd - 2.0 * G * gbar * s[i] * s[j] / (ns * ns)
    return dp
