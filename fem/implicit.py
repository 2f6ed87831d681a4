"""Implicit HHT-alpha (Newmark family) integrator with Newton on the consistent tangent of the
return mappings (docs/fem.md, "Time integration": long pulses, ``T`` in ms).

``beta = (1 - alpha)^2 / 4``, ``gamma = 1/2 - alpha`` (``alpha`` in ``[-1/3, 0]``; ``-1/3``
damps unresolved elastic modes most). The unknown of a step is the displacement increment
``du``; the residual ``M a1 + (1 + alpha)(f_int1 - f_ext1) - alpha (f_int0 - f_ext0)`` with the
pressure on the current outer surface; a tridiagonal (banded) Jacobian; a backtracking line
search on ``|R|`` (elastic/plastic switching can make plain Newton cycle). A step that fails is
cut in half (up to 12 times) and the step then recovers by doubling.

Contacts by an active set (:class:`fem.contact.ActiveSet`): the rod holds the inner node while
its reaction is compressive, the powder/shell interface nodes are tied while their contact force is
compressive; a step is redone when the set it converged with does not hold.

Energies: trapezoidal on the stress power (no artificial viscosity here); the HHT dissipation of
unresolved modes stays in the residual.
"""
import math

import numpy as np
from scipy.linalg import solve_banded

from lumped.pulse import p_c

from .contact import AXIS, ActiveSet
from .elements import YIELD_TOL, Law, Points, tangent_force, update_elements
from .result import ends_at_zero_porosity
from .status import INVERTED, KE, NAN, OK, T_LAST_YIELD, TENSION, W_CONTACT, W_EL, W_EXT, W_PL, ZERO_POROSITY
from .stepper import Stepper, StepReport

NEWTON_ITERATIONS = 40
LINE_SEARCH = 8
STEP_CUTS = 12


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
        self.scale_x = float(model.r0[-1])
        self.two_pi = 2.0 * math.pi
        self.contacts = ActiveSet(model)

    def _p(self, t):
        m = self.model
        return p_c(t, m.p_m, m.T, m.shape, m.cycles)

    def start(self, state):
        m = self.model
        self.fe_n[-1] = -self.two_pi * state.x[-1] * self._p(state.t)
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

    def _newton(self, state, dt):
        """One HHT step of length ``dt`` with the current active set: ``(out, element)``."""
        m = self.model
        p1 = self._p(state.t + dt)
        du = dt * state.v + 0.5 * dt * dt * state.a
        if m.inner == AXIS:
            du[0] = 0.0
        out, e = self._residual(state, du, dt, p1)
        if out is None:
            return None, e
        r_norm = np.abs(self.contacts.residual(out[0], du, state.x)).max()
        for _ in range(NEWTON_ITERATIONS):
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

    def _attempt(self, state, dt):
        """A step with the active set made consistent (at most a few switches)."""
        for _ in range(4):
            res, e = self._newton(state, dt)
            if res is None:
                return None, e
            (R, fscale, x1, _, _), _ = res
            if self.contacts.update(R, fscale, x1):
                return res, -1
        return res, -1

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
            saved = self.contacts.save()
            for cut in range(STEP_CUTS):  # noqa: B007 (read after the loop: was the step cut?)
                res, e = self._attempt(state, h)
                if res is not None:
                    break
                self.contacts.restore(saved)
                h *= 0.5
            else:
                inverted = e >= 0 and np.any(np.diff(state.x) < 0)
                what = "inverted element" if inverted else "Newton without convergence"
                return StepReport.of(INVERTED if inverted else NAN, max(e, 0),
                                     f"{what} (step cut to {h * 1e6:.3g} us)")
            self.dt = h if cut > 0 else min(self.dt_nom, 2.0 * self.dt)  # after a cut, recover by doubling
            self._accept(state, res, h)
            if not (np.all(np.isfinite(state.x)) and np.all(np.isfinite(state.sig))):
                return StepReport.of(NAN, 0)
            if ends_at_zero_porosity(m, state.th):
                return StepReport.of(ZERO_POROSITY)
        return StepReport.of(OK)

    def _accept(self, state, res, h):
        (R, fscale, x1, a1, fe1), du = res
        m, en = self.model, state.en
        new = self.new
        v1 = state.v + h * ((1.0 - self.gamma) * state.a + self.gamma * a1)
        en[W_CONTACT] += self.contacts.project(x1, v1, a1, m.mass_node)
        ke1 = 0.5 * np.sum(m.mass_node * v1 * v1)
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
