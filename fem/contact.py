"""Contacts (docs/fem.md, "Kinematics"): the rigid rod, and the powder/shell interface.

- The axis (``r_m = 0``): symmetry, ``u = 0`` (:data:`AXIS`).
- The rod (:data:`ROD`): unilateral. The compact cannot penetrate it but may lift off (no
  tension, no adhesion): the inner node moves freely unless its step would take it inside
  ``r_m``; it then stops on the rod (an inelastic impact on a rigid body).
- Powder and shell are two bodies, each with its own interface node (``split``, ``split + 1``;
  :mod:`fem.kernels`): free while the gap is open; when a step would close the gap or press the
  nodes into each other, equal and opposite impulses (momentum conserved) make the gap exactly
  zero at the end of the step. In lasting contact these impulses are the compressive contact
  force; the nodes separate as soon as the free motion opens the gap (the pressure would turn
  tensile); closing again is an inelastic impact.
- :data:`FREE`: a free inner surface (the verification tubes).

What the impulses dissipate is booked in the energy balance (slot :data:`fem.kernels.W_CONTACT`):
the impulse ``J`` on a node changes its kinetic energy by ``J (v_old + v_new) / 2`` in the
central-difference energy identity (half-step velocities before and after the step), so the
dissipation is ``-sum J (v_old + v_new) / 2`` (zero in lasting contact, where the two nodes move
together; ``m v^2 / 2`` of the relative motion at an impact).
"""
from numba import njit

from .kernels import W_CONTACT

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
