"""Artificial bulk viscosity of the explicit integrator (fem.md, "Time integration"): one function.

In compression (volume rate ``d = tr(d) < 0``) an element carries the viscous pressure

    q = rho h (c_l c max(-d_el, 0) + c_q h d^2),

``c`` the element's longitudinal elastic speed, ``d_el`` the *elastic* part of the volume rate
(``d`` less the plastic volume rate of the return mapping). The quadratic term captures the
compaction fronts (plastic shocks: its dissipation depends on the velocity jump only); the linear
term damps the ringing of elastic fronts. A linear term on the total rate, ``c_l c |d|`` (the usual
form), dissipates in proportion to the *elastic* sound speed wherever the powder compacts
plastically: with ``elastic_scale`` 100 it made the FE ``rho_end`` 1.1 % low at 200 elements. On
the elastic part of the rate it vanishes in the stiff limit (``d_el ~ 1/E``) and the error at a
given mesh no longer grows with the moduli (README, "Artificial viscosity").

The element's share of the stable step is ``Q = c_l c + c_q l |d|`` (``dt = l / (Q + sqrt(Q^2 +
c^2))``), with the full linear coefficient: a bound whatever the split of the rate.
"""
from numba import njit


@njit(cache=True, error_model="numpy", inline="always")
def bulk_viscosity(rho, h, ll, c, d, d_el, cl, cq):
    """``(q, Q)``: viscous pressure and step share of an element of length ``h`` (effective length
    ``ll`` for the step), density ``rho``, speed ``c``, volume rate ``d``, elastic part ``d_el``."""
    if d >= 0.0:
        return 0.0, 0.0
    q = rho * h * (cl * c * max(-d_el, 0.0) + cq * h * d * d)
    return q, cl * c + cq * ll * (-d)
