"""Compiled element loops shared by both integrators (docs/fem.md, "Kinematics", "Time integration"):
strain increments, wave speed, the stable step and the artificial bulk viscosity, internal forces
and their tangent, the constitutive update of every element.

Updated Lagrangian: nodes move with the material; the strain increment of a step from nodal
radii ``x0`` to ``x1`` is logarithmic, ``deps_r = ln(h1/h0)``, ``deps_theta = ln(r_c1/r_c0)``,
``deps_z = 0`` (plane strain), at the element midpoint (the quadrature point of
:mod:`fem.mesh`). Their sum is exactly ``ln(V1/V0)``: mass per element is fixed, density is
``m_e / V_e``.

Bodies and nodes: the powder and the shell are two bodies, each with its own interface node
(docs/fem.md, "Kinematics"). Elements are numbered powder first; element ``e`` spans the nodes
``a = e + (e >= split)`` and ``a + 1``, ``split`` being the first element of the second body
(``n``, no second body, when there is one body or the two share a node).

Kernels take named bundles (:data:`Body`, :data:`Law`, :data:`Points`), not positional lists.
"""
import math
from collections import namedtuple

import numpy as np
from numba import njit

from .materials import bulk_shear, copper_update, powder_young
from .mesh import POWDER, internal_force_kernel
from .series import log1p, sqrt1p
from .skorokhod import powder_update

#: A model's fixed arrays: lumped nodal masses, element masses, regions, moduli (``E`` times
#: ``elastic_scale``), Poisson ratios; ``split`` (see the module); ``inner`` (the inner boundary,
#: :mod:`fem.contact`), ``r_rod`` (rod radius); ``copper_hardening`` (False: tests only).
Body = namedtuple("Body", "mass_node mass_e region Eb nu split inner r_rod copper_hardening")
#: The powder's compiled hardening law (:func:`fem.materials.compile_hardening`).
Law = namedtuple("Law", "x c G_hi")
#: Per element material state: stress (n, 3), porosity, Gamma0, copper's plastic strain.
Points = namedtuple("Points", "sig th Gm ep")

YIELD_TOL = 1e-12  # plastic increment per step below which a point counts as not yielding


@njit(cache=True, error_model="numpy", inline="always")
def left_node(e, split):
    """The inner node of element ``e``."""
    return e + 1 if e >= split else e


@njit(cache=True, error_model="numpy", inline="always")
def log_strains(rh, rc):
    """Logarithmic strain increments ``(deps_r, deps_theta) = (ln(1 + rh), ln(1 + rc))`` of an element
    whose length and midpoint radius change by the fractions ``rh = dh / h0``, ``rc = drc / r_c0``:
    from the increments themselves, not from differences of positions, which lose digits on small
    steps (``deps_z = 0``)."""
    return log1p(rh), log1p(rc)


@njit(cache=True, error_model="numpy", inline="always")
def strain_increment(h0, rc0, dh, drc):
    """:func:`log_strains` of an element (length ``h0``, midpoint ``rc0``) whose length and midpoint
    change by ``dh``, ``drc``. Call only for an element that does not invert (:func:`inverts`)."""
    return log_strains(dh / h0, drc / rc0)


@njit(cache=True, error_model="numpy", inline="always")
def inverts(h0, rc0, dh, drc):
    """True if the step inverts the element (non-positive length or midpoint radius)."""
    return not (h0 + dh > 0.0 and rc0 + drc > 0.0)


@njit(cache=True, error_model="numpy")
def wave_speed(region, Eb, nu, theta, rho):
    """Longitudinal elastic wave speed ``sqrt((K + 4G/3)/rho)`` of one element."""
    E = powder_young(Eb, theta) if region == POWDER else Eb
    K, G = bulk_shear(E, nu)
    return math.sqrt((K + 4.0 * G / 3.0) / rho)


@njit(cache=True, error_model="numpy", inline="always")
def bulk_viscosity(rho_h, h, c, d, d_el, cl, cq):
    """Artificial bulk viscosity (docs/fem.md) for a volume rate ``d = tr(d) < 0`` (compression), 0
    otherwise: ``q = rho h (c_l c max(-d_el, 0) + c_q h d^2)`` (``rho_h = rho h``), ``d_el`` the
    *elastic* part of the volume rate (``d`` less the plastic volume rate of the return mapping).

    The quadratic term captures the compaction fronts (plastic shocks; its dissipation depends on
    the velocity jump only), the linear one damps the ringing of elastic fronts. The usual linear
    term ``c_l c |d|`` on the whole rate dissipates, wherever the powder compacts plastically, in
    proportion to the *elastic* speed ``c ~ sqrt(elastic_scale)``, and its error grew with the
    moduli. On the elastic part of the rate it vanishes in the stiff limit (``d_el ~ 1/E``), and the
    error at a mesh no longer grows with the moduli (docs/fem.md, "Time integration"; measured in
    docs/results.md). The stable step keeps the full linear share
    (:func:`element_step`), a bound whatever the split of the rate."""
    if d >= 0.0:
        return 0.0
    return rho_h * (cl * c * max(-d_el, 0.0) + cq * h * d * d)


@njit(cache=True, error_model="numpy", inline="always")
def element_rate2(ih, hr, c, c2, d, cl, cq):
    """The square of the reciprocal of :func:`element_step`, from ``1/h``, ``h/r_c``, ``c`` and
    ``c^2``: ``(Q/l + sqrt((Q/l)^2 + c^2/l^2))^2`` with ``1/l = sqrt(1 + (h/r_c)^2) / h`` and
    ``Q/l = c_l c/l + c_q |d|`` (compression; ``c^2/l^2`` alone otherwise: no root, and ``c``
    unused). The explicit steps take the largest over the elements: the element of the smallest
    step."""
    y = hr * hr
    if d >= 0.0:
        return c2 * (ih * ih * (1.0 + y))
    cL = c * ih * sqrt1p(y)
    QL = cl * cL - cq * d
    r = QL + math.sqrt(QL * QL + cL * cL)
    return r * r


@njit(cache=True, error_model="numpy", inline="always")
def element_step(h, rc, c, d, cl, cq):
    """Stable step of one element ``l / (Q + sqrt(Q^2 + c^2))``, with the viscosity's share
    ``Q = c_l c + c_q l |d|`` (compression only) and ``l = h / sqrt(1 + (h/r_c)^2)`` (the hoop
    stiffness shortens it near the axis); :func:`element_rate2` computes it."""
    return 1.0 / math.sqrt(element_rate2(1.0 / h, h / rc, c, c * c, d, cl, cq))


@njit(cache=True, error_model="numpy")
def stable_step(x, body, th, dvol, cl, cq):
    """Smallest :func:`element_step` over the elements at nodal radii ``x``. Returns ``(dt, element)``."""
    best = 1e300
    arg = 0
    for e in range(body.region.size):
        a = left_node(e, body.split)
        h = x[a + 1] - x[a]
        rc = 0.5 * (x[a + 1] + x[a])
        rho = body.mass_e[e] / (2.0 * math.pi * rc * h)
        c = wave_speed(body.region[e], body.Eb[e], body.nu[e], th[e], rho)
        dt = element_step(h, rc, c, dvol[e], cl, cq)
        if dt < best:
            best = dt
            arg = e
    return best, arg


@njit(cache=True, error_model="numpy")
def internal_forces(x, split, sr, st, f):
    """Internal nodal forces of :data:`fem.mesh.internal_force` (its compiled form, per body) for
    element stresses ``sr``, ``st`` at nodal radii ``x``."""
    n = sr.size
    if split >= n:
        internal_force_kernel(x, sr, st, f)
        return
    internal_force_kernel(x[:split + 1], sr[:split], st[:split], f[:split + 1])
    internal_force_kernel(x[split + 1:], sr[split:], st[split:], f[split + 1:])


@njit(cache=True, error_model="numpy")
def net_force(x, split, sig, q, p_out, f):
    """Net nodal force ``f_ext - f_int`` at ``x`` with the pressure ``p_out`` on the current outer surface."""
    n = q.size
    sr = np.empty(n)
    st = np.empty(n)
    for e in range(n):
        sr[e] = sig[e, 0] - q[e]
        st[e] = sig[e, 1] - q[e]
    internal_forces(x, split, sr, st, f)
    for i in range(x.size):
        f[i] = -f[i]
    f[x.size - 1] -= 2.0 * math.pi * x[x.size - 1] * p_out


@njit(cache=True, error_model="numpy")
def update_elements(x0, du, body, law, old, new, want_tangent, dplast, deps, depsp, D):
    """Constitutive update of every element from nodal radii ``x0`` to ``x0 + du`` (the implicit
    integrator's; the explicit one does the same inline, with cached moduli).

    Writes the new state ``new`` (:data:`Points`) from ``old``, the plastic increment ``dplast``
    (``dGamma0`` for powder, ``d eps_p`` for copper), the strain and plastic strain increments and,
    if ``want_tangent``, the consistent tangents ``D`` (n, 3, 3). Returns -1, or the index of the
    first inverted element or of a non-finite stress.
    """
    tmp_s = np.empty(3)
    tmp_D = np.empty((3, 3))
    tmp_p = np.empty(3)
    de = np.empty(3)
    for e in range(body.region.size):
        a = left_node(e, body.split)
        h0 = x0[a + 1] - x0[a]
        rc0 = 0.5 * (x0[a + 1] + x0[a])
        dh, drc = du[a + 1] - du[a], 0.5 * (du[a + 1] + du[a])
        if inverts(h0, rc0, dh, drc):
            return e
        de[0], de[1] = strain_increment(h0, rc0, dh, drc)
        de[2] = 0.0
        if body.region[e] == POWDER:
            th, g, dl, dg = powder_update(old.sig[e], old.th[e], old.Gm[e], de, body.Eb[e], body.nu[e], law.x,
                                          law.c, law.G_hi, want_tangent, tmp_s, tmp_D, tmp_p)
            new.th[e] = th
            new.Gm[e] = g
            new.ep[e] = old.ep[e]
            dplast[e] = dg
        else:
            dp = copper_update(old.sig[e], old.ep[e], de, body.Eb[e], body.nu[e], body.copper_hardening,
                               want_tangent, tmp_s, tmp_D, tmp_p)
            new.th[e] = 0.0
            new.Gm[e] = old.Gm[e]
            new.ep[e] = old.ep[e] + dp
            dplast[e] = dp
        for i in range(3):
            if not math.isfinite(tmp_s[i]):
                return e
            new.sig[e, i] = tmp_s[i]
            deps[e, i] = de[i]
            depsp[e, i] = tmp_p[i]
        if want_tangent:
            for i in range(3):
                for j in range(3):
                    D[e, i, j] = tmp_D[i, j]
    return -1


@njit(cache=True, error_model="numpy")
def tangent_force(x0, du, split, sig1, D, K_lo, K_di, K_up, fi):
    """Internal force at ``x1 = x0 + du`` and its consistent tangent ``d f_int / d x1`` (tridiagonal:
    ``K_lo[i] = K[i+1, i]``, ``K_di``, ``K_up[i] = K[i, i+1]``; no coupling across a body split)
    for the implicit integrator.

    ``f_a = 2 pi (-r_c s_r + s_t h/2)``, ``f_b = 2 pi (r_c s_r + s_t h/2)`` (:data:`fem.mesh.internal_force`)
    with ``s`` depending on ``deps_r = ln(h/h0)``, ``deps_theta = ln(r_c/r_c0)`` through ``D``."""
    two_pi = 2.0 * math.pi
    x1 = x0 + du
    sr = np.ascontiguousarray(sig1[:, 0])
    st = np.ascontiguousarray(sig1[:, 1])
    internal_forces(x1, split, sr, st, fi)
    K_lo[:] = 0.0
    K_di[:] = 0.0
    K_up[:] = 0.0
    for e in range(sr.size):
        a = left_node(e, split)
        h = x1[a + 1] - x1[a]
        rc = 0.5 * (x1[a + 1] + x1[a])
        s_r, s_t = sr[e], st[e]
        # derivatives wrt x_a (j = 0) and x_b (j = 1)
        for j in range(2):
            dh = -1.0 if j == 0 else 1.0
            der = dh / h
            det = 0.5 / rc
            dsr = D[e, 0, 0] * der + D[e, 0, 1] * det
            dst = D[e, 1, 0] * der + D[e, 1, 1] * det
            dfa = two_pi * (-0.5 * s_r - rc * dsr + 0.5 * h * dst + 0.5 * s_t * dh)
            dfb = two_pi * (0.5 * s_r + rc * dsr + 0.5 * h * dst + 0.5 * s_t * dh)
            if j == 0:
                K_di[a] += dfa
                K_lo[a] += dfb  # K[a+1, a]
            else:
                K_up[a] += dfa  # K[a, a+1]
                K_di[a + 1] += dfb

