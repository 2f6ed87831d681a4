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
    element_step,
    inverts,
    left_node,
    net_force,
    stable_step,
    strain_increment,
)
from .materials import bulk_shear, copper_return, elastic_trial
from .mesh import POWDER
from .result import zero_porosity_sum
from .skorokhod import powder_cache, powder_explicit, powder_moduli
from .status import INVERTED, KE, NAN, OK, T_LAST_YIELD, TENSION, W_EL, W_EXT, W_PL, W_VISC, ZERO_POROSITY
from .stepper import Stepper, StepReport

#: The pressure ``p_c(t)`` of the scene (:func:`lumped.pulse.p_c`).
Load = namedtuple("Load", "p_m T shape cycles")
#: The explicit integrator's numbers: viscosity coefficients, ``cfl``, the longest step, and the
#: zero-porosity threshold on ``sum(m_e / (1 - theta_e))`` (:func:`fem.result.zero_porosity_sum`).
Numerics = namedtuple("Numerics", "cl cq cfl dt_max s_zero")
#: The run's mutable arrays besides the material state: nodal ``x``, half-step ``v``, net force
#: ``f``; per element viscosity ``q``, volume rate ``dvol``, ``yflag`` (yielded since the last
#: frame), ``thmin`` (lowest porosity so far), ``dil`` (largest rise above it); ``en`` (energy
#: slots of :mod:`fem.status`); ``x1`` (the nodal radii at the end of a step, work space).
Fields = namedtuple("Fields", "x v f q dvol yflag thmin dil en x1")
#: Per element quantities that change only when the element yields (kept by the stepper, refreshed
#: in the steps): bulk and shear moduli ``K``, ``G``, the longitudinal modulus ``M = K + 4 G / 3``;
#: the powder's ``phi``, ``1/Psi``, ``tau0`` and ``w = m_e / (1 - theta)`` (its share of the
#: zero-porosity sum); 0 in the shell for the last four.
Cache = namedtuple("Cache", "K G M ph iPs tau w")


@njit(cache=True, error_model="numpy")
def fill_cache(cache, pt, body, law):
    """:data:`Cache` of every element from the material state ``pt``."""
    for e in range(body.region.size):
        if body.region[e] == POWDER:
            K, G, ph, iPs, tau = powder_cache(pt.th[e], pt.Gm[e], body.Eb[e], body.nu[e], law.x, law.c,
                                              law.G_hi)
            cache.ph[e], cache.iPs[e], cache.tau[e] = ph, iPs, tau
            cache.w[e] = body.mass_e[e] / (1.0 - pt.th[e])
        else:
            K, G = bulk_shear(body.Eb[e], body.nu[e])
            cache.ph[e] = cache.iPs[e] = cache.tau[e] = cache.w[e] = 0.0
        cache.K[e], cache.G[e] = K, G
        cache.M[e] = K + 4.0 * G / 3.0


@njit(cache=True, error_model="numpy")
def explicit_steps(fl, pt, cache, body, law, load, num, t, dt_prev, t_stop, nmax):
    """At most ``nmax`` central-difference steps, not beyond ``t_stop`` (see the module).

    ``fl``: :data:`Fields` (``f`` holds the net nodal force at ``(t, x)`` on entry and is kept
    current); ``pt``: :data:`fem.elements.Points`; ``cache``: :data:`Cache` of ``pt`` (kept
    current). Zero porosity: ``sum(m_e / (1 - theta_e))`` over the powder at or below
    ``num.s_zero``.

    One loop over the elements per step does all of an element's work: strain increment,
    constitutive update (elastic trial and yield check inline, the return mapping only where the
    point yields), viscosity, stable step, energies and its nodal forces.

    Returns ``(status, element, steps, t, dt_prev)``.
    """
    x, v, f, q, dvol, en, x1 = fl.x, fl.v, fl.f, fl.q, fl.dvol, fl.en, fl.x1
    sig, th, Gm, ep = pt.sig, pt.th, pt.Gm, pt.ep
    cK, cG, cM, cph, ciP, ctau, cw = cache.K, cache.G, cache.M, cache.ph, cache.iPs, cache.tau, cache.w
    region, Eb, nu, split = body.region, body.Eb, body.nu, body.split
    mass_e, mnode = body.mass_e, body.mass_node
    hx, hc, G_hi = law.x, law.c, law.G_hi
    cl, cq = num.cl, num.cq
    hardening = body.copper_hardening
    n = region.size
    N = x.size
    two_pi = 2.0 * math.pi
    ip = min(split, N - 2)  # the powder's interface node (unused without a second body)
    dt_cfl, _ = stable_step(x, body, th, dvol, cl, cq)
    dt_cfl = min(num.cfl * dt_cfl, num.dt_max)
    fext0 = -two_pi * x[N - 1] * p_c(t, load.p_m, load.T, load.shape, load.cycles)
    steps = 0
    while steps < nmax and t < t_stop * (1.0 - 1e-14):
        dt = min(dt_cfl, t_stop - t)
        if t_stop - t - dt < 1e-3 * dt:
            dt = t_stop - t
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
                    return NAN, min(i, n - 1), steps, t, dt_prev
        t1 = t + dt
        yielded = False
        tmax = en[TENSION]
        w_el, w_pl, w_visc = en[W_EL], en[W_PL], en[W_VISC]
        svol = 0.0
        anyp = False
        best = 1e300
        for e in range(n):
            a = left_node(e, split)
            xa, xb = x[a], x[a + 1]
            ua, ub = dt * v[a], dt * v[a + 1]
            h0 = xb - xa
            rc0 = 0.5 * (xb + xa)
            dh = ub - ua
            drc = 0.5 * (ub + ua)
            if inverts(h0, rc0, dh, drc):
                return INVERTED, e, steps, t, dt_prev
            d0, d1 = strain_increment(h0, rc0, dh, drc)
            h1 = h0 + dh
            rc1 = rc0 + drc
            o0, o1, o2 = sig[e, 0], sig[e, 1], sig[e, 2]
            if region[e] == POWDER:
                n0, n1, n2, p0, p1, p2, thn, gn, dpl, tau = powder_explicit(
                    o0, o1, o2, th[e], Gm[e], d0, d1, 0.0, cK[e], cG[e], cph[e], ciP[e], ctau[e], hx, hc,
                    G_hi)
                if dpl > 0.0 or thn != th[e]:
                    th[e] = thn
                    Gm[e] = gn
                    K, G, cph[e], ciP[e] = powder_moduli(thn, Eb[e], nu[e])
                    cK[e], cG[e], ctau[e] = K, G, tau
                    cM[e] = K + 4.0 * G / 3.0
                    cw[e] = mass_e[e] / (1.0 - thn)
                    if thn < fl.thmin[e]:
                        fl.thmin[e] = thn
                    elif thn - fl.thmin[e] > fl.dil[e]:
                        fl.dil[e] = thn - fl.thmin[e]
                anyp = True
                svol += cw[e]
                tmax = max(tmax, n0, n1)
            else:
                G = cG[e]
                t0, t1_, t2_ = elastic_trial(o0, o1, o2, d0, d1, 0.0, cK[e] - 2.0 * G / 3.0, G)
                out = copper_return(t0, t1_, t2_, ep[e], G, hardening)
                n0, n1, n2, p0, p1, p2, dpl = out[1:8]
                ep[e] += dpl
            if not (math.isfinite(n0) and math.isfinite(n1) and math.isfinite(n2)):
                return NAN, e, steps, t, dt_prev
            V1 = two_pi * rc1 * h1
            Vm = two_pi * (rc0 + 0.5 * drc) * (h0 + 0.5 * dh)
            trd = d0 + d1
            d = trd / dt
            dvol[e] = d
            rho = mass_e[e] / V1
            c = math.sqrt(cM[e] / rho)
            qn = bulk_viscosity(rho, h1, c, d, (trd - p0 - p1 - p2) / dt, cl, cq)
            dte = element_step(h1, rc1, c, d, cl, cq)
            if dte < best:
                best = dte
            sm0, sm1, sm2 = 0.5 * (o0 + n0), 0.5 * (o1 + n1), 0.5 * (o2 + n2)
            w_pl += (((0.0 + sm0 * p0) + sm1 * p1) + sm2 * p2) * Vm
            w_el += (((0.0 + sm0 * (d0 - p0)) + sm1 * (d1 - p1)) + sm2 * (0.0 - p2)) * Vm
            w_visc += -0.5 * (q[e] + qn) * trd * Vm
            sig[e, 0], sig[e, 1], sig[e, 2] = n0, n1, n2
            q[e] = qn
            if dpl > YIELD_TOL:
                yielded = True
                fl.yflag[e] = 1
            # nodal forces -f_int (fem.mesh.internal_force_kernel) at the end of the step
            xa1, xb1 = x1[a], x1[a + 1]
            fa = two_pi * (0.5 * (xb1 + xa1)) * (n0 - qn)
            fb = two_pi * 0.5 * (xb1 - xa1) * (n1 - qn)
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
        dt_cfl = min(num.cfl * best, num.dt_max)
        if not (math.isfinite(dt_cfl) and dt_cfl > 0.0):
            return NAN, 0, steps, t, dt_prev
        if anyp and svol <= num.s_zero:
            return ZERO_POROSITY, -1, steps, t, dt_prev
    return OK, -1, steps, t, dt_prev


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
        """Net force and the :data:`Cache` at the state's time."""
        m = self.model
        net_force(state.x, m.split, state.sig, state.q, p_c(state.t, m.p_m, m.T, m.shape, m.cycles), state.f)
        n = m.n_elements
        self.cache = Cache(*(np.empty(n) for _ in Cache._fields))
        fill_cache(self.cache, Points(state.sig, state.th, state.Gm, state.ep), self.body, self.law)
        self.x1 = np.empty(state.x.size)

    def advance(self, state, t_stop, nmax):
        """Up to ``nmax`` steps, not beyond ``t_stop`` (:meth:`fem.stepper.Stepper.advance`)."""
        fl = Fields(state.x, state.v, state.f, state.q, state.dvol, state.yflag, state.thmin, state.dil,
                    state.en, self.x1)
        pt = Points(state.sig, state.th, state.Gm, state.ep)
        status, e, k, t, self.dt_prev = explicit_steps(fl, pt, self.cache, self.body, self.law, self.load,
                                                       self.num, state.t, self.dt_prev, t_stop, nmax)
        state.steps += k
        state.t = t
        if status == OK and not (np.all(np.isfinite(state.x)) and np.all(np.isfinite(state.en))):
            return StepReport.of(NAN, int(np.argmax(~np.isfinite(state.x[:-1]))))
        return StepReport.of(status, e)
