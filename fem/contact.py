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


def gaps(model, x):
    """``(gap_rod, gap_shell)`` at nodal radii ``x`` (m; 0 where there is no such contact)."""
    gap_rod = float(x[0] - model.r_rod) if model.inner == ROD else 0.0
    p = model.split
    gap_shell = float(x[p + 1] - x[p]) if p < model.n_elements else 0.0
    return gap_rod, gap_shell


class ActiveSet:
    """The implicit integrator's contacts (:mod:`fem.implicit`): which unilateral contacts hold in
    the current step, and what they do to its residual, Jacobian and end-of-step state.

    The rod holds the inner node (``du_0 = r_m - x_0``) while its reaction is compressive; the
    powder/shell interface nodes are tied (gap closed) while their contact force is compressive
    (the axis, ``r_m = 0``, always holds its node). A tied pair or a node on the rod then moves
    with the momentum-conserving common velocity (an impact's loss of kinetic energy is booked as
    dissipated)."""

    def __init__(self, model):
        self.inner = model.inner
        self.r_rod = model.r_rod
        p = model.split
        self.pair = (p, p + 1) if p < model.n_elements else None
        self.rod = model.inner == ROD  # the compact starts on the rod
        self.tied = self.pair is not None  # and on the shell

    def save(self):
        """The active set, to :meth:`restore` after a failed attempt."""
        return self.rod, self.tied

    def restore(self, saved):
        self.rod, self.tied = saved

    def holds_inner(self):
        """True when the inner node is held (the axis, or the compact on the rod)."""
        return self.inner == AXIS or (self.inner == ROD and self.rod)

    def residual(self, R, du, x):
        """The residual ``R`` with the active contacts at increment ``du`` from ``x``: the held
        inner node's row its position error; the tied pair's force rows summed into the powder
        node, the shell node's row the closed gap."""
        Rc = R.copy()
        if self.holds_inner():
            target = 0.0 if self.inner == AXIS else self.r_rod - x[0]
            Rc[0] = du[0] - target
        if self.tied:
            p, s = self.pair
            Rc[p] = R[p] + R[s]
            Rc[s] = (x[s] + du[s]) - (x[p] + du[p])
        return Rc

    def jacobian(self, ab):
        """The rows of :meth:`residual` in the banded Jacobian ``ab`` (``l = 1``, ``u = 2``, the
        unconstrained one on entry; changed in place)."""
        N = ab.shape[1]
        if self.holds_inner():
            ab[2, 0] = 1.0
            ab[1, 1] = 0.0
        if self.tied:
            p, s = self.pair
            # row p += row s: row s has (s, s) and (s, s + 1); row p has no (p, s) coupling (split)
            ab[1, s] = ab[2, s]  # (p, s)
            if s + 1 < N:
                ab[0, s + 1] = ab[1, s + 1]  # (p, s + 1)
            # row s: x_s - x_p
            ab[2, s] = 1.0
            ab[3, p] = -1.0
            if s + 1 < N:
                ab[1, s + 1] = 0.0

    def update(self, R, fscale, x1):
        """Check the active set at a converged step (``R`` the unconstrained residual, ``fscale``
        its force scale, ``x1`` the end-of-step radii): True if it holds, else switched (the step
        is to be redone)."""
        ok = True
        if self.inner == ROD:
            if self.rod and R[0] < -1e-9 * fscale:  # the rod would have to pull
                self.rod, ok = False, False
            elif not self.rod and x1[0] < self.r_rod:
                self.rod, ok = True, False
        if self.pair is not None:
            p, s = self.pair
            if self.tied and R[s] < -1e-9 * fscale:  # the contact force on the shell would pull it in
                self.tied, ok = False, False
            elif not self.tied and x1[s] < x1[p]:
                self.tied, ok = True, False
        return ok

    def project(self, x1, v1, a1, mass_node):
        """End of a step: a node on the rod (or the axis) at rest, a tied pair with the
        momentum-conserving common velocity and acceleration (changed in place). Returns the
        kinetic energy this dissipates (an impact's)."""
        M = mass_node
        ke0 = 0.5 * np.sum(M * v1 * v1)
        if self.inner == ROD and self.rod:
            v1[0] = a1[0] = 0.0
            x1[0] = self.r_rod  # (to round-off already)
        if self.inner == AXIS:
            v1[0] = a1[0] = 0.0
        if self.tied:
            p, s = self.pair
            x1[s] = x1[p]  # (to round-off already)
            mp, ms = M[p], M[s]
            v1[p] = v1[s] = (mp * v1[p] + ms * v1[s]) / (mp + ms)
            a1[p] = a1[s] = (mp * a1[p] + ms * a1[s]) / (mp + ms)
        ke1 = 0.5 * np.sum(M * v1 * v1)
        return ke0 - ke1
