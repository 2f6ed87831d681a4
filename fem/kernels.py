"""Compiled element loops and the explicit central-difference stepper (fem.md, "Time integration").

Updated Lagrangian: nodes move with the material; the strain increment of a step from nodal
radii ``x0`` to ``x1`` is logarithmic, ``deps_r = ln(h1/h0)``, ``deps_theta = ln(r_c1/r_c0)``,
``deps_z = 0`` (plane strain), at the element midpoint (the quadrature point of
:mod:`fem.mesh`). Their sum is exactly ``ln(V1/V0)``: mass per element is fixed, density is
``m_e / V_e``.

Energies (per unit length) are booked by the trapezoidal rule on the stress power:
elastic ``(sig0 + sig1)/2 : (deps - deps_p) V``, plastic ``(sig0 + sig1)/2 : deps_p V``,
viscous ``-(q0 + q1)/2 tr(deps) V``; the work of ``p_c`` as ``(f0 + f1)/2 du`` at the outer node.
Their balance against the kinetic energy is the residual reported (fem.md, "What every run must
report").
"""
import math

import numpy as np
from numba import njit

from lumped.pulse import p_c

from .materials import bulk_shear, copper_update, powder_cache, powder_return, powder_update, powder_young
from .mesh import internal_force_kernel
from .viscosity import bulk_viscosity

# status codes of the compiled loops
OK, NAN, INVERTED, ZERO_POROSITY, STOP = 0, 1, 2, 3, 4
# energy slots
W_EXT, W_EL, W_PL, W_VISC, KE, TENSION, T_LAST_YIELD = range(7)
# TENSION: the largest radial or hoop stress in the powder since the caller last reset it
YIELD_TOL = 1e-12  # plastic increment per step below which a point counts as not yielding


@njit(cache=True, error_model="numpy")
def update_elements(x0, du, sig0, th0, G0, ep0, region, Eb, nu, hx, hc, G_hi, chard, want_tangent,
                    sig1, th1, G1, ep1, dplast, deps, depsp, D):
    """Constitutive update of every element from nodal radii ``x0`` to ``x0 + du``.

    The strain increments are taken from the displacement increment ``du`` itself,
    ``log1p(dh/h0)``, ``log1p(dr_c/r_c0)`` (not from differences of positions, which would lose
    digits on small steps).

    Writes the new state (``sig1``, ``th1``, ``G1``, ``ep1``), the plastic increment ``dplast``
    (``dGamma0`` for powder, ``d eps_p`` for copper), the strain and plastic strain increments and,
    if ``want_tangent``, the consistent tangents ``D`` (n, 3, 3). Returns -1, or the index of the
    first inverted element (``h <= 0``) or of a non-finite stress.
    """
    n = x0.size - 1
    tmp_s = np.empty(3)
    tmp_D = np.empty((3, 3))
    tmp_p = np.empty(3)
    de = np.empty(3)
    for e in range(n):
        h0 = x0[e + 1] - x0[e]
        rc0 = 0.5 * (x0[e + 1] + x0[e])
        dh = du[e + 1] - du[e]
        drc = 0.5 * (du[e + 1] + du[e])
        if not (h0 + dh > 0.0 and rc0 + drc > 0.0):
            return e
        de[0] = math.log1p(dh / h0)
        de[1] = math.log1p(drc / rc0)
        de[2] = 0.0
        if region[e] == 0:
            th, g, dl, dg = powder_update(sig0[e], th0[e], G0[e], de, Eb[e], nu[e], hx, hc, G_hi,
                                          want_tangent, tmp_s, tmp_D, tmp_p)
            th1[e] = th
            G1[e] = g
            ep1[e] = ep0[e]
            dplast[e] = dg
        else:
            dp = copper_update(sig0[e], ep0[e], de, Eb[e], nu[e], chard, want_tangent, tmp_s, tmp_D, tmp_p)
            th1[e] = 0.0
            G1[e] = G0[e]
            ep1[e] = ep0[e] + dp
            dplast[e] = dp
        for i in range(3):
            if not math.isfinite(tmp_s[i]):
                return e
            sig1[e, i] = tmp_s[i]
            deps[e, i] = de[i]
            depsp[e, i] = tmp_p[i]
        if want_tangent:
            for i in range(3):
                for j in range(3):
                    D[e, i, j] = tmp_D[i, j]
    return -1


@njit(cache=True, error_model="numpy")
def wave_speed(region, Eb, nu, theta, rho):
    """Longitudinal elastic wave speed ``sqrt((K + 4G/3)/rho)`` of one element."""
    E = powder_young(Eb, theta) if region == 0 else Eb
    K, G = bulk_shear(E, nu)
    return math.sqrt((K + 4.0 * G / 3.0) / rho)


@njit(cache=True, error_model="numpy")
def stable_step(x, region, Eb, nu, th, mass_e, dvol, cl, cq):
    """Smallest element step ``l / (Q + sqrt(Q^2 + c^2))`` with the viscosity's share
    ``Q = c_l c + c_q l |d_vol|`` (compression only) and ``l = h / sqrt(1 + (h/r_c)^2)`` (the hoop
    stiffness shortens it near the axis). Returns ``(dt, element)``."""
    best = 1e300
    arg = 0
    for e in range(x.size - 1):
        h = x[e + 1] - x[e]
        rc = 0.5 * (x[e + 1] + x[e])
        rho = mass_e[e] / (2.0 * math.pi * rc * h)
        c = wave_speed(region[e], Eb[e], nu[e], th[e], rho)
        ll = h / math.sqrt(1.0 + (h / rc) ** 2)
        _, Q = bulk_viscosity(rho, h, ll, c, dvol[e], dvol[e], cl, cq)
        dt = ll / (Q + math.sqrt(Q * Q + c * c))
        if dt < best:
            best = dt
            arg = e
    return best, arg


@njit(cache=True, error_model="numpy")
def explicit_steps(x, v, f, mnode, fixed, sig, th, Gm, ep, q, dvol, region, Eb, nu, mass_e,
                   hx, hc, G_hi, chard, cl, cq, cfl, p_m, T, shape, cycles, t, dt_prev, t_stop,
                   nmax, en, yflag, s_zero, dt_max, thmin, dil):
    """Central differences with lumped mass (fem.md): at most ``nmax`` steps, not beyond ``t_stop``.

    ``f`` holds the net nodal force at ``(t, x)`` on entry and is kept current; ``v`` is the
    half-step velocity. Each step: ``v += dt_mid f / m``; ``x += dt v``; constitutive update
    (as :func:`update_elements`, with the powder's moduli, ``phi``, ``1/Psi``, ``tau0`` cached per
    element and refreshed after plastic steps only); bulk viscosity
    :func:`fem.viscosity.bulk_viscosity`; new forces; energies; the next
    ``dt`` is ``cfl`` times the smallest element step of :func:`stable_step` (same formula), at
    most ``dt_max`` (what the pulse needs). Zero porosity: ``sum(m_e / (1 - theta_e))`` over the
    powder at or below ``s_zero`` (the unloaded density within its tolerance of ``rho_max``).
    ``thmin``/``dil``: per element the lowest porosity so far and the largest rise above it
    (yielding in tension).

    Returns ``(status, element, steps, t, dt_prev, dt_next)``.
    """
    n = x.size - 1
    N = x.size
    x1 = np.empty(N)
    du = np.empty(N)
    s1 = np.empty(3)
    tmpD = np.empty((3, 3))
    dp3 = np.empty(3)
    de = np.empty(3)
    sr = np.empty(n)
    st = np.empty(n)
    fi = np.empty(N)
    cK = np.empty(n)
    cG = np.empty(n)
    cph = np.empty(n)
    ciP = np.empty(n)
    ctau = np.empty(n)
    two_pi = 2.0 * math.pi
    for e in range(n):
        if region[e] == 0:
            cK[e], cG[e], cph[e], ciP[e], ctau[e] = powder_cache(th[e], Gm[e], Eb[e], nu[e], hx, hc, G_hi)
        else:
            cK[e], cG[e] = bulk_shear(Eb[e], nu[e])
            cph[e] = ciP[e] = ctau[e] = 0.0
    dt_cfl, _ = stable_step(x, region, Eb, nu, th, mass_e, dvol, cl, cq)
    dt_cfl *= cfl
    steps = 0
    dt_cfl = min(dt_cfl, dt_max)
    while steps < nmax and t < t_stop * (1.0 - 1e-14):
        dt = min(dt_cfl, t_stop - t)
        if t_stop - t - dt < 1e-3 * dt:
            dt = t_stop - t
        dt_mid = 0.5 * (dt_prev + dt)
        ok = True
        for i in range(N):
            v[i] += dt_mid * f[i] / mnode[i]
        if fixed:
            v[0] = 0.0
        for i in range(N):
            du[i] = dt * v[i]
            x1[i] = x[i] + du[i]
            if not math.isfinite(x1[i]):
                ok = False
        if not ok:
            for i in range(N):
                if not math.isfinite(x1[i]):
                    return NAN, min(i, n - 1), steps, t, dt_prev, dt
        t1 = t + dt
        yielded = False
        tmax = en[TENSION]
        svol = 0.0
        anyp = False
        best = 1e300
        for e in range(n):
            h0 = x[e + 1] - x[e]
            rc0 = 0.5 * (x[e + 1] + x[e])
            dh = du[e + 1] - du[e]
            drc = 0.5 * (du[e + 1] + du[e])
            h1 = h0 + dh
            rc1 = rc0 + drc
            if not (h1 > 0.0 and rc1 > 0.0):
                return INVERTED, e, steps, t, dt_prev, dt
            de[0] = math.log1p(dh / h0)
            de[1] = math.log1p(drc / rc0)
            de[2] = 0.0
            if region[e] == 0:
                thn, gn, dl, dpl = powder_return(sig[e], th[e], Gm[e], de, cK[e], cG[e], cph[e], ciP[e], ctau[e],
                                                 hx, hc, G_hi, False, s1, tmpD, dp3)
                if dpl > 0.0 or thn != th[e]:
                    th[e] = thn
                    Gm[e] = gn
                    cK[e], cG[e], cph[e], ciP[e], ctau[e] = powder_cache(thn, gn, Eb[e], nu[e], hx, hc, G_hi)
                    if thn < thmin[e]:
                        thmin[e] = thn
                    elif thn - thmin[e] > dil[e]:
                        dil[e] = thn - thmin[e]
                anyp = True
                svol += mass_e[e] / (1.0 - th[e])
            else:
                dpl = copper_update(sig[e], ep[e], de, Eb[e], nu[e], chard, False, s1, tmpD, dp3)
                ep[e] += dpl
            V1 = two_pi * rc1 * h1
            Vm = 2.0 * math.pi * (rc0 + 0.5 * drc) * (h0 + 0.5 * dh)
            trd = de[0] + de[1]
            d = trd / dt
            dvol[e] = d
            rho = mass_e[e] / V1
            c = math.sqrt((cK[e] + 4.0 * cG[e] / 3.0) / rho)
            ll = h1 / math.sqrt(1.0 + (h1 / rc1) ** 2)
            qn, Q = bulk_viscosity(rho, h1, ll, c, d, (trd - dp3[0] - dp3[1] - dp3[2]) / dt, cl, cq)
            dte = ll / (Q + math.sqrt(Q * Q + c * c))
            if dte < best:
                best = dte
            wel = 0.0
            wpl = 0.0
            for i in range(3):
                if not math.isfinite(s1[i]):
                    return NAN, e, steps, t, dt_prev, dt
                sm = 0.5 * (sig[e, i] + s1[i])
                wpl += sm * dp3[i]
                wel += sm * (de[i] - dp3[i])
                sig[e, i] = s1[i]
            en[W_EL] += wel * Vm
            en[W_PL] += wpl * Vm
            en[W_VISC] += -0.5 * (q[e] + qn) * trd * Vm
            q[e] = qn
            if dpl > YIELD_TOL:
                yielded = True
                yflag[e] = 1
            sr[e] = s1[0] - qn
            st[e] = s1[1] - qn
            if region[e] == 0:
                if s1[0] > tmax:
                    tmax = s1[0]
                if s1[1] > tmax:
                    tmax = s1[1]
        internal_force_kernel(x1, sr, st, fi)
        fext0 = -two_pi * x[N - 1] * p_c(t, p_m, T, shape, cycles)
        fext1 = -two_pi * x1[N - 1] * p_c(t1, p_m, T, shape, cycles)
        en[W_EXT] += 0.5 * (fext0 + fext1) * du[N - 1]
        ke = 0.0
        for i in range(N):
            f[i] = -fi[i]
            ke += 0.5 * mnode[i] * v[i] * v[i]
            x[i] = x1[i]
        f[N - 1] += fext1
        en[KE] = ke
        t = t1
        dt_prev = dt
        steps += 1
        if yielded:
            en[T_LAST_YIELD] = t
        en[TENSION] = tmax
        dt_cfl = min(cfl * best, dt_max)
        if not (math.isfinite(dt_cfl) and dt_cfl > 0.0):
            return NAN, 0, steps, t, dt_prev, dt
        if anyp and svol <= s_zero:
            return ZERO_POROSITY, -1, steps, t, dt_prev, dt_cfl
    return OK, -1, steps, t, dt_prev, dt_cfl


@njit(cache=True, error_model="numpy")
def net_force(x, sig, q, t, p_m, T, shape, cycles, f):
    """Net nodal force ``f_ext - f_int`` at ``(t, x)``; ``p_c`` on the current outer surface."""
    n = x.size - 1
    sr = np.empty(n)
    st = np.empty(n)
    for e in range(n):
        sr[e] = sig[e, 0] - q[e]
        st[e] = sig[e, 1] - q[e]
    internal_force_kernel(x, sr, st, f)
    for i in range(x.size):
        f[i] = -f[i]
    f[x.size - 1] -= 2.0 * math.pi * x[x.size - 1] * p_c(t, p_m, T, shape, cycles)


@njit(cache=True, error_model="numpy")
def tangent_force(x0, du, sig1, D, K_lo, K_di, K_up, fi):
    """Internal force at ``x1 = x0 + du`` and its consistent tangent ``d f_int / d x1`` (tridiagonal:
    ``K_lo[i] = K[i+1, i]``, ``K_di``, ``K_up[i] = K[i, i+1]``) for the implicit integrator.

    ``f_a = 2 pi (-r_c s_r + s_t h/2)``, ``f_b = 2 pi (r_c s_r + s_t h/2)`` with ``s`` depending on
    ``deps_r = ln(h/h0)``, ``deps_theta = ln(r_c/r_c0)`` through the tangent ``D``."""
    n = x0.size - 1
    two_pi = 2.0 * math.pi
    fi[:] = 0.0
    K_lo[:] = 0.0
    K_di[:] = 0.0
    K_up[:] = 0.0
    for e in range(n):
        h = x0[e + 1] - x0[e] + du[e + 1] - du[e]
        rc = 0.5 * (x0[e + 1] + x0[e]) + 0.5 * (du[e + 1] + du[e])
        sr, stt = sig1[e, 0], sig1[e, 1]
        fi[e] += two_pi * (-rc * sr + 0.5 * h * stt)
        fi[e + 1] += two_pi * (rc * sr + 0.5 * h * stt)
        # derivatives wrt x_a (j = 0) and x_b (j = 1)
        for j in range(2):
            dh = -1.0 if j == 0 else 1.0
            der = dh / h
            det = 0.5 / rc
            dsr = D[e, 0, 0] * der + D[e, 0, 1] * det
            dst = D[e, 1, 0] * der + D[e, 1, 1] * det
            dfa = two_pi * (-0.5 * sr - rc * dsr + 0.5 * h * dst + 0.5 * stt * dh)
            dfb = two_pi * (0.5 * sr + rc * dsr + 0.5 * h * dst + 0.5 * stt * dh)
            if j == 0:
                K_di[e] += dfa
                K_lo[e] += dfb  # K[e+1, e]
            else:
                K_up[e] += dfa  # K[e, e+1]
                K_di[e + 1] += dfb
