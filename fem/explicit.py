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
    internal_forces,
    left_node,
    net_force,
    stable_step,
    strain_increment,
)
from .materials import bulk_shear, copper_update
from .mesh import POWDER
from .result import zero_porosity_sum
from .skorokhod import powder_cache, powder_return
from .status import INVERTED, KE, NAN, OK, T_LAST_YIELD, TENSION, W_EL, W_EXT, W_PL, W_VISC, ZERO_POROSITY
from .stepper import Stepper, StepReport

#: The explicit integrator's numbers: viscosity coefficients, ``cfl``, the longest step, and the
#: zero-porosity threshold on ``sum(m_e / (1 - theta_e))`` (:func:`fem.result.zero_porosity_sum`).
Numerics = namedtuple("Numerics", "cl cq cfl dt_max s_zero")
#: The run's mutable arrays besides the material state: nodal ``x``, half-step ``v``, net force
#: ``f``; per element viscosity ``q``, volume rate ``dvol``, ``yflag`` (yielded since the last
#: frame), ``thmin`` (lowest porosity so far), ``dil`` (largest rise above it); ``en`` (energy
#: slots of :mod:`fem.status`).
Fields = namedtuple("Fields", "x v f q dvol yflag thmin dil en")


@njit(cache=True, error_model="numpy")
def explicit_steps(fl, pt, body, law, load, num, t, dt_prev, t_stop, nmax):
    """At most ``nmax`` central-difference steps, not beyond ``t_stop`` (see the module).

    ``fl``: :data:`Fields` (``f`` holds the net nodal force at ``(t, x)`` on entry and is kept
    current); ``pt``: :data:`fem.elements.Points`; ``load``: the pulse, :data:`lumped.pulse.Load`.
    Zero porosity: ``sum(m_e / (1 - theta_e))``
    over the powder at or below ``num.s_zero``.

    Returns ``(status, element, steps, t, dt_prev)``.
    """
    x, v, f, q, dvol, en = fl.x, fl.v, fl.f, fl.q, fl.dvol, fl.en
    sig, th, Gm, ep = pt.sig, pt.th, pt.Gm, pt.ep
    region, Eb, nu, split = body.region, body.Eb, body.nu, body.split
    mass_e, mnode = body.mass_e, body.mass_node
    hx, hc, G_hi = law.x, law.c, law.G_hi
    n = region.size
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
    ip = min(split, N - 2)  # the powder's interface node (unused without a second body)
    for e in range(n):
        if region[e] == POWDER:
            cK[e], cG[e], cph[e], ciP[e], ctau[e] = powder_cache(th[e], Gm[e], Eb[e], nu[e], hx, hc, G_hi)
        else:
            cK[e], cG[e] = bulk_shear(Eb[e], nu[e])
            cph[e] = ciP[e] = ctau[e] = 0.0
    dt_cfl, _ = stable_step(x, body, th, dvol, num.cl, num.cq)
    dt_cfl = min(num.cfl * dt_cfl, num.dt_max)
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
            du[i] = dt * v[i]
            x1[i] = x[i] + du[i]
            if not math.isfinite(x1[i]):
                ok = False
        if not ok:
            for i in range(N):
                if not math.isfinite(x1[i]):
                    return NAN, min(i, n - 1), steps, t, dt_prev
        t1 = t + dt
        yielded = False
        tmax = en[TENSION]
        svol = 0.0
        anyp = False
        best = 1e300
        for e in range(n):
            a = left_node(e, split)
            h0 = x[a + 1] - x[a]
            rc0 = 0.5 * (x[a + 1] + x[a])
            dh = du[a + 1] - du[a]
            drc = 0.5 * (du[a + 1] + du[a])
            if not strain_increment(h0, rc0, dh, drc, de):
                return INVERTED, e, steps, t, dt_prev
            h1 = h0 + dh
            rc1 = rc0 + drc
            if region[e] == POWDER:
                thn, gn, dl, dpl = powder_return(sig[e], th[e], Gm[e], de, cK[e], cG[e], cph[e], ciP[e],
                                                 ctau[e], hx, hc, G_hi, False, s1, tmpD, dp3)
                if dpl > 0.0 or thn != th[e]:
                    th[e] = thn
                    Gm[e] = gn
                    cK[e], cG[e], cph[e], ciP[e], ctau[e] = powder_cache(thn, gn, Eb[e], nu[e], hx, hc, G_hi)
                    if thn < fl.thmin[e]:
                        fl.thmin[e] = thn
                    elif thn - fl.thmin[e] > fl.dil[e]:
                        fl.dil[e] = thn - fl.thmin[e]
                anyp = True
                svol += mass_e[e] / (1.0 - th[e])
            else:
                dpl = copper_update(sig[e], ep[e], de, Eb[e], nu[e], body.copper_hardening, False, s1, tmpD,
                                    dp3)
                ep[e] += dpl
            V1 = two_pi * rc1 * h1
            Vm = two_pi * (rc0 + 0.5 * drc) * (h0 + 0.5 * dh)
            trd = de[0] + de[1]
            d = trd / dt
            dvol[e] = d
            rho = mass_e[e] / V1
            c = math.sqrt((cK[e] + 4.0 * cG[e] / 3.0) / rho)
            qn = bulk_viscosity(rho, h1, c, d, (trd - dp3[0] - dp3[1] - dp3[2]) / dt, num.cl, num.cq)
            dte = element_step(h1, rc1, c, d, num.cl, num.cq)
            if dte < best:
                best = dte
            wel = 0.0
            wpl = 0.0
            for i in range(3):
                if not math.isfinite(s1[i]):
                    return NAN, e, steps, t, dt_prev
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
                fl.yflag[e] = 1
            sr[e] = s1[0] - qn
            st[e] = s1[1] - qn
            if region[e] == POWDER:
                tmax = max(tmax, s1[0], s1[1])
        internal_forces(x1, split, sr, st, fi)
        fext0 = -two_pi * x[N - 1] * p_c(t, load)
        fext1 = -two_pi * x1[N - 1] * p_c(t1, load)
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
        self.load = model.pulse  # p_c(t): a lumped.pulse.Load
        self.num = Numerics(settings.viscosity_linear, settings.viscosity_quadratic, settings.cfl, dt_max,
                            zero_porosity_sum(model))
        self.dt_prev = 0.0

    def start(self, state):
        """Net force at ``t = 0``."""
        m = self.model
        net_force(state.x, m.split, state.sig, state.q, p_c(state.t, m.pulse), state.f)

    def advance(self, state, t_stop, nmax):
        """Up to ``nmax`` steps, not beyond ``t_stop`` (:meth:`fem.stepper.Stepper.advance`)."""
        fl = Fields(state.x, state.v, state.f, state.q, state.dvol, state.yflag, state.thmin, state.dil,
                    state.en)
        pt = Points(state.sig, state.th, state.Gm, state.ep)
        status, e, k, t, self.dt_prev = explicit_steps(fl, pt, self.body, self.law, self.load, self.num,
                                                       state.t, self.dt_prev, t_stop, nmax)
        state.steps += k
        state.t = t
        if status == OK and not (np.all(np.isfinite(state.x)) and np.all(np.isfinite(state.en))):
            return StepReport.of(NAN, int(np.argmax(~np.isfinite(state.x[:-1]))))
        return StepReport.of(status, e)
