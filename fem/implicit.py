"""Implicit HHT-alpha (Newmark family) integrator with Newton on the consistent tangent of the
return mappings (docs/fem.md, "Time integration", "Accuracy of the implicit integrator").

``beta = (1 - alpha)^2 / 4``, ``gamma = 1/2 - alpha`` (``alpha`` in ``[-1/3, 0]``; ``-1/3``
damps unresolved elastic modes most). The unknown of a step is the displacement increment
``du``; the residual ``M a1 + (1 + alpha)(f_int1 - f_ext1) - alpha (f_int0 - f_ext0)`` with the
pressure on the current outer surface; a tridiagonal (banded) Jacobian; a backtracking line
search on ``|R|`` (elastic/plastic switching can make plain Newton cycle). A step that fails is
cut in half (up to :data:`STEP_CUTS` times) and the step then recovers by doubling.

What makes the answer as accurate as the explicit one at a step of ``T/400``:

- the powder's return mapping with the yield surface at the end-of-step porosity
  (:func:`fem.skorokhod.powder_update`) and its consistent tangent;
- contacts as constraints of the step (:class:`fem.contact.ActiveSet`), changed only at events
  placed on step boundaries: the step is cut where a held contact's force would turn tensile
  (release) or a free gap closes (impact, inelastic, momentum-conserving);
- after an impact, :data:`IMPACT_STEPS` steps of the smallest element's elastic transit time
  (then doubling back to the nominal step): the compaction wave the impact starts is resolved while
  it leaves the contact; an unresolved impact over-compacts the powder next to the contact.

Energies: trapezoidal on the stress power (no artificial viscosity here), the work of ``p_c``
trapezoidal on the outer node, impacts as :meth:`fem.contact.ActiveSet.impact` dissipates them, and
the algorithmic dissipation of HHT-alpha (slot :data:`fem.status.W_NUM`, the implicit's counterpart
of the explicit's artificial viscosity) from the scheme's exact energy identity: per step,
``du . (g_bar - n_bar)`` less the kinetic energy change beyond the trapezoidal work of the inertial
forces ``du . M (a0 + a1) / 2``, with ``n = f_int - f_ext`` and ``g`` the HHT force
``(1 + alpha) n1 - alpha n0`` (``M a = -g`` at every step end; bars: the two ends' mean). It is zero
for the trapezoidal rule (``alpha = 0``); what remains in the residual is the trapezoidal stress
power's difference from the nodal forces' work and the Newton tolerance.
"""
import math
from collections import namedtuple

import numpy as np
from numba import njit

from lumped.pulse import p_c

from .auto import element_transit_time
from .contact import AXIS, ActiveSet, constrain_band, constrained_residual
from .elements import YIELD_TOL, Law, Points, tangent_force, update_elements
from .mesh import POWDER
from .result import zero_porosity_sum
from .status import (
    INVERTED,
    KE,
    NAN,
    OK,
    T_LAST_YIELD,
    TENSION,
    W_CONTACT,
    W_EL,
    W_EXT,
    W_NUM,
    W_PL,
    ZERO_POROSITY,
)
from .stepper import Stepper, StepReport

NEWTON_ITERATIONS = 40
LINE_SEARCH = 8
STEP_CUTS = 12
#: Contact switches within one step at most (an event at the start of a step switches at once).
EVENT_SWITCHES = 4
#: An event closer than this fraction of the nominal step to the start of a step is taken there.
MIN_EVENT_STEP = 1e-8
#: Regula-falsi iterations on an event's place within a step at most, and the tolerance on the
#: event's value (force or gap) there, relative to its value at the start of the step.
EVENT_ITERATIONS = 12
EVENT_TOL = 1e-3
#: Steps of the smallest element's elastic transit time that follow an impact (then the step
#: recovers by doubling): the impact's wave is resolved while it leaves the contact.
IMPACT_STEPS = 32


#: One step's numbers for the compiled Newton iteration: HHT's ``alpha``, ``beta``, the step
#: ``dt``, the pressure ``p1`` at its end, the length scale ``scale_x`` of its convergence test.
Step = namedtuple("Step", "alpha beta dt p1 scale_x")
#: The start of a step: nodal radii ``x``, velocities ``v``, accelerations ``a``, internal and
#: external forces ``fi``, ``fe``.
Start = namedtuple("Start", "x v a fi fe")
#: How the compiled Newton iteration is run: at most ``iterations`` iterations, ``line_search``
#: halvings of a correction at most.
Newton = namedtuple("Newton", "iterations line_search")
#: The end of an accepted step, besides the start (:data:`Start`): the increment ``du``, the radii
#: ``x1``, the velocities ``v1`` (out), the accelerations ``a1``, the internal force ``fi1``, the
#: pressure's force on the outer node ``fe1_last``, the HHT force ``g1`` (out) and the one at the
#: start ``g_n``.
End = namedtuple("End", "du x1 v1 a1 fi1 fe1_last g1 g_n")
#: What the accepted steps keep per element and for the run: the yield flags ``yflag``, the
#: porosity's lowest value ``thmin`` and largest rise ``dil``, the energy slots ``en``
#: (:mod:`fem.status`).
Tracks = namedtuple("Tracks", "yflag thmin dil en")
#: The stepper's work arrays: the residual ``R`` (and ``Rc``, constrained), the trial increment
#: ``dut`` and the Newton correction ``dx``, the end-of-step radii ``x1`` and accelerations ``a1``,
#: the internal force ``fi1`` and its tridiagonal tangent ``lo``, ``di``, ``up``, the banded
#: Jacobian ``ab`` (scipy's layout, ``l = 1``, ``u = 2``), the solver's ``lu`` (n, 4) and ``y``;
#: the elements' plastic increments ``dpl``, strain and plastic strain increments ``deps``,
#: ``depsp`` and tangents ``D`` (:func:`fem.elements.update_elements`).
Work = namedtuple("Work", "R Rc dut dx rhs x1 a1 fi1 lo di up ab lu y dpl deps depsp D")


@njit(cache=True, error_model="numpy")
def band_solve(ab, b, x, lu, y):
    """Solve the banded system ``ab`` (scipy's layout with ``l = 1``, ``u = 2``) for ``b`` into
    ``x``: Gaussian elimination with partial pivoting (between a row and the next, LAPACK's
    ``gbsv`` for one sub-diagonal: the upper band grows by one), ``lu`` and ``y`` work space."""
    N = b.size
    c0, c1 = ab[2, 0], ab[1, 1] if N > 1 else 0.0
    c2 = ab[0, 2] if N > 2 else 0.0
    c3 = 0.0
    yc = b[0]
    for k in range(N):
        if k + 1 < N:  # the next row, on columns k .. k + 3
            n0 = ab[3, k]
            n1 = ab[2, k + 1]
            n2 = ab[1, k + 2] if k + 2 < N else 0.0
            n3 = ab[0, k + 3] if k + 3 < N else 0.0
            yn = b[k + 1]
            if abs(n0) > abs(c0):
                c0, c1, c2, c3, n0, n1, n2, n3 = n0, n1, n2, n3, c0, c1, c2, c3
                yc, yn = yn, yc
            f = n0 / c0
            lu[k, 0], lu[k, 1], lu[k, 2], lu[k, 3] = c0, c1, c2, c3
            y[k] = yc
            c0, c1, c2, c3 = n1 - f * c1, n2 - f * c2, n3 - f * c3, 0.0
            yc = yn - f * yc
        else:
            lu[k, 0], lu[k, 1], lu[k, 2], lu[k, 3] = c0, c1, c2, c3
            y[k] = yc
    for k in range(N - 1, -1, -1):
        r = y[k]
        if k + 1 < N:
            r -= lu[k, 1] * x[k + 1]
        if k + 2 < N:
            r -= lu[k, 2] * x[k + 2]
        if k + 3 < N:
            r -= lu[k, 3] * x[k + 3]
        x[k] = r / lu[k, 0]


@njit(cache=True, error_model="numpy")
def hht_residual(s0, du, body, law, old, new, w, st):
    """The HHT residual at increment ``du`` from the step's start ``s0`` (:data:`Start`) into
    ``w.R``, with the end-of-step radii, accelerations, internal force and its tangent, the
    elements' new state ``new`` (:func:`fem.elements.update_elements`):
    ``M a1 + (1 + alpha)(f_int1 - f_ext1) - alpha (f_int0 - f_ext0)``, the pressure ``st.p1`` on the
    current outer surface. Returns ``(element, fscale)``: ``element >= 0`` when an element inverts
    or the residual is not finite, ``fscale`` the scale of the element contributions (the net
    nodal force is their small difference)."""
    x, v, a, fi_n, fe_n, M = s0.x, s0.v, s0.a, s0.fi, s0.fe, body.mass_node
    N = x.size
    beta, dt, alpha = st.beta, st.dt, st.alpha
    for i in range(N):
        w.x1[i] = x[i] + du[i]
        w.a1[i] = (du[i] - dt * v[i]) / (beta * dt * dt) - (0.5 / beta - 1.0) * a[i]
    bad = update_elements(x, du, body, law, old, new, True, w.dpl, w.deps, w.depsp, w.D)
    if bad >= 0:
        return bad, 0.0
    tangent_force(x, du, body.split, new.sig, w.D, w.lo, w.di, w.up, w.fi1)
    fe_last = -2.0 * math.pi * w.x1[N - 1] * st.p1
    scale = 0.0
    for i in range(N):
        fe = fe_last if i == N - 1 else 0.0
        w.R[i] = M[i] * w.a1[i] + (1.0 + alpha) * (w.fi1[i] - fe) - alpha * (fi_n[i] - fe_n[i])
        scale = max(scale, abs(M[i] * w.a1[i]))
    for i in range(N):
        if not math.isfinite(w.R[i]):
            return (i if i < N - 1 else 0), 0.0
    smax = 0.0
    for e in range(new.sig.shape[0]):
        smax = max(smax, abs(new.sig[e, 0]), abs(new.sig[e, 1]))
    return -1, max(2.0 * math.pi * w.x1[N - 1] * smax, abs(fe_last), scale, 1e-300)


@njit(cache=True, error_model="numpy")
def hht_newton(s0, du, body, law, old, new, w, st, c, nt):
    """One HHT step from ``s0`` (:data:`Start`) by Newton's method on the increment ``du`` (the
    start on entry, the solution on return) with the holding contacts ``c``
    (:data:`fem.contact.Holding`): the banded Jacobian of the constrained residual (the tangent of
    the last residual), a backtracking line search on ``|R|`` (at most ``nt.line_search`` halvings,
    at most ``nt.iterations`` iterations, :data:`Newton`), converged when the correction and the
    residual are small (``1e-12 scale_x``, ``1e-8`` of the force scale). Returns ``(ok, element,
    iterations done, fscale)``; the work arrays ``w`` and ``new`` hold the last residual's (the
    solution's)."""
    x, M = s0.x, body.mass_node
    iterations, line_search = nt
    N = x.size
    alpha, beta, dt = st.alpha, st.beta, st.dt
    e, fscale = hht_residual(s0, du, body, law, old, new, w, st)
    if e >= 0:
        return False, e, 0, fscale
    constrained_residual(w.R, du, x, c, w.Rc)
    r_norm = 0.0
    for i in range(N):
        r_norm = max(r_norm, abs(w.Rc[i]))
    ab = w.ab
    done = 0
    for _ in range(iterations):
        done += 1
        for i in range(N):
            ab[0, i] = 0.0
            ab[1, i] = (1.0 + alpha) * w.up[i - 1] if i > 0 else 0.0
            ab[2, i] = M[i] / (beta * dt * dt) + (1.0 + alpha) * w.di[i]
            ab[3, i] = (1.0 + alpha) * w.lo[i] if i < N - 1 else 0.0
            w.rhs[i] = -w.Rc[i]
        ab[2, N - 1] += (1.0 + alpha) * 2.0 * math.pi * st.p1
        constrain_band(ab, c)
        band_solve(ab, w.rhs, w.dx, w.lu, w.y)
        step = 1.0
        ok = False
        r_trial = 0.0
        fs_trial = 0.0
        for ls in range(line_search):
            for i in range(N):
                w.dut[i] = du[i] + step * w.dx[i]
            e, fs_trial = hht_residual(s0, w.dut, body, law, old, new, w, st)
            ok = e < 0
            if ok:
                constrained_residual(w.R, w.dut, x, c, w.Rc)
                r_trial = 0.0
                for i in range(N):
                    r_trial = max(r_trial, abs(w.Rc[i]))
                if r_trial < (1.0 - 1e-4 * step) * r_norm or ls == line_search - 1:
                    break
            step *= 0.5
        if not ok:
            return False, e, done, fscale
        dxmax = 0.0
        for i in range(N):
            du[i] = w.dut[i]
            dxmax = max(dxmax, abs(w.dx[i]))
        r_norm, fscale = r_trial, fs_trial
        if step * dxmax <= 1e-12 * st.scale_x and r_norm <= 1e-8 * fscale:
            return True, -1, done, fscale
    k = 0
    for i in range(N):
        if abs(w.R[i]) > abs(w.R[k]):
            k = i
    return False, min(k, body.region.size - 1), done, fscale


class HHTStepper(Stepper):
    """HHT-alpha on a :class:`fem.model.Model`: the stepper holds its buffers, the previous step's
    forces and the active contacts; :meth:`advance` takes steps on a :class:`fem.stepper.State`."""

    name = "implicit"

    def __init__(self, model, settings, dt):
        self.model = model
        self.body = model.body()
        self.law = Law(*model.hardening)
        self.alpha = settings.hht_alpha
        self.beta = 0.25 * (1.0 - self.alpha) ** 2
        self.gamma = 0.5 - self.alpha
        self.dt_nom = dt
        self.dt = dt
        n, N = model.n_elements, model.r0.size
        self.N = N
        self.new = Points(np.empty((n, 3)), np.empty(n), np.empty(n), np.empty(n))
        nodal = [np.zeros(N) for _ in range(11)]  # R .. up
        self.w = Work(*nodal, np.zeros((4, N)), np.zeros((N, 4)), np.zeros(N), np.zeros(n), np.zeros((n, 3)),
                      np.zeros((n, 3)), np.zeros((n, 3, 3)))
        self.dpl, self.deps, self.depsp, self.fi1 = self.w.dpl, self.w.deps, self.w.depsp, self.w.fi1
        self.fi_n = np.zeros(N)
        self.fe_n = np.zeros(N)
        self.g_n = np.zeros(N)  # HHT force (1 + alpha) n_n - alpha n_(n-1) at the start of the step
        self.scale_x = float(model.r0[-1])
        self.two_pi = 2.0 * math.pi
        self.contacts = ActiveSet(model)
        self.resolve_left = 0
        self.iterations = 0  # Newton iterations so far (the cost besides the steps)
        self.dt_impact = element_transit_time(model)
        self.n_powder = int(np.count_nonzero(model.powder))
        self.s_zero = zero_porosity_sum(model)
        self.svol, self.finite = math.inf, True

    def _p(self, t):
        m = self.model
        return p_c(t, m.pulse)

    def start(self, state):
        m = self.model
        self.fe_n[-1] = -self.two_pi * state.x[-1] * self._p(state.t)
        self.g_n = self.fi_n - self.fe_n
        state.a[:] = self.fe_n / m.mass_node
        if m.inner == AXIS:
            state.a[0] = 0.0

    # -- one Newton solve ----------------------------------------------------------------------
    def _newton(self, state, dt, predict=True):
        """One HHT step of length ``dt`` with the current active set (:func:`hht_newton`):
        ``(out, element)``, ``out = ((R, fscale, x1, a1, fe1), du)`` or None. Newton starts from
        the Newmark predictor ``dt v + dt^2 a / 2`` (``predict``) or from rest."""
        m = self.model
        p1 = self._p(state.t + dt)
        du = dt * state.v + 0.5 * dt * dt * state.a if predict else np.zeros(self.N)
        if m.inner == AXIS:
            du[0] = 0.0
        old = Points(state.sig, state.th, state.Gm, state.ep)
        st = Step(self.alpha, self.beta, dt, p1, self.scale_x)
        s0 = Start(state.x, state.v, state.a, self.fi_n, self.fe_n)
        nt = Newton(NEWTON_ITERATIONS, LINE_SEARCH)
        ok, e, done, fscale = hht_newton(s0, du, self.body, self.law, old, self.new, self.w, st,
                                         self.contacts.holding(state.x), nt)
        self.iterations += done
        if not ok:
            return None, e
        w = self.w
        fe1 = np.zeros(self.N)
        fe1[-1] = -self.two_pi * w.x1[-1] * p1
        return ((w.R.copy(), fscale, w.x1.copy(), w.a1.copy(), fe1), du), -1

    def _attempt(self, state, h):
        """A step of at most ``h`` with the current active set, halved on failure (up to
        :data:`STEP_CUTS` times; a failed Newton iteration from the predictor is tried again from
        rest first: in a quasi-static step the acceleration of a light node just released is
        meaningless): ``(res, h, None)``, or ``(None, h, report)`` on failure."""
        for _ in range(STEP_CUTS):
            for predict in (True, False):
                res, e = self._newton(state, h, predict)
                if res is not None:
                    return res, h, None
            h *= 0.5
        inverted = e >= 0 and np.any(np.diff(state.x) < 0)
        what = "inverted element" if inverted else "Newton without convergence"
        return None, h, StepReport.of(INVERTED if inverted else NAN, max(e, 0),
                                      f"{what} (step cut to {h * 1e6:.3g} us)")

    def _switch(self, state, k):
        """Contact ``k`` changes at the current step boundary; an impact books what it dissipates
        and starts the impact window (:data:`IMPACT_STEPS` steps of the smallest element's elastic
        transit time)."""
        M = self.model.mass_node
        state.en[W_CONTACT] += self.contacts.switch(k, state.v, state.a, M, self.g_n, state.t)
        state.en[KE] = 0.5 * np.sum(M * state.v * state.v)
        if self.contacts.rod if k == 0 else self.contacts.tied:
            self.resolve_left = IMPACT_STEPS
            self.dt = min(self.dt, self.dt_impact)

    def _hold_on(self, state, k):
        """Contact ``k``, released at this instant, holds on (:meth:`fem.contact.ActiveSet.
        spurious_release`): closed again at zero relative velocity (what it dissipates booked, zero
        to round-off), with no impact window (no impact: the nodes never parted)."""
        M = self.model.mass_node
        state.en[W_CONTACT] += self.contacts.switch(k, state.v, state.a, M, self.g_n, state.t)
        state.en[KE] = 0.5 * np.sum(M * state.v * state.v)

    def _step(self, state, h):
        """One accepted step of at most ``h``, ending at the first contact event within it (the step
        is cut there and the contact switched, :meth:`fem.contact.ActiveSet.event`). Returns None
        or the failure's report."""
        for switches in range(EVENT_SWITCHES + 1):
            res, h_done, fail = self._attempt(state, h)
            if fail is not None:
                return fail
            (R, fscale, x1, _, _), _ = res
            back = self.contacts.spurious_release(x1, state.t)
            if back is not None and switches < EVENT_SWITCHES:  # held on: the step again, the contact held
                self._hold_on(state, back)
                continue
            ev = self.contacts.event(state.x, x1, R, fscale, skip=self.contacts.frozen(state.t))
            if ev is None or switches == EVENT_SWITCHES:
                break
            s, k = ev
            if s * h_done <= MIN_EVENT_STEP * self.dt_nom:  # the event is at the start of the step
                self._switch(state, k)
                h = min(h, self.dt)
                continue
            return self._event_step(state, k, s, h_done, res)
        if self.resolve_left > 0:  # within an impact window: hold the step
            self.resolve_left -= 1
        else:  # after a cut, recover by doubling
            self.dt = h_done if h_done < h else min(self.dt_nom, 2.0 * self.dt)
        self._accept(state, res, h_done)
        return None

    def _event_step(self, state, k, s, h, full, depth=0):
        """The step from the current state to contact ``k``'s event at about ``s h`` (``full`` the
        converged step of length ``h`` it lies in): the fraction refined (Illinois regula falsi on
        the event's value, the contact force or the gap, zero at the event) until the value is
        within :data:`EVENT_TOL` of its value at the start; if the other contact's event comes
        first in the cut step, that one is taken instead. The step accepted and the contact
        switched. Returns None or the failure's report."""
        c = self.contacts
        (R, _, x1, _, _), _ = full
        lo, hi = 0.0, 1.0
        v_lo = c.force[k] if (c.rod if k == 0 else c.tied) else c._gap(k, state.x)
        v_hi = c.event_value(k, x1, R)
        v0, side = v_lo, 0
        for _ in range(EVENT_ITERATIONS if v_lo > 0.0 else 1):
            cut, h_cut, fail = self._attempt(state, s * h)
            if fail is not None:
                return fail
            (Rc, fc, xc, _, _), _ = cut
            if c.spurious_release(xc, state.t) is not None:  # held on: the step again, from here
                self._hold_on(state, c.spurious_release(xc, state.t))
                return None
            if h_cut < s * h:  # the cut step was halved: the event lies beyond it
                return self._events_in(state, cut, h_cut, depth + 1)
            other = c.event(state.x, xc, Rc, fc, skip=c.frozen(state.t) | {k})
            if other is not None and depth < EVENT_SWITCHES:
                if other[0] * h_cut <= MIN_EVENT_STEP * self.dt_nom:
                    self._switch(state, other[1])
                    return None
                return self._event_step(state, other[1], other[0], h_cut, cut, depth + 1)
            val = c.event_value(k, xc, Rc)
            if abs(val) <= EVENT_TOL * v0:
                break
            if val > 0.0:
                lo, v_lo = s, val
                if side > 0:
                    v_hi *= 0.5
                side = 1
            else:
                hi, v_hi = s, val
                if side < 0:
                    v_lo *= 0.5
                side = -1
            s = lo + (hi - lo) * v_lo / (v_lo - v_hi)
            if s * h <= MIN_EVENT_STEP * self.dt_nom:  # the event is at the start of the step
                self._switch(state, k)
                return None
        self._accept(state, cut, h_cut)
        self._switch(state, k)
        return None

    def _events_in(self, state, res, h, depth):
        """Accept the converged step ``res`` of length ``h``, or, when a contact event lies within
        it, the step to that event (:meth:`_event_step`)."""
        (R, fscale, x1, _, _), _ = res
        ev = self.contacts.event(state.x, x1, R, fscale, skip=self.contacts.frozen(state.t))
        if ev is None or depth > EVENT_SWITCHES:
            self._accept(state, res, h)
            return None
        if ev[0] * h <= MIN_EVENT_STEP * self.dt_nom:
            self._switch(state, ev[1])
            return None
        return self._event_step(state, ev[1], ev[0], h, res, depth)

    # -- stepping ------------------------------------------------------------------------------
    def advance(self, state, t_stop, nmax, history=None):
        """Up to ``nmax`` steps, not beyond ``t_stop`` (:meth:`fem.stepper.Stepper.advance`); a history
        sample after every step (``history.every`` is 1 for this integrator)."""
        for _ in range(nmax):
            if state.t >= t_stop * (1.0 - 1e-14):
                return StepReport.of(OK)
            h = min(self.dt, t_stop - state.t)
            if t_stop - state.t - h < 1e-3 * h:
                h = t_stop - state.t
            fail = self._step(state, h)
            if fail is not None:
                return fail
            if history is not None and state.steps % history.every == 0:
                history.record(self.model, state)
            if not self.finite:
                return StepReport.of(NAN, 0)
            if self.n_powder and self.svol <= self.s_zero:  # fem.result.ends_at_zero_porosity
                return StepReport.of(ZERO_POROSITY)
        return StepReport.of(OK)

    def _accept(self, state, res, h):
        (R, fscale, x1, a1, fe1), du = res
        m, en, w, new = self.model, state.en, self.w, self.new
        M = m.mass_node
        v1 = np.empty_like(state.v)
        g1 = np.empty_like(state.v)
        s0 = Start(state.x, state.v, state.a, self.fi_n, self.fe_n)
        end = End(du, x1, v1, a1, self.fi1, float(fe1[-1]), g1, self.g_n)
        en[W_NUM] += accept_work(s0, end, M, h, self.gamma, self.alpha)
        self.g_n = g1
        self.contacts.hold(x1)
        en[W_CONTACT] += self.contacts.impact(v1, a1, M)
        self.contacts.force = self.contacts.forces(R)
        en[W_EXT] += 0.5 * (self.fe_n[-1] + fe1[-1]) * du[-1]
        old = Points(state.sig, state.th, state.Gm, state.ep)
        tracks = Tracks(state.yflag, state.thmin, state.dil, en)
        yielded, self.svol, self.finite = accept_state(s0, end, self.body, m.left, old, new, w, tracks)
        state.x, state.v, state.a = x1, v1, a1
        self.fi_n, self.fe_n = self.fi1.copy(), fe1
        state.t += h
        state.steps += 1
        if yielded:
            en[T_LAST_YIELD] = state.t


@njit(cache=True, error_model="numpy")
def accept_work(s0, end, M, h, gamma, alpha):
    """The velocities ``end.v1`` at the end of an accepted step (from ``s0``, :data:`Start`, to
    ``end``, :data:`End`; nodal masses ``M``) and the HHT force ``end.g1``; returns the step's
    algorithmic dissipation (the module's energy identity): ``du . (g_bar - n_bar)`` less the
    kinetic energy change beyond the trapezoidal work of the inertial forces."""
    v, a, fi_n, fe_n = s0.v, s0.a, s0.fi, s0.fe
    du, a1, fi1, fe1_last, g_n, v1, g1 = end.du, end.a1, end.fi1, end.fe1_last, end.g_n, end.v1, end.g1
    N = v.size
    ke1 = ke0 = inert = work = 0.0
    for i in range(N):
        v1[i] = v[i] + h * ((1.0 - gamma) * a[i] + gamma * a1[i])
        n0 = fi_n[i] - fe_n[i]
        n1 = fi1[i] - (fe1_last if i == N - 1 else 0.0)
        g1[i] = (1.0 + alpha) * n1 - alpha * n0
        ke1 += M[i] * v1[i] * v1[i]
        ke0 += M[i] * v[i] * v[i]
        inert += du[i] * (M[i] * (a[i] + a1[i]))
        work += du[i] * (g_n[i] + g1[i] - n0 - n1)
    gain = 0.5 * ke1 - 0.5 * ke0 - 0.5 * inert
    return 0.5 * work - gain


@njit(cache=True, error_model="numpy")
def accept_state(s0, end, body, left, old, new, w, tr):
    """Book an accepted step's (from ``s0``, :data:`Start`, to ``end``, :data:`End`; ``left``:
    :attr:`fem.model.Model.left`; ``w``: the stepper's :data:`Work`, its increments; ``tr``:
    :data:`Tracks`) kinetic, plastic and elastic energy (trapezoidal stress power on the
    midpoint volumes), the largest tension in the powder and the porosity's lowest value and rise
    (``thmin``, ``dil``), the yield flags; the elements' new state ``new`` into the state's points
    ``old``. Returns ``(yielded, svol, finite)``: whether a point yielded, the powder's
    ``sum(m_e / (1 - theta_e))`` (:func:`fem.result.zero_porosity_sum`), whether the new radii and
    stresses are finite."""
    x, du, x1, v1 = s0.x, end.du, end.x1, end.v1
    M, region, mass_e = body.mass_node, body.region, body.mass_e
    deps, depsp, dpl = w.deps, w.depsp, w.dpl
    yflag, thmin, dil, en = tr
    sig = old.sig
    ke = 0.0
    finite = True
    for i in range(v1.size):
        ke += M[i] * v1[i] * v1[i]
        finite = finite and math.isfinite(x1[i])
    en[KE] = 0.5 * ke
    svol = 0.0
    w_pl = w_el = 0.0
    tmax = en[TENSION]
    yielded = False
    for e in range(region.size):
        a = left[e]
        xa, xb = x[a] + 0.5 * du[a], x[a + 1] + 0.5 * du[a + 1]
        Vm = math.pi * (xb * xb - xa * xa)
        pl = el = 0.0
        for i in range(3):
            sm = 0.5 * (sig[e, i] + new.sig[e, i])
            pl += sm * depsp[e, i]
            el += sm * (deps[e, i] - depsp[e, i])
            sig[e, i] = new.sig[e, i]
            finite = finite and math.isfinite(sig[e, i])
        w_pl += pl * Vm
        w_el += el * Vm
        old.th[e], old.Gm[e], old.ep[e] = new.th[e], new.Gm[e], new.ep[e]
        if dpl[e] > YIELD_TOL:
            yflag[e] = 1
            yielded = True
        if region[e] == POWDER:
            svol += mass_e[e] / (1.0 - new.th[e])
            tmax = max(tmax, new.sig[e, 0], new.sig[e, 1])
            if new.th[e] < thmin[e]:
                thmin[e] = new.th[e]
            dil[e] = max(dil[e], new.th[e] - thmin[e])
    en[W_PL] += w_pl
    en[W_EL] += w_el
    en[TENSION] = tmax
    return yielded, svol, finite
