"""Mesh, basis and the weak forms of the 1D radial axisymmetric model (fem.md, "Kinematics").

P1 elements on a :class:`skfem.MeshLine` over the powder ``[r_m, R0]`` and the shell
``[R0, R_c0]`` (powder elements first; the two regions share the interface node). The weight of
every integral is ``2 pi r`` (per unit length of the cylinder). One quadrature point per element
(the midpoint): with it the discrete volume rate ``d_r + d_theta`` is exactly
``dV_e/dt / V_e``, so density ``m_e / V_e`` and the strains agree (mass is exact).

Forms (scikit-fem style, plain functions):

- :data:`mass` ``rho0 u v 2 pi r`` (initial configuration; lumped by row sums),
- :data:`internal_force` ``(sigma_r v' + sigma_theta v / r) 2 pi r`` (current configuration),

and :func:`internal_force_kernel`, the same linear form hand-vectorised for the explicit steps
(checked against scikit-fem's assembly in ``tests/test_fem_mesh.py``).
"""
import math

import numpy as np
from numba import njit
from skfem import Basis, BilinearForm, ElementLineP1, LinearForm, MeshLine, asm

POWDER, SHELL = 0, 1


def graded(a, b, n, ratio=1.0):
    """``n + 1`` points from ``a`` to ``b``; element sizes grow geometrically by ``ratio`` overall
    (last / first size); ``ratio = 1``: uniform."""
    if n < 1:
        raise ValueError("need at least one element")
    if ratio == 1.0 or n == 1:
        return np.linspace(a, b, n + 1)
    q = ratio ** (1.0 / (n - 1))
    h = q ** np.arange(n)
    return a + (b - a) * np.r_[0.0, np.cumsum(h) / h.sum()]


def radial_nodes(r_m, R0, R_c0, n_powder, n_shell, shell_grading=1.0):
    """Nodal radii and element regions for a scene's geometry (no shell region if ``R_c0 = R0``).

    The shell may be graded (``shell_grading`` = outermost / innermost element size, > 1 for thick
    shells, where the fields vary most near the powder)."""
    r = graded(r_m, R0, n_powder)
    region = np.zeros(n_powder, dtype=np.int64)
    if R_c0 > R0:
        rs = graded(R0, R_c0, n_shell, shell_grading)
        r = np.r_[r, rs[1:]]
        region = np.r_[region, np.ones(n_shell, dtype=np.int64)]
    return r, region


def make_basis(r):
    """P1 basis with one (midpoint) quadrature point on the line mesh with nodes ``r``."""
    mesh = MeshLine(np.asarray(r, dtype=float))
    return Basis(mesh, ElementLineP1(), intorder=1)


@BilinearForm
def mass(u, v, w):
    """Consistent mass ``rho0 u v 2 pi r``."""
    return w.rho0 * u * v * 2.0 * np.pi * w.x[0]


@LinearForm
def internal_force(v, w):
    """Internal force ``(sigma_r v' + sigma_theta v / r) 2 pi r`` in the current configuration
    (principal stresses, plane strain; ``d_r = dv/dr``, ``d_theta = v/r``)."""
    r = w.x[0]
    return (w.sr * v.grad[0] + w.st * v / r) * 2.0 * np.pi * r


def lumped_mass(r0, rho0):
    """Row-sum lumped mass from scikit-fem's assembly of :data:`mass` on the initial mesh
    (``rho0`` per element; quadrature exact for the cubic integrand)."""
    basis = Basis(MeshLine(np.asarray(r0, dtype=float)), ElementLineP1(), intorder=3)
    rho = np.repeat(np.asarray(rho0, dtype=float)[:, None], basis.X.shape[1], axis=1)
    M = asm(mass, basis, rho0=rho)
    return np.asarray(M.sum(axis=1)).ravel()


def element_masses(r0, rho0):
    """Exact element masses per unit length ``rho0 pi (r_b^2 - r_a^2)`` (fixed for the run)."""
    r0 = np.asarray(r0, dtype=float)
    return np.asarray(rho0, dtype=float) * np.pi * (r0[1:] ** 2 - r0[:-1] ** 2)


def assemble_internal_force(x, sr, st):
    """scikit-fem's assembly of :data:`internal_force` at nodal radii ``x`` with element-constant
    stresses (the reference for :func:`internal_force_kernel`)."""
    basis = make_basis(x)
    nq = basis.X.shape[1]
    return asm(internal_force, basis, sr=np.repeat(sr[:, None], nq, 1), st=np.repeat(st[:, None], nq, 1))


@njit(cache=True, error_model="numpy")
def internal_force_kernel(x, sr, st, f):
    """:data:`internal_force` with one midpoint quadrature point, hand-vectorised:
    ``f_a = 2 pi (-r_c sigma_r + sigma_theta h / 2)``, ``f_b = 2 pi (r_c sigma_r + sigma_theta h / 2)``."""
    f[:] = 0.0
    two_pi = 2.0 * math.pi
    for e in range(x.size - 1):
        h = x[e + 1] - x[e]
        rc = 0.5 * (x[e + 1] + x[e])
        a = two_pi * rc * sr[e]
        b = two_pi * 0.5 * h * st[e]
        f[e] += b - a
        f[e + 1] += a + b
