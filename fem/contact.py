"""Contacts (docs/fem.md, "Kinematics"): the rigid rod, and the powder/shell interface.

- The axis (``r_m = 0``): symmetry, ``u = 0`` (:data:`AXIS`).
- The rod (:data:`ROD`): unilateral. The compact cannot penetrate it but may lift off (no
  tension, no adhesion): the inner node moves freely unless its step would take it inside
  ``r_m``; it then stops on the rod (an inelastic impact on a rigid body).
- Powder and shell are two bodies, each with its own interface node (``split``, ``split + 1``;
  :mod:`fem.elements`): free while the gap is open; when a step would close the gap or press the
  nodes into each other, equal and opposite impulses (momentum conserved) make the gap exactly
  zero at the end of the step. In lasting contact these impulses are the compressive contact
  force; the nodes separate as soon as the free motion opens the gap (the pressure would turn
  tensile); closing again is an inelastic impact.
- :data:`FREE`: a free inner surface (the verification tubes).

The explicit integrator applies these as impulses in its step (:func:`explicit_contacts`); the
implicit one holds them as constraints of its Newton iteration with an active set
(:class:`ActiveSet`): the node on the rod, the tied pair, switched off when the contact force
would pull and on when the gap would close.

What the impulses dissipate is booked in the energy balance (slot :data:`fem.status.W_CONTACT`):
the impulse ``J`` on a node changes its kinetic energy by ``J (v_old + v_new) / 2`` in the
central-difference energy identity (half-step velocities before and after the step), so the
dissipation is ``-sum J (v_old + v_new) / 2`` (zero in lasting contact, where the two nodes move
together; ``m v^2 / 2`` of the relative motion at an impact).
"""
from collections import namedtuple

import numpy as np
from numba import njit

from .status import W_CONTACT

FREE, AXIS, ROD = 0, 1, 2


@njit(cache=True, error_model="numpy", inline="always")
def explicit_contacts(x, v, v_inner, v_p, v_s, body, dt, en):
    """Contact impulses of one central-difference step: ``v`` holds the new half-step velocities
    of free motion, ``v_inner``, ``v_p``, ``v_s`` the old ones of the inner node and of the
    powder's and shell's interface nodes; ``x`` the positions at the start of the step. Adjusts
    ``v`` and books the dissipation in ``en``."""
    m = body.mass_node
    if body.inner == AXIS:
        v[0] = 0.0
    elif body.inner == ROD:
        if x[0] + dt * v[0] < body.r_rod:
            vn = (body.r_rod - x[0]) / dt
            J = m[0] * (vn - v[0])
            en[W_CONTACT] -= 0.5 * J * (vn + v_inner)
            v[0] = vn
    p = body.split
    if p < body.region.size:
        s = p + 1
        g1 = (x[s] + dt * v[s]) - (x[p] + dt * v[p])
        if g1 < 0.0:
            imp = -g1 / (dt * (1.0 / m[p] + 1.0 / m[s]))
            vp = v[p] - imp / m[p]
            vs = v[s] + imp / m[s]
            en[W_CONTACT] += 0.5 * imp * ((vp + v_p) - (vs + v_s))
            v[p] = vp
            v[s] = vs


@njit(cache=True, error_model="numpy", inline="always")
def gaps_of(x, inner, r_rod, split, n):
    """``(gap_rod, gap_shell)`` at nodal radii ``x`` (:func:`gaps`; ``split``, ``n``: the body split
    and the element count of :mod:`fem.elements`)."""
    gap_rod = x[0] - r_rod if inner == ROD else 0.0
    gap_shell = x[split + 1] - x[split] if split < n else 0.0
    return gap_rod, gap_shell


def gaps(model, x):
    """``(gap_rod, gap_shell)`` at nodal radii ``x`` (m; 0 where there is no such contact)."""
    g_rod, g_shell = gaps_of(x, model.inner, model.r_rod, model.split, model.n_elements)
    return float(g_rod), float(g_shell)


#: Contact force (a fraction of the step's force scale) below which a held contact would pull.
PULL_TOL = 1e-9
#: The holding contacts of a step, as the compiled Newton iteration takes them (:class:`ActiveSet`):
#: ``hold`` (the inner node held at ``x0 + target``), ``tied`` (the pair ``p``, ``s`` moves as one).
Holding = namedtuple("Holding", "hold target tied p s")


@njit(cache=True, error_model="numpy", inline="always")
def constrained_residual(R, du, x, c, Rc):
    """:meth:`ActiveSet.residual` into ``Rc`` for the :data:`Holding` ``c``."""
    for i in range(R.size):
        Rc[i] = R[i]
    if c.hold:
        Rc[0] = du[0] - c.target
    if c.tied:
        p, s = c.p, c.s
        Rc[p] = R[p] + R[s]
        Rc[s] = (x[s] + du[s]) - (x[p] + du[p])


@njit(cache=True, error_model="numpy", inline="always")
def constrain_band(ab, c):
    """:meth:`ActiveSet.jacobian` on the band ``ab`` for the :data:`Holding` ``c``."""
    N = ab.shape[1]
    if c.hold:
        ab[2, 0] = 1.0
        ab[1, 1] = 0.0
    if c.tied:
        p, s = c.p, c.s
        # row p += row s: row s has (s, s) and (s, s + 1); row p has no (p, s) coupling (split)
        ab[1, s] = ab[2, s]  # (p, s)
        if s + 1 < N:
            ab[0, s + 1] = ab[1, s + 1]  # (p, s + 1)
        # row s: x_s - x_p
        ab[2, s] = 1.0
        ab[3, p] = -1.0
        if s + 1 < N:
            ab[1, s + 1] = 0.0


class ActiveSet:
    """The implicit integrator's contacts (:mod:`fem.implicit`): which unilateral contacts hold in
    the current step, what they do to its residual and Jacobian, and when they change.

    A holding contact is a constraint of the step: the rod holds the inner node at ``r_m`` (the
    axis, ``r_m = 0``, always holds its node), a tied powder/shell pair moves as one node. Contacts
    change at events, which the stepper places on step boundaries (it cuts the step there,
    :meth:`event`): a contact is released when its force, compressive at the start of the step,
    would pull at its end (the release at the zero of the force, interpolated linearly); a free
    gap that the step would close is an impact (at the zero of the gap), an inelastic one
    (:meth:`impact`: the node on the rod stops, the pair takes its momentum-conserving common
    velocity; the kinetic energy lost is booked as dissipated). A persistent contact is a
    constraint, not a sequence of impacts."""

    def __init__(self, model):
        self.inner = model.inner
        self.r_rod = model.r_rod
        p = model.split
        self.pair = (p, p + 1) if p < model.n_elements else None
        self.rod = model.inner == ROD  # the compact starts on the rod
        self.tied = self.pair is not None  # and on the shell
        self.force = [0.0, 0.0]  # contact forces (compressive > 0) at the end of the last step
        self.switched_at = [-1.0, -1.0]  # when each contact last changed

    def holds_inner(self):
        """True when the inner node is held (the axis, or the compact on the rod)."""
        return self.inner == AXIS or (self.inner == ROD and self.rod)

    def holding(self, x):
        """The holding contacts at the start of a step from radii ``x`` (:data:`Holding`)."""
        p, s = self.pair if self.pair is not None else (0, 0)
        target = 0.0 if self.inner == AXIS else self.r_rod - float(x[0])
        return Holding(bool(self.holds_inner()), target, bool(self.tied), int(p), int(s))

    def residual(self, R, du, x):
        """The residual ``R`` with the active contacts at increment ``du`` from ``x``: the held
        inner node's row its position error; the tied pair's force rows summed into the powder
        node, the shell node's row the closed gap (:func:`constrained_residual`)."""
        Rc = np.empty_like(R)
        constrained_residual(R, du, x, self.holding(x), Rc)
        return Rc

    def jacobian(self, ab, x):
        """The rows of :meth:`residual` in the banded Jacobian ``ab`` (``l = 1``, ``u = 2``, the
        unconstrained one on entry; changed in place; :func:`constrain_band`)."""
        constrain_band(ab, self.holding(x))

    def forces(self, R):
        """Contact forces (compressive > 0) of the holding contacts at a converged step, from the
        unconstrained residual ``R`` (what the rod or the powder must supply); 0 when free."""
        f_rod = float(R[0]) if self.inner == ROD and self.rod else 0.0
        f_pair = float(R[self.pair[1]]) if self.tied else 0.0
        return [f_rod, f_pair]

    def event(self, x0, x1, R, fscale, skip=()):
        """The first contact event within a converged step from ``x0`` to ``x1`` (``R`` its
        unconstrained residual): ``(s, k)`` with ``s`` the fraction of the step at which contact
        ``k`` (0 the rod, 1 the powder/shell pair; none in ``skip``) changes, or None."""
        first = None
        f1 = self.forces(R)
        for k, held in ((0, self.rod if self.inner == ROD else None), (1, self.tied if self.pair else None)):
            if held is None or k in skip:
                continue
            if held:
                f0 = max(self.force[k], 0.0)
                if f1[k] >= -PULL_TOL * fscale:
                    continue
                s = f0 / (f0 - f1[k])
            else:
                g0, g1 = self._gap(k, x0), self._gap(k, x1)
                if g1 >= 0.0:
                    continue
                s = max(g0, 0.0) / (max(g0, 0.0) - g1)
            if first is None or s < first[0]:
                first = (s, k)
        return first

    def event_value(self, k, x, R):
        """What contact ``k``'s event is a zero of, at the end of a converged step (radii ``x``,
        unconstrained residual ``R``): its force while held, its gap while free."""
        held = self.rod if k == 0 else self.tied
        return self.forces(R)[k] if held else self._gap(k, x)

    def _gap(self, k, x):
        if k == 0:
            return x[0] - self.r_rod
        p, s = self.pair
        return x[s] - x[p]

    def frozen(self, t):
        """The contacts that changed at time ``t``: they do not change again at ``t`` (a contact
        that would close and open at one instant, free motion pressing and the held contact
        pulling, keeps its state for a step instead of chattering)."""
        return {k for k in (0, 1) if self.switched_at[k] == t}

    def spurious_release(self, x1, t):
        """The contact released at ``t`` (:meth:`frozen`, free now) that a step from ``t`` to radii
        ``x1`` would close again (its gap negative at the end: the compact on the rod, the powder in
        the shell), or None. Such a release was spurious: free motion presses where the held
        contact pulled, at one instant; the contact holds on instead (the pair or node still moves
        as one, its velocities equal since the release: re-closing dissipates nothing). Its event
        within the step cannot be found, the gap starting at zero, and a step taken free would end
        inside the rod or the shell, the next step's impact booking the overlap as dissipation
        (the default scene at T/200 lost 7.7 % of its energy balance so)."""
        for k in self.frozen(t):
            held = self.rod if k == 0 else self.tied
            if k == 0 and self.inner != ROD or k == 1 and self.pair is None:
                continue
            if not held and self._gap(k, x1) < 0.0:
                return k
        return None

    def switch(self, k, v, a, mass_node, g, t):
        """Contact ``k`` changes at the current step boundary: a release (the released nodes'
        accelerations become those of free motion, ``-g / M`` with ``g`` the integrator's force,
        so that no contact force acts after the release) or an impact (:meth:`impact`). Returns
        the kinetic energy the impact dissipates (0 for a release)."""
        if k == 0:
            self.rod = not self.rod
            closing = self.rod
            nodes = (0,)
        else:
            self.tied = not self.tied
            closing = self.tied
            nodes = self.pair
        self.force[k] = 0.0
        self.switched_at[k] = t
        if closing:
            return self.impact(v, a, mass_node)
        for i in nodes:
            a[i] = -g[i] / mass_node[i]
        return 0.0

    def impact(self, v, a, mass_node):
        """The holding contacts' velocities and accelerations (changed in place): a node on the rod
        (or the axis) at rest, a tied pair with the momentum-conserving common velocity and its
        mass-weighted acceleration (the pair's equation of motion, the contact force being
        internal to it). Returns the kinetic energy this dissipates (an impact's; zero to
        round-off in a persistent contact)."""
        M = mass_node
        ke0 = 0.5 * np.sum(M * v * v)
        if self.holds_inner():
            v[0] = a[0] = 0.0
        if self.tied:
            p, s = self.pair
            mp, ms = M[p], M[s]
            v[p] = v[s] = (mp * v[p] + ms * v[s]) / (mp + ms)
            a[p] = a[s] = (mp * a[p] + ms * a[s]) / (mp + ms)
        return ke0 - 0.5 * np.sum(M * v * v)

    def hold(self, x1):
        """Positions of the holding contacts at the end of a step (to round-off already)."""
        if self.inner == ROD and self.rod:
            x1[0] = self.r_rod
        if self.tied:
            p, s = self.pair
            x1[s] = x1[p]
