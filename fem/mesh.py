"""Mesh, basis and the weak forms of the 1D radial axisymmetric model (docs/fem.md, "Kinematics").

P1 elements on a :class:`skfem.MeshLine` over the powder ``[r_m, R0]`` and the shell
``[R0, R_c0]`` (powder elements first; the two regions share the interface node). The weight of
every integral is ``2 pi r`` (per unit length of the cylinder). One quadrature point per element
(the midpoint): with it the discrete volume rate ``d_r + d_theta`` is exactly
``dV_e/dt / V_e``, so density ``m_e / V_e`` and the strains agree (mass is exact).

Forms (scikit-fem style, plain functions):

- :data:`mass` ``rho0 u v 2 pi r`` (initial configuration; lumped by row sums),
- :data:`internal_force` ``(sigma_r v' + sigma_theta v / r) 2 pi r`` (current configuration),

and :func:`internal_force_kernel`, the same linear form hand-vectorised for the explicit steps
(checked against scikit-fem's assembly in ``tests/fem/test_mesh.py``).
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


def radial_nodes(r_m, R0, R_c0, elements_powder, elements_shell, shell_grading=1.0):
    """Nodal radii and element regions for given element counts (no shell region if ``R_c0 = R0``):
    uniform powder elements, shell elements graded by ``shell_grading`` (outermost / innermost
    element size)."""
    return _join(graded(r_m, R0, elements_powder),
                 graded(R0, R_c0, elements_shell, shell_grading) if R_c0 > R0 else None)


def _join(rp, rs):
    region = np.zeros(rp.size - 1, dtype=np.int64)
    if rs is None:
        return rp, region
    return np.r_[rp, rs[1:]], np.r_[region, np.full(rs.size - 1, SHELL, dtype=np.int64)]


# ---------------------------------------------------------------------------------------------
# automatic mesh (the default): see the README, "Mesh"
N_POWDER = 200  # powder elements across a thick layer (the default scene: 45 um elements)
H_POWDER_MIN = 1.0 / 400.0  # thinnest powder element, as a fraction of the powder radius R0
N_POWDER_MIN = 4  # fewest powder elements across a thin layer
N_SHELL = 20  # shell elements at most L_s / N_SHELL long ...
N_WAVE = 40  # ... and at most 1/N_WAVE of the shell's elastic wavelength c_s T
SHELL_GROWTH = 1.1  # largest size ratio of neighbouring shell elements


def powder_count(r_m, R0, refinement=1.0):
    """Powder elements of the automatic mesh: ``N_POWDER`` across the layer, but none thinner than
    ``H_POWDER_MIN R0`` and never fewer than ``N_POWDER_MIN``, times ``refinement`` (rounded; at
    least 1: a refinement study's coarse levels may have ``refinement < 1``).

    A thin layer (its elastic transit time far below the pulse) compacts nearly uniformly; 200
    elements in it would only shrink the explicit step (a 10 um layer: 50 nm elements, 5 ps)."""
    n = min(N_POWDER, math.floor((R0 - r_m) / (H_POWDER_MIN * R0) + 1e-9))
    return max(1, round(max(N_POWDER_MIN, n) * refinement))


def _growth(h0, h_max):
    """The sizes of the growing part of a shell mesh: ``h0 SHELL_GROWTH^i`` below ``h_max``."""
    k = 0 if h_max <= h0 else math.ceil(math.log(h_max / h0) / math.log(SHELL_GROWTH) - 1e-12)
    return h0 * SHELL_GROWTH ** np.arange(k)


def shell_count(L, h0, h_max):
    """The number of elements :func:`shell_sizes` gives (without building them)."""
    h_max = max(h_max, h0)
    g = np.cumsum(_growth(h0, h_max))
    top = L * (1.0 + 1e-12)
    if g.size and g[-1] > top:
        return max(1, int(np.searchsorted(g, top, side="right")))
    total = g[-1] if g.size else 0.0
    return max(1, g.size + math.floor((top - total) / h_max))


def shell_sizes(L, h0, h_max):
    """Element sizes over a shell of thickness ``L``: ``h0`` at the powder, growing by at most
    ``SHELL_GROWTH`` per element up to ``h_max``; the sizes that fit are stretched by
    ``L / sum >= 1`` to fill ``L`` exactly, so none is below ``h0`` (one element if ``L < h0``)."""
    h_max = max(h_max, h0)
    n = shell_count(L, h0, h_max)
    g = _growth(h0, h_max)
    sizes = g[:n] if n <= g.size else np.r_[g, np.full(n - g.size, h_max)]
    if sizes.sum() > L * (1.0 + 1e-12):  # L < h0: one element
        return np.array([L])
    return sizes * (L / sizes.sum())


def _shell_limits(r_m, R0, R_c0, c_ratio, wavelength, elements_powder, refinement):
    """``(L, h0, h_max)`` of the automatic shell mesh (:func:`scene_nodes`)."""
    L = R_c0 - R0
    return L, (R0 - r_m) / elements_powder * c_ratio, min(L / N_SHELL, wavelength / N_WAVE) / refinement


def scene_counts(r_m, R0, R_c0, c_ratio, wavelength=math.inf, elements_powder=None, elements_shell=None,
                 refinement=1.0):
    """``(powder, shell)`` element counts of :func:`scene_nodes` with the same arguments, computed
    without building the mesh (a run is refused on its size before anything of that size exists;
    a scene's: :func:`fem.model.element_counts`)."""
    n = powder_count(r_m, R0, refinement) if elements_powder is None else int(elements_powder)
    if not R_c0 > R0:
        return n, 0
    if elements_shell is not None:
        return n, int(elements_shell)
    return n, shell_count(*_shell_limits(r_m, R0, R_c0, c_ratio, wavelength, n, refinement))


def scene_nodes(r_m, R0, R_c0, c_ratio, wavelength=math.inf, elements_powder=None, elements_shell=None,
                shell_grading=1.0, refinement=1.0):
    """Nodal radii and element regions of a scene's mesh (docs/fem.md "Mesh": no region dictates the
    step for the other). A count given (``elements_powder``, ``elements_shell``, the scene's ``[fem]``
    keys) is used as given (uniform powder,
    shell graded by ``shell_grading``); ``None`` is the automatic mesh:

    - powder: :func:`powder_count` uniform elements of size ``h_p``;
    - shell: :func:`shell_sizes` from ``h_p c_ratio`` at the powder (``c_ratio = c_shell /
      c_powder``, the powder's initial speed: a shell element there has the elastic transit time
      of a loose powder element, so the shell never sets a smaller step than the powder, whose
      step only shrinks as it compacts, and the interface reflects no spurious wave from a jump
      in element size) up to
      ``min(L_s / N_SHELL, wavelength / N_WAVE) / refinement`` (``wavelength = c_shell T``).

    ``refinement`` divides the automatic sizes (refinement studies; a power of two there, below 1
    on the coarse levels of a study whose finest level is the scene's own mesh)."""
    n = powder_count(r_m, R0, refinement) if elements_powder is None else int(elements_powder)
    rp = np.linspace(r_m, R0, n + 1)
    if not R_c0 > R0:
        return _join(rp, None)
    if elements_shell is not None:
        return _join(rp, graded(R0, R_c0, int(elements_shell), shell_grading))
    L, h0, h_max = _shell_limits(r_m, R0, R_c0, c_ratio, wavelength, n, refinement)
    return _join(rp, R0 + np.r_[0.0, np.cumsum(shell_sizes(L, h0, h_max))])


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
    """Row-sum lumped mass of :data:`mass` (per unit length), in closed form: element ``e`` on
    ``a < b`` gives its left node ``pi rho0 h (2 a + b) / 3`` and its right one ``pi rho0 h (a + 2 b) / 3``
    (``h = b - a``: ``int rho0 N 2 pi r dr`` of each hat function, exact), the same to round-off as
    scikit-fem's assembly of :data:`mass` (:func:`assemble_lumped_mass`, the reference) without
    building a basis per run (1.4 ms, a tenth of a small run's preparation)."""
    r0 = np.asarray(r0, dtype=float)
    a, b = r0[:-1], r0[1:]
    w = (np.pi / 3.0) * np.asarray(rho0, dtype=float) * (b - a)
    m = np.zeros(r0.size)
    m[:-1] += w * (2.0 * a + b)
    m[1:] += w * (a + 2.0 * b)
    return m


def assemble_lumped_mass(r0, rho0):
    """Row-sum lumped mass from scikit-fem's assembly of :data:`mass` on the initial mesh
    (``rho0`` per element; quadrature exact for the cubic integrand): the reference for
    :func:`lumped_mass`."""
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
