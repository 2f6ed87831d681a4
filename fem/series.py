"""Short series for the small arguments of explicit steps (docs/fem.md, "Time integration"): a CFL
step changes lengths, radii and porosities by small fractions, where a few multiply-adds give
``ln(1 + x)`` and ``exp(x)`` to round-off, with no call (and no branch: the element loops that use
them vectorize). Each has a cut-off below which its first neglected term is under half an ulp of
the sum, and a form that falls back on ``math`` beyond it.
"""
import math

from numba import njit

#: Below this ``|x|`` :func:`log1p` sums :func:`log1p_series` (its first neglected term, ``x^8 / 8``,
#: is below half an ulp of the sum there), above it calls ``math.log1p``.
LOG1P_SERIES = 6e-3
#: Below this ``|x|`` :func:`exp` sums its series (first neglected term ``x^7 / 5040``).
EXP_SERIES = 4e-3
#: Below this ``y >= 0`` :func:`sqrt1p` sums its series (first neglected term ``7 y^5 / 256``).
SQRT1P_SERIES = 1e-4
THIRD, SIXTH, SEVENTH = 1.0 / 3.0, 1.0 / 6.0, 1.0 / 7.0
C24, C120, C720 = 1.0 / 24.0, 1.0 / 120.0, 1.0 / 720.0


@njit(cache=True, error_model="numpy", inline="always")
def log1p_series(x):
    """The series ``x - x^2/2 + ... - x^6/6 + x^7/7`` of ``ln(1 + x)`` (to round-off for
    ``|x| <`` :data:`LOG1P_SERIES`)."""
    return x * (1.0 - x * (0.5 - x * (THIRD - x * (0.25 - x * (0.2 - x * (SIXTH - x * SEVENTH))))))


@njit(cache=True, error_model="numpy", inline="always")
def log1p(x):
    """``ln(1 + x)``: :func:`log1p_series` for ``|x| <`` :data:`LOG1P_SERIES`, else ``math.log1p``."""
    if abs(x) < LOG1P_SERIES:
        return log1p_series(x)
    return math.log1p(x)


@njit(cache=True, error_model="numpy", inline="always")
def exp(x):
    """``exp(x)``: the series ``1 + x + ... + x^6/720`` for ``|x| <`` :data:`EXP_SERIES`, else
    ``math.exp``."""
    if abs(x) < EXP_SERIES:
        return 1.0 + x * (1.0 + x * (0.5 + x * (SIXTH + x * (C24 + x * (C120 + x * C720)))))
    return math.exp(x)


@njit(cache=True, error_model="numpy", inline="always")
def sqrt1p(y):
    """``sqrt(1 + y)`` for ``y >= 0``: the series ``1 + y/2 - y^2/8 + y^3/16 - 5 y^4/128`` below
    :data:`SQRT1P_SERIES`, else ``math.sqrt``."""
    if y < SQRT1P_SERIES:
        return 1.0 + y * (0.5 - y * (0.125 - y * (0.0625 - y * 0.0390625)))
    return math.sqrt(1.0 + y)
