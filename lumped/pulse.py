"""The magnetic pressure on the outer surface, eq. (11) of docs/model.md.

``shape = "sin2"``: ``p_c(t) = p_m sin^2(pi t / T)``, periodic (the paper's endless signal) or
limited to ``cycles`` periods (then 0 afterwards; ``cycles = 1`` is a single hump).
``shape = "step"``: the ``T -> 0`` limit, a constant ``p_m / 2`` from ``t = 0`` on.

In compiled code the shape is an integer code (:data:`SIN2`, :data:`STEP`) and an endless train
has ``cycles = inf``.
"""
import math

from numba import njit

SIN2 = 0
STEP = 1
SHAPES = {"sin2": SIN2, "step": STEP}


@njit(cache=True, error_model="numpy")
def p_c(t, p_m, T, shape, cycles):
    """Pressure on the outer surface at time ``t`` (Pa)."""
    if t < 0.0:
        return 0.0
    if shape == STEP:
        return 0.5 * p_m
    if t >= cycles * T:
        return 0.0
    s = math.sin(math.pi * t / T)
    return p_m * s * s


@njit(cache=True, error_model="numpy")
def next_start(t, P, p_m, T, shape, cycles):
    """Earliest time ``>= t`` at which ``p_c`` exceeds a resistance ``P`` held fixed (a body at
    rest restarts then); ``inf`` if it never does (end state of docs/model.md)."""
    if shape == STEP:
        return t if 0.5 * p_m > P else math.inf
    if not P < p_m:  # also a resistance without bound (NaN/inf at zero porosity)
        return math.inf
    t1 = T / math.pi * math.asin(math.sqrt(max(P, 0.0) / p_m))
    k = math.floor(t / T)
    phase = t - k * T
    if t1 < phase < T - t1:
        start = t  # already above the resistance
    elif phase <= t1:
        start = k * T + t1
    else:
        start = (k + 1.0) * T + t1
    if start >= cycles * T:
        return math.inf
    return start
