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

from .contact import explicit_contacts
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
from .materials import bulk_shear, copper_return, copper_yield2, elastic_trial, tau0_eval
from .mesh import POWDER
from .result import zero_porosity_sum
from .skorokhod import PowderPoint, powder_point, powder_yield, yield_check
from .status import INVERTED, KE, NAN, OK, T_LAST_YIELD, TENSION, W_EL, W_EXT, W_PL, W_VISC, ZERO_POROSITY
from .stepper import Stepper, StepReport

#: The pressure ``p_c(t)`` of the scene (:func:`lumped.pulse.p_c`).
Load = namedtuple("Load", "p_m T shape cycles")
#: The explicit integrator's numbers: viscosity coefficients, ``cfl``, the longest step, and the
#: zero-porosity threshold on ``sum(m_e / (1 - theta_e))`` (:func:`fem.result.zero_porosity_sum`).
Numerics = namedtuple("Numerics", "cl cq cfl dt_max s_zero")
#: The run's mutable arrays besides the material state: nodal ``x``, half-step ``v``, net force
#: ``f``; per element viscosity ``q``, ``yflag`` (yielded since the last frame), ``thmin`` (lowest
#: porosity so far), ``dil`` (largest rise above it); ``en`` (energy slots of :mod:`fem.status`);
#: ``x1``, the stepper's work space for the nodal radii at the end of a step.
Fields = namedtuple("Fields", "x v f q yflag thmin dil en x1")

#: Columns of the explicit steps' per element cache (an ``(n, N_CACHE)`` array kept by the stepper,
#: one row per element): what changes only when the element yields, refreshed then: moduli ``K``,
#: ``G``, ``LAM = K - 2 G / 3``, ``M = K + 4 G / 3`` (longitudinal); ``Y2``, the yield surface's
#: radius squared (the powder's ``(1 - theta) tau0^2``, the copper's ``sigma_y^2``); the powder's
#: ``phi``, ``1/phi``, ``1/Psi``, ``tau0``, ``sqrt(1 - theta)`` and ``W = m_e / (1 - theta)`` (its
#: share of the zero-porosity sum; 0 in the shell); ``IM = 1/m_e``; and the element's ``1/h`` and
#: ``1/r_c`` at the current radii (``IH``, ``IRC``, every step).
C_K, C_G, C_LAM, C_M, C_Y2, C_PH, C_IPH, C_IPS, C_TAU, C_SQ1T, C_W, C_IM, C_IH, C_IRC = range(14)
N_CACHE = 14


@njit(cache=True, error_model="numpy", inline="always")
def cached_point(C, e):
    """The :data:`fem.skorokhod.PowderPoint` of powder element ``e`` from the cache ``C``."""
    return PowderPoint(C[e, C_K], C[e, C_G], C[e, C_LAM], C[e, C_PH], C[e, C_IPH], C[e, C_IPS], C[e, C_TAU],
                       C[e, C_Y2], C[e, C_SQ1T])


@njit(cache=True, error_model="numpy", inline="always")
def store_powder(C, e, P, m_e, theta):
    """Write a powder point's :data:`fem.skorokhod.PowderPoint` ``P`` (porosity ``theta``, element
    mass ``m_e``) into row ``e`` of the cache ``C``."""
    C[e, C_K], C[e, C_G], C[e, C_LAM], C[e, C_M] = P.K, P.G, P.lam, P.K + 4.0 * P.G / 3.0
    C[e, C_PH], C[e, C_IPH], C[e, C_IPS], C[e, C_TAU] = P.ph, P.iph, P.iPs, P.tau
    C[e, C_Y2], C[e, C_SQ1T], C[e, C_W] = P.R2, P.sq1t, m_e / (1.0 - theta)


@njit(cache=True, error_model="numpy")
def start_cache(C, x, pt, body, law):
    """The cache ``C`` of every element from the material state ``pt`` at nodal radii ``x``."""
    for e in range(body.region.size):
        if body.region[e] == POWDER:
            tau, _ = tau0_eval(law.x, law.c, law.G_hi, pt.Gm[e])
            P = powder_point(pt.th[e], tau, body.Eb[e], body.nu[e])
            store_powder(C, e, P, body.mass_e[e], pt.th[e])
        else:
            K, G = bulk_shear(body.Eb[e], body.nu[e])
            C[e, C_K], C[e, C_G], C[e, C_LAM], C[e, C_M] = K, G, K - 2.0 * G / 3.0, K + 4.0 * G / 3.0
            C[e, C_Y2] = copper_yield2(pt.ep[e], body.copper_hardening)
            for k in (C_PH, C_IPH, C_IPS, C_TAU, C_SQ1T, C_W):
                C[e, k] = 0.0
        C[e, C_IM] = 1.0 / body.mass_e[e]
        a = left_node(e, body.split)
        C[e, C_IH] = 1.0 / (x[a + 1] - x[a])
        C[e, C_IRC] = 1.0 / (0.5 * (x[a + 1] + x[a]))


@njit(cache=True, error_model="numpy")
def explicit_steps(fl, pt, C, body, law, load, num, t, dt_prev, dt_cfl, t_stop, nmax):
    """At most ``nmax`` central-difference steps, not beyond ``t_stop`` (see the module), the first
    of at most ``dt_cfl``.

    ``fl``: :data:`Fields` (``f`` holds the net nodal force at ``(t, x)`` on entry and is kept
    current); ``pt``: :data:`fem.elements.Points`; ``C``: the cache (:data:`N_CACHE` columns) of
    ``pt`` and ``x``, kept current. Zero porosity: ``sum(m_e / (1 - theta_e))`` over the powder at
    or below ``num.s_zero``.

    One loop over the elements per step does all of an element's work: strain increment,
    constitutive update (elastic trial and yield check inline, the return mapping only where the
    point yields), viscosity, stable step, energies and its nodal forces.

    Returns ``(status, element, steps, t, dt_prev, dt_cfl)``, ``dt_cfl`` the next step's.
    """
    x, v, f, q, en, x1 = fl.x, fl.v, fl.f, fl.q, fl.en, fl.x1
    yflag, thmin, dil = fl.yflag, fl.thmin, fl.dil
    sig, th, Gm, ep = pt.sig, pt.th, pt.Gm, pt.ep
    region, Eb, nu, split = body.region, body.Eb, body.nu, body.split
    mass_e, mnode = body.mass_e, body.mass_node
    hx, hc, G_hi = law.x, law.c, law.G_hi
    cl, cq = num.cl, num.cq
    hardening = body.copper_hardening
    n = region.size
    N = x.size
    two_pi = 2.0 * math.pi
    i_two_pi = 1.0 / two_pi
    ip = min(split, N - 2)  # the powder's interface node (unused without a second body)
    fext0 = -two_pi * x[N - 1] * p_c(t, load.p_m, load.T, load.shape, load.cycles)
    steps = 0
    while steps < nmax and t < t_stop * (1.0 - 1e-14):
        dt = min(dt_cfl, t_stop - t)
        if t_stop - t - dt < 1e-3 * dt:
            dt = t_stop - t
        i_dt = 1.0 / dt
        dt_mid = 0.5 * (dt_prev + dt)
        v_inner, v_p, v_s = v[0], v[ip], v[ip + 1]
        for i in range(N):
            v[i] += dt_mid * f[i] / mnode[i]
        explicit_contacts(x, v, v_inner, v_p, v_s, body, dt, en)
        ok = True
        for i in range(N):
            x1[i] = x[i] + dt * v[i]
            f[i] = 0.0
            if not math.isfinite(x1[i]):
                ok = False
        if not ok:
            for i in range(N):
                if not math.isfinite(x1[i]):
                    return NAN, min(i, n - 1), steps, t, dt_prev, dt_cfl
        t1 = t + dt
        yielded = False
        tmax = en[TENSION]
        w_el, w_pl, w_visc = en[W_EL], en[W_PL], en[W_VISC]
        svol = 0.0
        anyp = False
        best = 0.0  # the largest element_rate2
        for e in range(n):
            a = left_node(e, split)
            xa, xb = x[a], x[a + 1]
            ua, ub = dt * v[a], dt * v[a + 1]
            h0 = xb - xa
            rc0 = 0.5 * (xb + xa)
            dh = ub - ua
            drc = 0.5 * (ub + ua)
            if inverts(h0, rc0, dh, drc):
                return INVERTED, e, steps, t, dt_prev, dt_cfl
            d0, d1 = log_strains(dh * C[e, C_IH], drc * C[e, C_IRC])
            o0, o1, o2 = sig[e, 0], sig[e, 1], sig[e, 2]
            G = C[e, C_G]
            n0, n1, n2 = elastic_trial(o0, o1, o2, d0, d1, 0.0, C[e, C_LAM], G)
            p0 = p1 = p2 = dpl = 0.0
            if region[e] == POWDER:
                inside, m, s0, s1, s2, ss = yield_check(n0, n1, n2, C[e, C_IPH], C[e, C_IPS], C[e, C_Y2])
                if not inside:
                    n0, n1, n2, p0, p1, p2, thn, gn, dpl, tau = powder_yield(
                        o0, o1, o2, m, s0, s1, s2, ss, th[e], Gm[e], d0, d1, 0.0, cached_point(C, e), hx, hc,
                        G_hi)
                    th[e] = thn
                    Gm[e] = gn
                    store_powder(C, e, powder_point(thn, tau, Eb[e], nu[e]), mass_e[e], thn)
                    if thn < thmin[e]:
                        thmin[e] = thn
                    elif thn - thmin[e] > dil[e]:
                        dil[e] = thn - thmin[e]
                anyp = True
                svol += C[e, C_W]
                tmax = max(tmax, n0, n1)
            else:
                out = copper_return(n0, n1, n2, C[e, C_Y2], ep[e], G, hardening)
                if not out[0]:
                    n0, n1, n2, p0, p1, p2, dpl = out[1:8]
                    ep[e] += dpl
                    C[e, C_Y2] = copper_yield2(ep[e], hardening)
            if not (math.isfinite(n0) and math.isfinite(n1) and math.isfinite(n2)):
                return NAN, e, steps, t, dt_prev, dt_cfl
            h1 = h0 + dh
            rc1 = rc0 + drc
            xa1, xb1 = x1[a], x1[a + 1]
            hx1 = xb1 - xa1
            rcx1 = 0.5 * (xb1 + xa1)
            ih1 = 1.0 / hx1
            irc1 = 1.0 / rcx1
            C[e, C_IH], C[e, C_IRC] = ih1, irc1
            V1 = two_pi * rc1 * h1
            Vm = two_pi * (rc0 + 0.5 * drc) * (h0 + 0.5 * dh)
            trd = d0 + d1
            d = trd * i_dt
            c2 = C[e, C_M] * V1 * C[e, C_IM]
            qn = 0.0
            if d < 0.0:
                qn = bulk_viscosity(mass_e[e] * irc1 * i_two_pi, h1, math.sqrt(c2), d,
                                    (trd - p0 - p1 - p2) * i_dt, cl, cq)
            r2 = element_rate2(ih1, irc1, c2, d, cl, cq)
            if r2 > best:
                best = r2
            sm0, sm1, sm2 = 0.5 * (o0 + n0), 0.5 * (o1 + n1), 0.5 * (o2 + n2)
            w_pl += (sm0 * p0 + sm1 * p1 + sm2 * p2) * Vm
            w_el += (sm0 * (d0 - p0) + sm1 * (d1 - p1) - sm2 * p2) * Vm
            w_visc -= 0.5 * (q[e] + qn) * trd * Vm
            sig[e, 0], sig[e, 1], sig[e, 2] = n0, n1, n2
            q[e] = qn
            if dpl > YIELD_TOL:
                yielded = True
                yflag[e] = 1
            # nodal forces -f_int (fem.mesh.internal_force_kernel) at the end of the step
            fa = two_pi * rcx1 * (n0 - qn)
            fb = math.pi * hx1 * (n1 - qn)
            f[a] -= fb - fa
            f[a + 1] -= fa + fb
        en[W_EL], en[W_PL], en[W_VISC] = w_el, w_pl, w_visc
        fext1 = -two_pi * x1[N - 1] * p_c(t1, load.p_m, load.T, load.shape, load.cycles)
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
        en[TENSION] = tmax
        dt_cfl = min(num.cfl / math.sqrt(best), num.dt_max)
        if not (math.isfinite(dt_cfl) and dt_cfl > 0.0):
            return NAN, 0, steps, t, dt_prev, dt_cfl
        if anyp and svol <= num.s_zero:
            return ZERO_POROSITY, -1, steps, t, dt_prev, dt_cfl
    return OK, -1, steps, t, dt_prev, dt_cfl


class ExplicitStepper(Stepper):
    """Central differences on a :class:`fem.model.Model` (state: the run's
    :class:`fem.stepper.State`; the stepper keeps the bundles and the previous step)."""

    name = "explicit"

    def __init__(self, model, settings, dt_max):
        self.model = model
        self.body = model.body()
        self.law = Law(*model.hardening)
        self.load = Load(model.p_m, model.T, model.shape, model.cycles)
        self.num = Numerics(settings.viscosity_linear, settings.viscosity_quadratic, settings.cfl, dt_max,
                            zero_porosity_sum(model))
        self.dt_prev = 0.0

    def start(self, state):
        """Net force, the cache and the first step at the state's time."""
        m = self.model
        net_force(state.x, m.split, state.sig, state.q, p_c(state.t, m.p_m, m.T, m.shape, m.cycles), state.f)
        self.cache = np.empty((m.n_elements, N_CACHE))
        self.x1 = np.empty(state.x.size)
        start_cache(self.cache, state.x, self._points(state), self.body, self.law)
        dt, _ = stable_step(state.x, self.body, state.th, state.dvol, self.num.cl, self.num.cq)
        self.dt_cfl = min(self.num.cfl * dt, self.num.dt_max)

    @staticmethod
    def _points(state):
        return Points(state.sig, state.th, state.Gm, state.ep)

    def advance(self, state, t_stop, nmax):
        """Up to ``nmax`` steps, not beyond ``t_stop`` (:meth:`fem.stepper.Stepper.advance`)."""
        fl = Fields(state.x, state.v, state.f, state.q, state.yflag, state.thmin, state.dil, state.en,
                    self.x1)
        status, e, k, t, self.dt_prev, self.dt_cfl = explicit_steps(
            fl, self._points(state), self.cache, self.body, self.law, self.load, self.num, state.t,
            self.dt_prev, self.dt_cfl, t_stop, nmax)
        state.steps += k
        state.t = t
        if status == OK and not (np.all(np.isfinite(state.x)) and np.all(np.isfinite(state.en))):
            return StepReport.of(NAN, int(np.argmax(~np.isfinite(state.x[:-1]))))
        return StepReport.of(status, e)
