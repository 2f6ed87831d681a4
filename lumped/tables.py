"""Eq. (1) along the uniform path, tabulated once per scene for the compiled kernel.

Along the uniform path every coefficient of (1) is a function of ``R`` alone, and (1) is affine in
the pressure excess and in ``v0^2``: ``a0 = g1(R) (p_c(t) - p_c,el(R) - p_el(R)) + g2(R) v0^2``.
``g1`` and ``g2`` are read off :func:`lumped.motion.acceleration` itself (at unit excess and unit
speed) and ``p_el = k(R) tau0`` off :func:`lumped.uniform.p_el` at unit ``tau0``: no formula is
written again here. (``p_c,el`` of (3) is cheap and varies fast near ``R0`` through
``sqrt(eps0 + ...)``: the kernel evaluates it directly.) These are smooth in
``s = sqrt(theta)`` except ``p_el``, which grows like ``1/s`` (so ``s k`` is stored) and whose
``tau0`` has the hardening's own singularity at ``theta0`` (kept in the exact-slope Hermite spline
of :class:`lumped.uniform.UniformPath`). Cubic splines on the path's nodes reproduce the direct
evaluation to about 1e-12 (tests check it), and make the right-hand side several times cheaper.
"""
import numpy as np
from scipy.interpolate import CubicSpline

from base.compiled import interpreted

from . import copper
from .motion import acceleration
from .uniform import R_c_of_R, R_of_theta, p_el

#: rows of the coefficient array
TAU0, SK, G1, G2 = range(4)


def path_tables(path, R_c0, rho_max, rho_c=copper.rho_c):
    """``(x, C)``: breakpoints in ``s`` and the cubic coefficients ``C[i, row, k]`` (interval,
    row ``TAU0, SK, G1, G2``, power ``3 - k`` as in scipy's PPoly) along ``path``
    (a :class:`lumped.uniform.UniformPath`). The laws run on arrays, interpreted (numpy: nothing
    compiled to load for a table made once per scene)."""
    with interpreted():
        return _path_tables(path, R_c0, rho_max, rho_c)


def _path_tables(path, R_c0, rho_max, rho_c):
    r_m, R0, theta0 = path.r_m, path.R0, path.theta0
    # the smooth rows are splined on the path's uniform nodes (the cluster of nodes at theta0, there
    # for tau0's singular slope, would make a global spline ring) and re-expanded on all its nodes
    su = path.s_uniform
    se = np.maximum(su, 1e-9)  # the s = 0 node: the limit, to O(1e-18)
    theta = se * se
    R = R_of_theta(theta, r_m, R0, theta0)
    sk = se * p_el(theta, R, r_m, 1.0)
    S1 = S2 = np.zeros_like(su)
    if R_c0 > R0:
        R_c = R_c_of_R(R, R0, R_c0)
        S1 = 2.0 * np.log(R_c / R)
        S2 = S1 - 1.0 + (R / R_c) ** 2
    rho = rho_max * (1.0 - theta)
    g1 = acceleration(R, 0.0, theta, rho, rho_c, r_m, 1.0, S1, S2)
    g2 = acceleration(R, 1.0, theta, rho, rho_c, r_m, 0.0, S1, S2)
    s = path.s
    left = s[:-1]
    C = np.empty((4, 4, s.size - 1))
    C[TAU0] = path.tau0_spline.c
    for row, values in ((SK, sk), (G1, g1), (G2, g2)):
        spline = CubicSpline(su, values)
        C[row] = [spline(left, 3) / 6.0, spline(left, 2) / 2.0, spline(left, 1), spline(left)]
    # interval-major layout: the four cubics of one interval are adjacent in memory
    return np.ascontiguousarray(s), np.ascontiguousarray(C.transpose(2, 0, 1))
