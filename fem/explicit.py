"""Explicit central differences with a lumped mass matrix (docs/fem.md, "Time integration"): the
primary integrator.

Each step: ``v += dt_mid f / m`` (half-step velocities); contact impulses (:mod:`fem.contact`);
``x += dt v``; constitutive update of every element (the powder's moduli, ``phi``, ``1/Psi``,
``tau0`` cached per element and refreshed after plastic steps only); artificial bulk viscosity
(:func:`fem.elements.bulk_viscosity`); new forces; energies. The next ``dt`` is ``cfl`` times the
smallest :func:`fem.elements.element_step` (viscosity and hoop terms included), at most
``dt_max`` (what the pulse needs).

Energies (per unit length) are booked by the trapezoidal rule on the stress power: elastic
``(sig0 + sig1)/2 : (deps - deps_p) V``, plastic ``(sig0 + sig1)/2 : deps_p V``, viscous
``-(q0 + q1)/2 tr(deps) V``; the work of ``p_c`` as ``(f0 + f1)/2 du`` at the outer node; contact
impacts as :mod:`fem.contact` says. Their balance against the kinetic energy is the residual
reported (docs/fem.md, "What every run must report").
"""
import math
from collections import namedtuple

import numpy as np
from numba import njit

from lumped.pulse import p_c

from .contact import explicit_contacts, gaps_of
from .elements import (
    YIELD_TOL,
    Law,
    Points,
    bulk_viscosity,
    element_rate2,
    inverts,
    left_node,
    log_strains,
    net_force,
    stable_step,
)
from .materials import bulk_shear, copper_return, copper_yield2, elastic_trial, mises_check
from .mesh import POWDER
from .result import HISTORY_KEYS, loaded_of, unloaded_of, zero_porosity_sum
from .series import LOG1P_SERIES, log1p_series
from .skorokhod import PowderPoint, powder_point, powder_yield, spline_start, yield_check
from .status import INVERTED, KE, NAN, OK, T_LAST_YIELD, TENSION, W_EL, W_EXT, W_PL, W_VISC, ZERO_POROSITY
from .stepper import Stepper, StepReport

#: The explicit integrator's numbers: viscosity coefficients, ``cfl``, the longest step, and the
#: zero-porosity threshold on ``sum(m_e / (1 - theta_e))`` (:func:`fem.result.zero_porosity_sum`).
Numerics = namedtuple("Numerics", "cl cq cfl dt_max s_zero")
#: The run's mutable arrays besides the material state: nodal ``x``, half-step ``v``, net force
#: ``f``; per element viscosity ``q``, ``yflag`` (yielded since the last frame), ``thmin`` (lowest
#: porosity so far), ``dil`` (largest rise above it); ``en`` (energy slots of :mod:`fem.status`);
#: the stepper's: ``x1`` (work space for the nodal radii at the end of a step), ``imn`` (the
#: reciprocals of the nodal masses).
Fields = namedtuple("Fields", "x v f q yflag thmin dil en x1 imn")
#: The steps' arrays besides :data:`Fields`: the per element cache ``C`` (:data:`N_CACHE` rows),
#: the stresses ``S`` as a ``(3, n)`` array, the work space ``W`` (:data:`N_WORK` rows), the rows
#: ``hist`` the history samples go into.
Work = namedtuple("Work", "C S W hist")
#: Where a call of the steps starts and how far it may go: ``step0`` steps of the run done, time
#: ``t``, the previous step ``dt_prev``, the next one at most ``dt_cfl``; not beyond ``t_stop``, at
#: most ``nmax`` steps.
Clock = namedtuple("Clock", "step0 t dt_prev dt_cfl t_stop nmax")

#: Rows of the explicit steps' per element cache (an ``(N_CACHE, n)`` array kept by the stepper,
#: one column per element): what changes only when the element yields, refreshed then: moduli
#: ``K``, ``G``, ``LAM = K - 2 G / 3``, ``M = K + 4 G / 3`` (longitudinal); ``Y2``, the yield
#: surface's radius squared (the powder's ``(1 - theta) tau0^2``, the copper's ``sigma_y^2``); the
#: powder's ``phi``, ``1/phi``, ``1/Psi``, ``tau0``, ``sqrt(1 - theta)`` and
#: ``W = m_e / (1 - theta)`` (its share of the zero-porosity sum; 0 in the shell); ``IM = 1/m_e``;
#: where the powder's compiled hardening law stands (``S``, the interval ``J``, the cubic's ``T1..T3``:
#: :func:`fem.skorokhod.spline_start`); and the element's ``1/h`` and ``1/r_c`` at the current radii
#: (``IH``, ``IRC``, every step).
(C_K, C_G, C_LAM, C_M, C_Y2, C_PH, C_IPH, C_IPS, C_TAU, C_SQ1T, C_W, C_IM, C_S, C_J, C_T1, C_T2, C_T3, C_IH,
 C_IRC) = range(19)
N_CACHE = 19
#: Rows of the steps' work space (``(N_WORK, n)``, one column per element, the values of the step
#: under way): the strain increments ``D0``, ``D1``; the new stress ``N0..N2``; the plastic strain
#: increment ``P0..P2`` and its measure ``DPL`` (``dGamma0`` or ``d eps_p``); ``FLAG`` (1: the trial
#: stress yields, +2: a strain increment beyond the series of :func:`fem.series.log1p_series`).
(W_D0, W_D1, W_N0, W_N1, W_N2, W_P0, W_P1, W_P2, W_DPL, W_FLAG) = range(10)
N_WORK = 10


@njit(cache=True, error_model="numpy", inline="always")
def cached_point(C, e):
    """The :data:`fem.skorokhod.PowderPoint` of powder element ``e`` from the cache ``C``."""
    return PowderPoint(C[C_K, e], C[C_G, e], C[C_LAM, e], C[C_PH, e], C[C_IPH, e], C[C_IPS, e], C[C_TAU, e],
                       C[C_Y2, e], C[C_SQ1T, e], C[C_S, e], int(C[C_J, e]), C[C_T1, e], C[C_T2, e],
                       C[C_T3, e])


@njit(cache=True, error_model="numpy", inline="always")
def store_powder(C, e, P, m_e, theta):
    """Write a powder point's :data:`fem.skorokhod.PowderPoint` ``P`` (porosity ``theta``, element
    mass ``m_e``) into column ``e`` of the cache ``C``."""
    C[C_K, e], C[C_G, e], C[C_LAM, e], C[C_M, e] = P.K, P.G, P.lam, P.K + 4.0 * P.G / 3.0
    C[C_PH, e], C[C_IPH, e], C[C_IPS, e], C[C_TAU, e] = P.ph, P.iph, P.iPs, P.tau
    C[C_Y2, e], C[C_SQ1T, e], C[C_W, e] = P.R2, P.sq1t, m_e / (1.0 - theta)
    C[C_S, e], C[C_J, e], C[C_T1, e], C[C_T2, e], C[C_T3, e] = P.s, float(P.j), P.T1, P.T2, P.T3


@njit(cache=True, error_model="numpy", inline="always")
def refresh_powder(C, e, theta, s, j, Eb, nu, mass_e, hx, hc, G_hi):
    """The cache ``C`` of powder element ``e`` after a plastic step to porosity ``theta``, its
    hardening at ``s`` in the law's interval ``j`` (:func:`fem.skorokhod.powder_point`; ``Eb``,
    ``nu``, ``mass_e`` the elements' of :data:`fem.elements.Body`; ``hx``, ``hc``, ``G_hi`` the
    law's, :data:`fem.elements.Law`)."""
    store_powder(C, e, powder_point(theta, s, j, Eb[e], nu[e], hx, hc, G_hi), mass_e[e], theta)


@njit(cache=True, error_model="numpy")
def start_cache(C, x, pt, body, law):
    """The cache ``C`` of every element from the material state ``pt`` at nodal radii ``x``."""
    for e in range(body.region.size):
        if body.region[e] == POWDER:
            s, j = spline_start(pt.Gm[e], law.x, law.c, law.G_hi)[:2]
            P = powder_point(pt.th[e], s, j, body.Eb[e], body.nu[e], law.x, law.c, law.G_hi)
            store_powder(C, e, P, body.mass_e[e], pt.th[e])
        else:
            K, G = bulk_shear(body.Eb[e], body.nu[e])
            C[C_K, e], C[C_G, e], C[C_LAM, e], C[C_M, e] = K, G, K - 2.0 * G / 3.0, K + 4.0 * G / 3.0
            C[C_Y2, e] = copper_yield2(pt.ep[e], body.copper_hardening)
            for k in (C_PH, C_IPH, C_IPS, C_TAU, C_SQ1T, C_W, C_S, C_J, C_T1, C_T2, C_T3):
                C[k, e] = 0.0
        C[C_IM, e] = 1.0 / body.mass_e[e]
        a = left_node(e, body.split)
        C[C_IH, e] = 1.0 / (x[a + 1] - x[a])
        C[C_IRC, e] = 1.0 / (0.5 * (x[a + 1] + x[a]))


@njit(cache=True, error_model="numpy", inline="always")
def _geometry(x, v, dt, a):
    """Length, midpoint radius and their increments ``(h0, rc0, dh, drc)`` of the element on nodes
    ``a``, ``a + 1`` over a step ``dt`` at the half-step velocities ``v``."""
    xa, xb = x[a], x[a + 1]
    ua, ub = dt * v[a], dt * v[a + 1]
    return xb - xa, 0.5 * (xb + xa), ub - ua, 0.5 * (ub + ua)


@njit(cache=True, error_model="numpy", inline="always")
def _strain_pass(e0, e1, off, x, v, dt, C, W):
    """The strain increments (the series, :func:`fem.series.log1p_series`) of the elements
    ``e0 <= e < e1`` of one body (nodes ``e + off``, ``e + off + 1``) into ``W``, ``FLAG`` 2 where
    one is beyond the series (0 elsewhere). Returns how many invert. A loop of its own, apart from
    the trial stresses (:func:`_trial_pass`): a short body, so that the series' chains of
    multiply-adds of several elements are under way at once (the two in one loop took a sixth
    more of the whole step's time, measured at 100-400 powder elements)."""
    inverted = 0
    for e in range(e0, e1):
        h0, rc0, dh, drc = _geometry(x, v, dt, e + off)
        inverted += inverts(h0, rc0, dh, drc)
        rh, rr = dh * C[C_IH, e], drc * C[C_IRC, e]
        W[W_D0, e], W[W_D1, e] = log1p_series(rh), log1p_series(rr)
        W[W_FLAG, e] = 2.0 if max(abs(rh), abs(rr)) >= LOG1P_SERIES else 0.0
    return inverted


@njit(cache=True, error_model="numpy", inline="always")
def _trial_pass(e0, e1, powder, C, S, W):
    """The elements ``e0 <= e < e1`` of one body (``powder``: its material), their strain
    increments in ``W`` (:func:`_strain_pass`): elastic trial stress, yield check, into ``W`` with
    no plastic increment (``FLAG`` +1 where the trial stress yields)."""
    for e in range(e0, e1):
        d0, d1 = W[W_D0, e], W[W_D1, e]
        n0, n1, n2 = elastic_trial(S[0, e], S[1, e], S[2, e], d0, d1, 0.0, C[C_LAM, e], C[C_G, e])
        if powder:
            inside = yield_check(n0, n1, n2, C[C_IPH, e], C[C_IPS, e], C[C_Y2, e])[0]
        else:
            inside = mises_check(n0, n1, n2, C[C_Y2, e])[0]
        W[W_N0, e], W[W_N1, e], W[W_N2, e] = n0, n1, n2
        W[W_P0, e] = W[W_P1, e] = W[W_P2, e] = W[W_DPL, e] = 0.0
        W[W_FLAG, e] += 0.0 if inside else 1.0


@njit(cache=True, error_model="numpy", inline="always")
def _finish_pass(e0, e1, off, powder, x, v, x1, dt, i_dt, mass_e, cl, cq, q, C, S, W, f, acc):
    """The rest of the step for the elements ``e0 <= e < e1`` of one body (see
    :func:`_strain_pass`; ``powder``: its material), their new stress in ``W``: artificial viscosity,
    stable rate, energy increments, the stress and viscosity stored, ``1/h``, ``1/r_c`` at the new
    radii into ``C``, and the sums over the elements, in element order, carried in ``acc = (rate2,
    w_pl, w_el, w_visc, tension, svol)`` (the largest :func:`fem.elements.element_rate2`; the
    energies; the powder's largest principal stress and its ``sum(m_e / (1 - theta_e))``); the
    body's net nodal forces ``-f_int`` into ``f`` (nodes ``e0 + off .. e1 + off``, each node's two
    contributions in element order, as the assembly adds them). Returns ``(bad, acc)``, ``bad``
    how many have a non-finite stress."""
    two_pi = 2.0 * math.pi
    i_two_pi = 1.0 / two_pi
    best, w_pl, w_el, w_visc, tmax, svol = acc
    bad = 0
    ab = 0.0  # the previous element's force terms fa + fb
    for e in range(e0, e1):
        a = e + off
        h0, rc0, dh, drc = _geometry(x, v, dt, a)
        xa1, xb1 = x1[a], x1[a + 1]
        hx1 = xb1 - xa1
        rcx1 = 0.5 * (xb1 + xa1)
        inv = 1.0 / (hx1 * rcx1)
        ih1 = rcx1 * inv
        irc1 = hx1 * inv
        C[C_IH, e], C[C_IRC, e] = ih1, irc1
        h1 = h0 + dh
        V1 = two_pi * (rc0 + drc) * h1
        Vm = two_pi * (rc0 + 0.5 * drc) * (h0 + 0.5 * dh)
        d0, d1 = W[W_D0, e], W[W_D1, e]
        n0, n1, n2 = W[W_N0, e], W[W_N1, e], W[W_N2, e]
        p0, p1, p2 = W[W_P0, e], W[W_P1, e], W[W_P2, e]
        bad += not (math.isfinite(n0) and math.isfinite(n1) and math.isfinite(n2))
        trd = d0 + d1
        d = trd * i_dt
        c2 = C[C_M, e] * V1 * C[C_IM, e]
        c = math.sqrt(c2) if d < 0.0 else 0.0  # only compression needs the wave speed itself
        qn = bulk_viscosity(mass_e[e] * irc1 * i_two_pi, h1, c, d, (trd - p0 - p1 - p2) * i_dt, cl, cq)
        best = max(best, element_rate2(ih1, hx1 * irc1, c, c2, d, cl, cq))
        o0, o1, o2 = S[0, e], S[1, e], S[2, e]
        sm0, sm1, sm2 = 0.5 * (o0 + n0), 0.5 * (o1 + n1), 0.5 * (o2 + n2)
        w_pl += (sm0 * p0 + sm1 * p1 + sm2 * p2) * Vm
        w_el += (sm0 * (d0 - p0) + sm1 * (d1 - p1) - sm2 * p2) * Vm
        w_visc -= 0.5 * (q[e] + qn) * trd * Vm
        S[0, e], S[1, e], S[2, e] = n0, n1, n2
        q[e] = qn
        if powder:
            tmax = max(tmax, n0, n1)
            svol += C[C_W, e]
        # nodal forces -f_int (fem.mesh.internal_force_kernel) at the end of the step
        fa = two_pi * rcx1 * (n0 - qn)
        fb = math.pi * hx1 * (n1 - qn)
        f[a] = -(fb - fa) if e == e0 else -ab - (fb - fa)
        ab = fa + fb
    if e1 > e0:
        f[e1 + off] = -ab
    return bad, (best, w_pl, w_el, w_visc, tmax, svol)


#: What the steps sample for the run's history (:class:`fem.solver.History`) every ``every`` steps
#: (``every = 0``: nothing): ``i_R``, the powder's outer node; ``n_powder``, its elements (the
#: first ones); ``left`` (:attr:`fem.model.Model.left`); ``rho_max``.
Sampling = namedtuple("Sampling", "every i_R n_powder left rho_max")


@njit(cache=True, error_model="numpy", inline="always")
def _sample(row, t, pc, x, S, th, dil, en, mass_e, body, smp):
    """One history sample (:data:`fem.result.HISTORY_KEYS`) into ``row``; the running tension is
    reset, as :meth:`fem.solver.History.record` does."""
    n = body.region.size
    N = x.size
    row[0], row[1], row[2], row[3] = t, x[smp.i_R], x[N - 1], pc
    row[4], row[5], row[6] = en[KE], en[W_EXT], S[0, 0]
    if smp.n_powder > 0:
        row[7] = unloaded_of(mass_e[:smp.n_powder], th[:smp.n_powder], smp.rho_max)
        row[8] = loaded_of(mass_e[:smp.n_powder], x, smp.left[:smp.n_powder])
    else:
        row[7] = row[8] = math.nan
    row[9] = max(en[TENSION], 0.0)
    en[TENSION] = 0.0
    dmax = dil[0]
    for e in range(1, n):
        dmax = max(dmax, dil[e])
    row[10] = dmax
    row[11], row[12] = gaps_of(x, body.inner, body.r_rod, body.split, n)


@njit(cache=True, error_model="numpy", _nrt=False)
def explicit_steps(fl, wk, pt, body, law, load, num, smp, clk):
    """At most ``clk.nmax`` central-difference steps, not beyond ``clk.t_stop`` (see the module;
    ``clk``: :data:`Clock`), the first of at most ``clk.dt_cfl``; every ``smp.every`` steps of the
    run (``clk.step0`` done before) a history sample into the next row of ``wk.hist``
    (:data:`Sampling`, :func:`_sample`).

    ``fl``: :data:`Fields` (``f`` holds the net nodal force at ``(t, x)`` on entry and is kept
    current); ``wk``: :data:`Work` (the cache ``C`` of the state, kept current; ``S`` the state's
    stresses); ``pt``: :data:`fem.elements.Points` (its stresses unused: ``wk.S`` is the state
    here); ``load``: the pulse, :data:`lumped.pulse.Load`. Zero porosity: ``sum(m_e / (1 -
    theta_e))`` over the powder at or below ``num.s_zero``.

    Each step: the nodes; per body, one loop over its elements for the strain increments
    (:func:`_strain_pass`), then one for the trial stresses and yield checks (:func:`_trial_pass`;
    both without branches or calls); one loop over the elements that yield
    (the return mappings, their caches refreshed) or whose strain increment is beyond the series,
    a powder point's cache refreshed (:func:`refresh_powder`) after the next yielding point's
    return mapping, the last one's after the loop (the two, independent, are under way at once);
    per body a loop for viscosity, stable step, energies, the sums over the elements (in element
    order) and the nodal forces (:func:`_finish_pass`). Every element is in the same body's
    material throughout (the powder elements first, :mod:`fem.model`).

    Compiled without the runtime's reference counting (``_nrt=False``): the steps allocate no
    array (their slices are views of the caller's arrays, which the caller holds). With it, the
    inlined return mapping kept counts on the law's arrays around its loops, a dozen atomic
    increments and decrements per yielding point, each a call and a barrier to the memory
    accesses after it, which also kept one point's return mapping and the last one's cache refresh
    from overlapping.

    Returns ``(status, element, steps, t, dt_prev, dt_cfl, samples)``, ``dt_cfl`` the next step's.
    """
    x, v, f, q, en, x1, imn = fl.x, fl.v, fl.f, fl.q, fl.en, fl.x1, fl.imn
    C, S, W, hist = wk.C, wk.S, wk.W, wk.hist
    step0, t, dt_prev, dt_cfl, t_stop, nmax = clk
    yflag, thmin, dil = fl.yflag, fl.thmin, fl.dil
    th, Gm, ep = pt.th, pt.Gm, pt.ep
    region, Eb, nu, split = body.region, body.Eb, body.nu, body.split
    mass_e, mnode = body.mass_e, body.mass_node
    hx, hc, G_hi = law.x, law.c, law.G_hi
    cl, cq = num.cl, num.cq
    hardening = body.copper_hardening
    n = region.size
    N = x.size
    two_pi = 2.0 * math.pi
    b1 = min(split, n)  # body 1: elements 0 .. b1 - 1 on nodes e, e + 1; body 2: b1 .. n - 1 on e + 1, e + 2
    powder1 = region[0] == POWDER
    powder2 = b1 < n and region[b1] == POWDER
    n_powder = b1 * powder1 + (n - b1) * powder2
    ip = min(split, N - 2)  # the powder's interface node (unused without a second body)
    fext0 = -two_pi * x[N - 1] * p_c(t, load)
    steps = 0
    ns = 0  # history samples taken
    while steps < nmax and t < t_stop * (1.0 - 1e-14):
        dt = min(dt_cfl, t_stop - t)
        if t_stop - t - dt < 1e-3 * dt:
            dt = t_stop - t
        i_dt = 1.0 / dt
        dt_mid = 0.5 * (dt_prev + dt)
        v_inner, v_p, v_s = v[0], v[ip], v[ip + 1]
        for i in range(N):
            v[i] += dt_mid * f[i] * imn[i]
        explicit_contacts(x, v, v_inner, v_p, v_s, body, dt, en)
        finite = 0
        for i in range(N):
            x1[i] = x[i] + dt * v[i]
            finite += math.isfinite(x1[i])
        if finite < N:
            for i in range(N):
                if not math.isfinite(x1[i]):
                    return NAN, min(i, n - 1), steps, t, dt_prev, dt_cfl, ns
        t1 = t + dt
        inverted = _strain_pass(0, b1, 0, x, v, dt, C, W)
        inverted += _strain_pass(b1, n, 1, x, v, dt, C, W)
        if inverted:
            for e in range(n):
                h0, rc0, dh, drc = _geometry(x, v, dt, left_node(e, split))
                if inverts(h0, rc0, dh, drc):
                    return INVERTED, e, steps, t, dt_prev, dt_cfl, ns
        _trial_pass(0, b1, powder1, C, S, W)
        _trial_pass(b1, n, powder2, C, S, W)
        yielded = False
        pend = -1  # the powder element whose cache refresh waits for the next one's return mapping
        pend_th, pend_s, pend_j = 0.0, 0.0, 0
        for e in range(n):  # the elements that yield (or strain beyond the series)
            flag = W[W_FLAG, e]
            if flag == 0.0:
                continue
            powder = region[e] == POWDER
            o0, o1, o2 = S[0, e], S[1, e], S[2, e]
            if flag >= 2.0:  # the strain increments by math.log1p, the trial and its check again
                h0, rc0, dh, drc = _geometry(x, v, dt, left_node(e, split))
                d0, d1 = log_strains(dh * C[C_IH, e], drc * C[C_IRC, e])
                n0, n1, n2 = elastic_trial(o0, o1, o2, d0, d1, 0.0, C[C_LAM, e], C[C_G, e])
                W[W_D0, e], W[W_D1, e], W[W_N0, e], W[W_N1, e], W[W_N2, e] = d0, d1, n0, n1, n2
            d0, d1 = W[W_D0, e], W[W_D1, e]
            n0, n1, n2 = W[W_N0, e], W[W_N1, e], W[W_N2, e]
            if powder:
                inside, m, s0, s1, s2, ss = yield_check(n0, n1, n2, C[C_IPH, e], C[C_IPS, e], C[C_Y2, e])
                if inside:
                    continue
                n0, n1, n2, p0, p1, p2, thn, gn, dpl, s_new, j_new = powder_yield(
                    o0, o1, o2, m, s0, s1, s2, ss, th[e], Gm[e], d0, d1, 0.0, cached_point(C, e), hx, hc,
                    G_hi)
                th[e] = thn
                Gm[e] = gn
                if pend >= 0:
                    refresh_powder(C, pend, pend_th, pend_s, pend_j, Eb, nu, mass_e, hx, hc, G_hi)
                pend, pend_th, pend_s, pend_j = e, thn, s_new, j_new
                if thn < thmin[e]:
                    thmin[e] = thn
                elif thn - thmin[e] > dil[e]:
                    dil[e] = thn - thmin[e]
            else:
                out = copper_return(n0, n1, n2, C[C_Y2, e], ep[e], C[C_G, e], hardening)
                if out[0]:
                    continue
                n0, n1, n2, p0, p1, p2, dpl = out[1:8]
                ep[e] += dpl
                C[C_Y2, e] = copper_yield2(ep[e], hardening)
            W[W_N0, e], W[W_N1, e], W[W_N2, e] = n0, n1, n2
            W[W_P0, e], W[W_P1, e], W[W_P2, e], W[W_DPL, e] = p0, p1, p2, dpl
            if dpl > YIELD_TOL:
                yielded = True
                yflag[e] = 1
        if pend >= 0:
            refresh_powder(C, pend, pend_th, pend_s, pend_j, Eb, nu, mass_e, hx, hc, G_hi)
        acc = (0.0, en[W_PL], en[W_EL], en[W_VISC], en[TENSION], 0.0)
        bad, acc = _finish_pass(0, b1, 0, powder1, x, v, x1, dt, i_dt, mass_e, cl, cq, q, C, S, W, f, acc)
        bad2, acc = _finish_pass(b1, n, 1, powder2, x, v, x1, dt, i_dt, mass_e, cl, cq, q, C, S, W, f, acc)
        if bad + bad2:
            for e in range(n):
                if not (math.isfinite(S[0, e]) and math.isfinite(S[1, e]) and math.isfinite(S[2, e])):
                    return NAN, e, steps, t, dt_prev, dt_cfl, ns
        best, en[W_PL], en[W_EL], en[W_VISC], en[TENSION], svol = acc
        pc1 = p_c(t1, load)
        fext1 = -two_pi * x1[N - 1] * pc1
        en[W_EXT] += 0.5 * (fext0 + fext1) * (dt * v[N - 1])
        fext0 = fext1
        ke = 0.0
        for i in range(N):
            ke += 0.5 * mnode[i] * v[i] * v[i]
            x[i] = x1[i]
        f[N - 1] += fext1
        en[KE] = ke
        t = t1
        dt_prev = dt
        steps += 1
        if yielded:
            en[T_LAST_YIELD] = t
        dt_cfl = min(num.cfl / math.sqrt(best), num.dt_max)
        if smp.every > 0 and (step0 + steps) % smp.every == 0 and ns < hist.shape[0]:
            _sample(hist[ns], t, pc1, x, S, th, dil, en, mass_e, body, smp)
            ns += 1
        if not (math.isfinite(dt_cfl) and dt_cfl > 0.0):
            return NAN, 0, steps, t, dt_prev, dt_cfl, ns
        if n_powder > 0 and svol <= num.s_zero:
            return ZERO_POROSITY, -1, steps, t, dt_prev, dt_cfl, ns
    return OK, -1, steps, t, dt_prev, dt_cfl, ns


class ExplicitStepper(Stepper):
    """Central differences on a :class:`fem.model.Model` (state: the run's
    :class:`fem.stepper.State`; the stepper keeps the bundles and the previous step)."""

    name = "explicit"

    def __init__(self, model, settings, dt_max):
        self.model = model
        self.body = model.body()
        self.law = Law(*model.hardening)
        self.load = model.pulse  # p_c(t): a lumped.pulse.Load
        self.num = Numerics(settings.viscosity_linear, settings.viscosity_quadratic, settings.cfl, dt_max,
                            zero_porosity_sum(model))
        self.dt_prev = 0.0

    def start(self, state):
        """Net force, the cache and the first step at the state's time."""
        m = self.model
        if not (np.all(m.region[:m.split] == m.region[0]) and np.all(m.region[m.split:] == m.region[-1])):
            raise ValueError("fem.explicit: each body must be of one material")
        net_force(state.x, m.split, state.sig, state.q, p_c(state.t, m.pulse), state.f)
        n = m.n_elements
        self.cache = np.empty((N_CACHE, n))
        self.work = np.empty((N_WORK, n))
        self.x1 = np.empty(state.x.size)
        self.imn = 1.0 / m.mass_node
        self.hist = np.empty((0, len(HISTORY_KEYS)))
        start_cache(self.cache, state.x, self._points(state), self.body, self.law)
        dt, _ = stable_step(state.x, self.body, state.th, state.dvol, self.num.cl, self.num.cq)
        self.dt_cfl = min(self.num.cfl * dt, self.num.dt_max)

    @staticmethod
    def _points(state):
        return Points(state.sig, state.th, state.Gm, state.ep)

    def advance(self, state, t_stop, nmax, history=None):
        """Up to ``nmax`` steps, not beyond ``t_stop`` (:meth:`fem.stepper.Stepper.advance`), the
        history samples taken in the steps themselves."""
        fl = Fields(state.x, state.v, state.f, state.q, state.yflag, state.thmin, state.dil, state.en,
                    self.x1, self.imn)
        S = np.ascontiguousarray(state.sig.T)
        every = history.every if history is not None else 0
        rows = nmax // every + 2 if every else 0
        if self.hist.shape[0] < rows:
            self.hist = np.empty((rows, len(HISTORY_KEYS)))
        m = self.model
        smp = Sampling(every, m.n_powder_nodes, int(np.count_nonzero(m.powder)), m.left, float(m.rho_max))
        clk = Clock(int(state.steps), float(state.t), float(self.dt_prev), float(self.dt_cfl), float(t_stop),
                    int(nmax))
        wk = Work(self.cache, S, self.work, self.hist)
        status, e, k, t, self.dt_prev, self.dt_cfl, ns = explicit_steps(
            fl, wk, self._points(state), self.body, self.law, self.load, self.num, smp, clk)
        state.sig[:] = S.T
        state.steps += k
        state.t = t
        if ns:
            history.extend(self.hist[:ns])
        if status == OK and not (np.all(np.isfinite(state.x)) and np.all(np.isfinite(state.en))):
            return StepReport.of(NAN, int(np.argmax(~np.isfinite(state.x[:-1]))))
        return StepReport.of(status, e)
