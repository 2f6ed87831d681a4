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

import numpy as np
from scipy.linalg import solve_banded

from lumped.pulse import p_c

from .auto import element_transit_time
from .contact import AXIS, ActiveSet
from .elements import YIELD_TOL, Law, Points, tangent_force, update_elements
from .result import ends_at_zero_porosity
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
        self.dpl = np.empty(n)
        self.deps, self.depsp = np.empty((n, 3)), np.empty((n, 3))
        self.D = np.empty((n, 3, 3))
        self.K = (np.empty(N), np.empty(N), np.empty(N))  # lower, diagonal, upper
        self.fi1 = np.empty(N)
        self.fi_n = np.zeros(N)
        self.fe_n = np.zeros(N)
        self.g_n = np.zeros(N)  # HHT force (1 + alpha) n_n - alpha n_(n-1) at the start of the step
        self.scale_x = float(model.r0[-1])
        self.two_pi = 2.0 * math.pi
        self.contacts = ActiveSet(model)
        self.resolve_left = 0
        self.iterations = 0  # Newton iterations so far (the cost besides the steps)
        self.dt_impact = element_transit_time(model)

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
    def _residual(self, state, du, dt, p1):
        """HHT residual, the force scale and the end-of-step quantities at increment ``du``;
        ``None, element`` if an element inverts or a stress is not finite."""
        m = self.model
        x1 = state.x + du
        a1 = (du - dt * state.v) / (self.beta * dt * dt) - (0.5 / self.beta - 1.0) * state.a
        old = Points(state.sig, state.th, state.Gm, state.ep)
        bad = update_elements(state.x, du, self.body, self.law, old, self.new, True, self.dpl, self.deps,
                              self.depsp, self.D)
        if bad >= 0:
            return None, bad
        tangent_force(state.x, du, m.split, self.new.sig, self.D, *self.K, self.fi1)
        fe1 = np.zeros(self.N)
        fe1[-1] = -self.two_pi * x1[-1] * p1
        R = m.mass_node * a1 + (1.0 + self.alpha) * (self.fi1 - fe1) - self.alpha * (self.fi_n - self.fe_n)
        if not np.all(np.isfinite(R)):
            return None, int(np.argmax(~np.isfinite(R[:-1])))
        # scale of the element contributions (the net nodal force is their small difference)
        fscale = max(self.two_pi * x1[-1] * np.abs(self.new.sig[:, :2]).max(), np.abs(fe1).max(),
                     np.abs(m.mass_node * a1).max(), 1e-300)
        return (R, fscale, x1, a1, fe1), -1

    def _jacobian(self, dt, p1):
        """Banded Jacobian (``l = 1``, ``u = 2``) of the constrained residual
        (:meth:`fem.contact.ActiveSet.residual`)."""
        lo, di, up = self.K
        N = self.N
        a = self.alpha
        ab = np.zeros((4, N))
        ab[0, 2:] = 0.0  # second upper diagonal: only the tied pair
        ab[1, 1:] = (1.0 + a) * up[:-1]
        ab[2, :] = self.model.mass_node / (self.beta * dt * dt) + (1.0 + a) * di
        ab[2, -1] += (1.0 + a) * self.two_pi * p1
        ab[3, :-1] = (1.0 + a) * lo[:-1]
        self.contacts.jacobian(ab)
        return ab

    def _newton(self, state, dt, predict=True):
        """One HHT step of length ``dt`` with the current active set: ``(out, element)``. Newton
        starts from the Newmark predictor ``dt v + dt^2 a / 2`` (``predict``) or from rest."""
        m = self.model
        p1 = self._p(state.t + dt)
        du = dt * state.v + 0.5 * dt * dt * state.a if predict else np.zeros(self.N)
        if m.inner == AXIS:
            du[0] = 0.0
        out, e = self._residual(state, du, dt, p1)
        if out is None:
            return None, e
        r_norm = np.abs(self.contacts.residual(out[0], du, state.x)).max()
        for _ in range(NEWTON_ITERATIONS):
            self.iterations += 1
            ab = self._jacobian(dt, p1)
            dx = solve_banded((1, 2), ab, -self.contacts.residual(out[0], du, state.x))
            step = 1.0
            for ls in range(LINE_SEARCH):
                trial, e = self._residual(state, du + step * dx, dt, p1)
                if trial is not None:
                    r_trial = np.abs(self.contacts.residual(trial[0], du + step * dx, state.x)).max()
                    if r_trial < (1.0 - 1e-4 * step) * r_norm or ls == LINE_SEARCH - 1:
                        break
                step *= 0.5
            if trial is None:
                return None, e
            du = du + step * dx
            out, r_norm = trial, r_trial
            if step * np.abs(dx).max() <= 1e-12 * self.scale_x and r_norm <= 1e-8 * out[1]:
                return (out, du), -1
        return None, min(int(np.argmax(np.abs(out[0]))), m.n_elements - 1)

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

    def _step(self, state, h):
        """One accepted step of at most ``h``, ending at the first contact event within it (the step
        is cut there and the contact switched, :meth:`fem.contact.ActiveSet.event`). Returns None
        or the failure's report."""
        for switches in range(EVENT_SWITCHES + 1):
            res, h_done, fail = self._attempt(state, h)
            if fail is not None:
                return fail
            (R, fscale, x1, _, _), _ = res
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
    def advance(self, state, t_stop, nmax):
        """Up to ``nmax`` steps, not beyond ``t_stop`` (:meth:`fem.stepper.Stepper.advance`)."""
        m = self.model
        for _ in range(nmax):
            if state.t >= t_stop * (1.0 - 1e-14):
                return StepReport.of(OK)
            h = min(self.dt, t_stop - state.t)
            if t_stop - state.t - h < 1e-3 * h:
                h = t_stop - state.t
            fail = self._step(state, h)
            if fail is not None:
                return fail
            if not (np.all(np.isfinite(state.x)) and np.all(np.isfinite(state.sig))):
                return StepReport.of(NAN, 0)
            if ends_at_zero_porosity(m, state.th):
                return StepReport.of(ZERO_POROSITY)
        return StepReport.of(OK)

    def _accept(self, state, res, h):
        (R, fscale, x1, a1, fe1), du = res
        m, en = self.model, state.en
        new = self.new
        M = m.mass_node
        v1 = state.v + h * ((1.0 - self.gamma) * state.a + self.gamma * a1)
        # algorithmic dissipation (the module's energy identity)
        n0, n1 = self.fi_n - self.fe_n, self.fi1 - fe1
        g1 = (1.0 + self.alpha) * n1 - self.alpha * n0
        gain = (0.5 * np.sum(M * v1 * v1) - 0.5 * np.sum(M * state.v * state.v)
                - 0.5 * np.dot(du, M * (state.a + a1)))
        en[W_NUM] += 0.5 * np.dot(du, self.g_n + g1 - n0 - n1) - gain
        self.g_n = g1
        self.contacts.hold(x1)
        en[W_CONTACT] += self.contacts.impact(v1, a1, M)
        self.contacts.force = self.contacts.forces(R)
        ke1 = 0.5 * np.sum(M * v1 * v1)
        xm = state.x + 0.5 * du
        Vm = m.volumes(xm)
        sm = 0.5 * (state.sig + new.sig)
        en[W_PL] += np.sum(np.sum(sm * self.depsp, axis=1) * Vm)
        en[W_EL] += np.sum(np.sum(sm * (self.deps - self.depsp), axis=1) * Vm)
        en[W_EXT] += 0.5 * (self.fe_n[-1] + fe1[-1]) * du[-1]
        en[KE] = ke1
        yielded = self.dpl > YIELD_TOL
        state.yflag[yielded] = 1
        state.x, state.v, state.a = x1, v1, a1
        state.sig[:] = new.sig
        state.th[:] = new.th
        state.Gm[:] = new.Gm
        state.ep[:] = new.ep
        self.fi_n, self.fe_n = self.fi1.copy(), fe1
        state.t += h
        state.steps += 1
        if yielded.any():
            en[T_LAST_YIELD] = state.t
        pw = m.powder
        if pw.any():
            en[TENSION] = max(en[TENSION], new.sig[pw, :2].max())
        lower = pw & (new.th < state.thmin)
        state.thmin[lower] = new.th[lower]
        state.dil[:] = np.maximum(state.dil, np.where(pw, new.th - state.thmin, 0.0))
