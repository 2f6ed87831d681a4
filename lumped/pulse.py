"""The magnetic pressure on the outer surface, eq. (11) of docs/model.md and its pulses as presses
make them (docs/model.md, "The pulse"): one named bundle, :class:`Load`, that every model takes
into compiled code, the pressure ``p_c(t, pulse)`` and the restart time from rest
``next_start(t, P, pulse)``.

Every shape is ``p_c(t) = p_m f(t / T)``, ``f <= 1`` (step: ``f = 1/2``):

- ``SIN2``: ``f(x) = decrement^x sin^2(pi x)``, endless or cut to ``cycles`` periods (then 0).
  ``decrement = 1`` is the paper's endless train (eq. (11)); below 1 each hump's envelope is
  ``decrement`` times the previous one (a capacitor bank's damped discharge); ``p_m`` is the
  envelope at ``t = 0`` (the first hump's peak lies below it, before ``T/2``: :func:`hump_peak`).
- ``STEP``: a constant ``p_m / 2`` from ``t = 0`` on (the ``T -> 0`` limit).
- ``TABLE``: a pressure trace, linear between its points ``(T tau_i, p_m f_i)``, 0 after the last.
- ``CURRENT``: a coil-current trace, the current linear between its points and the pressure
  ``mu0 (k I)^2 / 2`` of it: ``f = (f_i + ...)^2`` (``f_i = I_i / max |I|``), 0 after the last.

For the traces ``p_m`` is the peak pressure and ``T`` the duration of the first hump
(:func:`first_hump_end`); for every shape but the step the first hump is ``0 <= t <= T``.
Changing the amplitude or the time scale is ``pulse._replace(p_m=..., T=...)`` (a trace stretches
in time with ``T``); the scene's :class:`lumped.sections.Pulse` builds the bundle
(:meth:`lumped.sections.Pulse.load`).
"""
import math
from collections import namedtuple

import numpy as np

from base.compiled import njit

SIN2 = 0
STEP = 1
TABLE = 2
CURRENT = 3
SHAPES = {"sin2": SIN2, "step": STEP, "table": TABLE, "current": CURRENT}
#: The shapes given by a trace of points (:mod:`lumped.trace`).
TRACES = ("table", "current")

#: The pulse as compiled code takes it (see the module): ``shape`` (:data:`SHAPES`), ``p_m`` (Pa),
#: ``T`` (s), ``ln_decrement`` (``ln decrement <= 0``, per period; ``SIN2``), ``cycles`` (``inf``:
#: endless; ``SIN2``); a trace's normalised points ``tau`` (times over ``T``, from 0), ``f``
#: (pressure over its peak, or current over its largest magnitude), ``f_after`` (``f_after[i]``: the
#: largest pressure fraction at the points ``i, i+1, ...``: where nothing later exceeds a
#: resistance), ``area`` (``area[i]``: the integral of the pressure fraction over ``tau`` up to
#: point ``i``: :func:`impulse`), and a bucket index for the search of a point's segment (``bins``
#: buckets per unit of ``tau``; ``index[k]``: the segment holding ``tau = k / bins``). The analytic
#: shapes carry one-point arrays (one compiled type for all shapes).
Load = namedtuple("Load", "shape p_m T ln_decrement cycles tau f f_after area bins index")

_NONE = np.zeros(1)
_NO_INDEX = np.zeros(1, dtype=np.int64)


def sin2(p_m, T, decrement=1.0, cycles=math.inf):
    """The ``SIN2`` bundle: ``p_m decrement^(t/T) sin^2(pi t/T)``, for ``t < cycles T``."""
    return Load(SIN2, float(p_m), float(T), math.log(decrement), float(cycles), _NONE, _NONE, _NONE, _NONE,
                0.0, _NO_INDEX)


def step(p_m, T=1.0):
    """The ``STEP`` bundle: ``p_m / 2`` from ``t = 0`` on (``T`` a nominal time scale only)."""
    return Load(STEP, float(p_m), float(T), 0.0, math.inf, _NONE, _NONE, _NONE, _NONE, 0.0, _NO_INDEX)


def trace(shape, tau, f, p_m, T):
    """The ``TABLE`` or ``CURRENT`` bundle of normalised points ``tau`` (increasing, from 0) and
    ``f`` (``max f = 1``, or ``max |f| = 1`` for a current), at peak pressure ``p_m`` and time scale
    ``T`` (the point ``i`` at ``t = T tau_i``); the suffix maxima and the bucket index built here
    (:func:`trace_arrays`, once per trace: reuse them with ``_replace``)."""
    tau = np.ascontiguousarray(tau, dtype=float)
    f = np.ascontiguousarray(f, dtype=float)
    f_after, area, bins, index = trace_arrays(shape, tau, f)
    return Load(shape, float(p_m), float(T), 0.0, math.inf, tau, f, f_after, area, bins, index)


_new = tuple.__new__


def with_scales(pulse, p_m, T):
    """``pulse`` at amplitude ``p_m`` and time scale ``T`` (floats): ``pulse._replace(p_m=p_m,
    T=T)`` at a fifth of its cost (the threshold search and the design make one per run)."""
    return _new(Load, (pulse[0], p_m, T, *pulse[3:]))


def trace_arrays(shape, tau, f):
    """``(f_after, area, bins, index)`` of a trace (see :data:`Load`): as many buckets as points, so
    that a uniformly sampled trace finds its segment in one comparison."""
    g = f * f if shape == CURRENT else f
    f_after = np.maximum.accumulate(g[::-1])[::-1].copy()
    d = np.diff(tau)
    if shape == CURRENT:  # the integral of (a + (b - a) s)^2 over a segment
        pieces = d * (f[:-1] ** 2 + f[:-1] * f[1:] + f[1:] ** 2) / 3.0
    else:
        pieces = d * 0.5 * (f[:-1] + f[1:])
    area = np.concatenate(([0.0], np.cumsum(pieces)))
    n = tau.size
    bins = (n - 1) / tau[-1]
    k = np.arange(n)  # bucket k starts at tau = k / bins; the last (n - 1) at tau[-1]
    index = np.clip(np.searchsorted(tau, k / bins, side="right") - 1, 0, n - 2).astype(np.int64)
    return f_after, area, float(bins), index


@njit(cache=True, error_model="numpy", inline="always")
def segment(x, pulse):
    """The segment ``i`` (``tau[i] <= x < tau[i+1]``) of a trace holding ``0 <= x < tau[-1]``:
    its bucket narrows the search to the points of one bucket, bisected."""
    tau, index = pulse.tau, pulse.index
    k = min(int(x * pulse.bins), index.size - 2)
    lo, hi = index[k], index[k + 1]
    while hi > lo:
        mid = (lo + hi + 1) // 2
        if tau[mid] <= x:
            lo = mid
        else:
            hi = mid - 1
    while lo > 0 and tau[lo] > x:  # x rounded into the next bucket
        lo -= 1
    while lo < tau.size - 2 and tau[lo + 1] <= x:  # ... or into the previous one
        lo += 1
    return lo


@njit(cache=True, error_model="numpy", inline="always")
def trace_fraction(x, pulse):
    """``p_c / p_m`` of a trace at ``x = t / T`` (0 outside ``[0, tau[-1])``)."""
    tau, f = pulse.tau, pulse.f
    if not (0.0 <= x < tau[-1]):
        return 0.0
    i = segment(x, pulse)
    y = f[i] + (f[i + 1] - f[i]) * ((x - tau[i]) / (tau[i + 1] - tau[i]))
    if pulse.shape == CURRENT:
        return y * y
    return y


@njit(cache=True, error_model="numpy")
def impulse(t, pulse):
    """The pressure's integral ``int_0^t p_c dt'`` of a trace (Pa s): exact (a linear pressure's
    area, a linear current's square's), from :data:`Load`'s ``area`` at the points."""
    tau, f, area = pulse.tau, pulse.f, pulse.area
    x = t / pulse.T
    if not x > 0.0:
        return 0.0
    scale = pulse.p_m * pulse.T
    if x >= tau[-1]:
        return scale * area[-1]
    i = segment(x, pulse)
    s = x - tau[i]
    a = f[i]
    m = (f[i + 1] - a) / (tau[i + 1] - tau[i])
    if pulse.shape == CURRENT:
        piece = s * (a * a + s * (a * m + s * (m * m / 3.0)))
    else:
        piece = s * (a + 0.5 * m * s)
    return scale * (area[i] + piece)


@njit(cache=True, error_model="numpy", inline="always")
def p_c(t, pulse):
    """Pressure on the outer surface at time ``t`` (Pa), see the module."""
    if t < 0.0:
        return 0.0
    shape = pulse.shape
    if shape == STEP:
        return 0.5 * pulse.p_m
    if shape == SIN2:
        T = pulse.T
        if t >= pulse.cycles * T:
            return 0.0
        s = math.sin(math.pi * t / T)
        if pulse.ln_decrement == 0.0:
            return pulse.p_m * s * s
        return pulse.p_m * s * s * math.exp(pulse.ln_decrement * (t / T))
    return pulse.p_m * trace_fraction(t / pulse.T, pulse)


@njit(cache=True, error_model="numpy")
def _pressures(t, plain):
    pulse = Load(*plain)
    out = np.empty(t.size)
    for i in range(t.size):
        out[i] = p_c(t[i], pulse)
    return out


def pressures(t, pulse):
    """:func:`p_c` at the times ``t`` (s, an array), compiled: a trajectory's pressures or a plot's
    in one call (from Python each call of :func:`p_c` costs microseconds of typing the bundle)."""
    t = np.asarray(t, dtype=float)
    return _pressures(np.ascontiguousarray(t.ravel()), tuple(pulse)).reshape(t.shape)


@njit(cache=True, error_model="numpy")
def hump_peak(ln_decrement):
    """``(u, g)``: the phase ``u = t/T - k`` of the peak of each hump of a ``SIN2`` train and its
    height ``g`` relative to the hump's envelope at its start (``lambda = -ln decrement``:
    ``tan(pi u) = 2 pi / lambda``, ``g = exp(-lambda u) sin^2(pi u)``; ``(1/2, 1)`` undamped)."""
    lam = -ln_decrement
    if lam <= 0.0:
        return 0.5, 1.0
    u = math.atan(2.0 * math.pi / lam) / math.pi
    s = math.sin(math.pi * u)
    return u, math.exp(-lam * u) * s * s


@njit(cache=True, error_model="numpy")
def rising_phase(c, ln_decrement, u_peak):
    """The phase ``u < u_peak`` of a hump where ``exp(-lambda u) sin^2(pi u)`` rises through ``c``
    (``0 < c <`` the hump's peak): Newton on its logarithm, which is concave, from the undamped
    solution, which lies before the root; the iterates rise monotonically to it (never past it)."""
    lam = -ln_decrement
    u = math.asin(math.sqrt(c)) / math.pi
    lc = math.log(c)
    for _ in range(100):
        s = math.sin(math.pi * u)
        h = 2.0 * math.log(s) - lam * u - lc
        du = -h / (2.0 * math.pi * math.cos(math.pi * u) / s - lam)
        if not du > 0.0:
            break
        u = min(u + du, u_peak)
        if du <= 4e-16 * u:
            break
    return u


@njit(cache=True, error_model="numpy")
def _next_start_damped(t, P, pulse):
    """:func:`next_start` of a damped ``SIN2`` train, hump by hump (their peaks decrease)."""
    T, ln_d = pulse.T, pulse.ln_decrement
    x = t / T
    k = math.floor(x)
    u = x - k
    u_pk, g_pk = hump_peak(ln_d)
    c = P / (pulse.p_m * math.exp(ln_d * k))  # the resistance over hump k's envelope at its start
    s = math.sin(math.pi * u)
    if s * s * math.exp(ln_d * u) > c:
        return t  # already above the resistance
    if not c < g_pk:  # neither this hump nor any later (lower) one exceeds it
        return math.inf
    if u < u_pk:
        return max(t, (k + rising_phase(c, ln_d, u_pk)) * T)
    c = c / math.exp(ln_d)  # the next hump
    if not c < g_pk:
        return math.inf
    return (k + 1.0 + rising_phase(c, ln_d, u_pk)) * T


@njit(cache=True, error_model="numpy")
def _next_start_trace(t, P, pulse):
    """:func:`next_start` of a trace: the first point above the resistance (after the suffix
    maxima say there is one), then the crossing within its segment."""
    tau, f, f_after = pulse.tau, pulse.f, pulse.f_after
    x = t / pulse.T
    n = tau.size
    if not x < tau[-1]:
        return math.inf
    c = P / pulse.p_m
    if x < 0.0:
        x = 0.0
    if trace_fraction(x, pulse) > c:
        return t
    i = segment(x, pulse)
    if not f_after[i + 1] > c:  # nothing later exceeds it: O(1)
        return math.inf
    current = pulse.shape == CURRENT
    j = i + 1
    while j < n - 1 and not (f[j] * f[j] if current else f[j]) > c:
        j += 1
    a, b = f[j - 1], f[j]
    if current:  # |current| rises through sqrt(c) towards f[j]
        y = math.sqrt(c) if b > 0.0 else -math.sqrt(c)
    else:
        y = c
    s = (y - a) / (b - a)
    s = min(max(s, 0.0), 1.0)
    return max(t, pulse.T * (tau[j - 1] + s * (tau[j] - tau[j - 1])))


@njit(cache=True, error_model="numpy")
def next_start(t, P, pulse):
    """Earliest time ``>= t`` at which ``p_c`` exceeds a resistance ``P`` held fixed (a body at
    rest restarts then); ``inf`` if it never does (the end state of docs/model.md). A damped train
    is searched hump by hump, a trace segment by segment (its suffix maxima say "never" at once)."""
    shape = pulse.shape
    if shape == STEP:
        return t if 0.5 * pulse.p_m > P else math.inf
    if not P < pulse.p_m:  # also a resistance without bound (NaN/inf at zero porosity)
        return math.inf
    if shape != SIN2:
        return _next_start_trace(t, P, pulse)
    T, cycles = pulse.T, pulse.cycles
    if pulse.ln_decrement != 0.0:
        start = _next_start_damped(t, P, pulse)
        return math.inf if start >= cycles * T else start
    t1 = T / math.pi * math.asin(math.sqrt(max(P, 0.0) / pulse.p_m))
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


@njit(cache=True, error_model="numpy", inline="always")
def endless(pulse):
    """Does ``pulse`` go on for ever at full strength (the undamped endless ``SIN2`` train, whose
    lumped run may creep, docs/model.md)?"""
    return pulse.shape == SIN2 and pulse.ln_decrement == 0.0 and pulse.cycles == math.inf


def duration(pulse):
    """The time after which ``p_c = 0`` (s): ``cycles T`` or a trace's last point; ``inf`` for an
    endless train (damped or not) and a step."""
    if pulse.shape == SIN2:
        return pulse.cycles * pulse.T
    if pulse.shape == STEP:
        return math.inf
    return float(pulse.tau[-1]) * pulse.T


def envelope_end(pulse, fraction):
    """The time after which ``p_c`` stays below ``fraction`` of ``p_m`` (s): for a damped train the
    end of the first whole period whose envelope is below it, at most :func:`duration`; for a
    trace the first point after which no point exceeds it; :func:`duration` otherwise."""
    end = duration(pulse)
    if pulse.shape == SIN2 and pulse.ln_decrement < 0.0:
        periods = math.ceil(math.log(fraction) / pulse.ln_decrement)
        return min(end, max(1, periods) * pulse.T)
    if pulse.shape in (TABLE, CURRENT):
        above = np.nonzero(pulse.f_after > fraction)[0]
        return float(pulse.tau[min(above[-1] + 1, pulse.tau.size - 1)] if above.size else 0.0) * pulse.T
    return end


@njit(cache=True, error_model="numpy")
def shortest_rise(t, g, rise):
    """The shortest ``t[j] - t[i]`` (``i < j``) over which ``g`` rises by at least ``rise``
    (``inf`` if it never does): one pass with a queue of the indices whose ``g`` increases (the
    shortest window whose end exceeds its start by ``rise``); within one segment that rises by
    more, the part of it that rises by ``rise`` (linear between the points)."""
    n = t.size
    queue = np.empty(n, dtype=np.int64)
    head, tail = 0, 0
    best = math.inf
    for j in range(n):
        if j > 0 and g[j] - g[j - 1] >= rise:
            best = min(best, (t[j] - t[j - 1]) * rise / (g[j] - g[j - 1]))
        while head < tail and g[j] - g[queue[head]] >= rise:
            best = min(best, t[j] - t[queue[head]])
            head += 1
        while head < tail and g[queue[tail - 1]] >= g[j]:
            tail -= 1
        queue[tail] = j
        tail += 1
    return best


#: The rise :func:`rise_time` measures: this fraction of the peak pressure.
RISE_FRACTION = 0.5


def rise_time(pulse):
    """The shortest time (s) in which ``p_c`` rises by :data:`RISE_FRACTION` of ``p_m``: ``T/6``
    for ``sin2`` (from 1/4 to 3/4 of a hump's peak; a damped hump rises more slowly, by 1.38 x at
    decrement 0.5, so that ``T/6`` bounds it from below), 0 for the step
    (switched on at once), the fastest such rise between the points of a trace (a scope's noise,
    a few per cent of the peak, does not count as one: half the peak does not rise through it)."""
    if pulse.shape == SIN2:
        return pulse.T / 6.0
    if pulse.shape == STEP:
        return 0.0
    g = pulse.f * pulse.f if pulse.shape == CURRENT else pulse.f
    return pulse.T * shortest_rise(pulse.tau, g, RISE_FRACTION)


#: A valley ends the first hump of a trace once the pressure rises again by this fraction of the
#: hump's peak above the valley's lowest point (so that noise on a flank does not end it); the
#: valley starts where the pressure has fallen below half the peak.
HUMP_RISE = 0.01
#: The rise out of a valley is judged on the pressure averaged over this fraction of the first
#: hump's width at half its peak (``T/2`` for sin^2: a window of ``T/100``): a scope's noise, a few
#: per cent of the peak sample to sample on 10^5 points, averages out; a trace of a few points
#: per hump is not changed (the window lies within one of its segments).
HUMP_WINDOW = 0.02


def running_mean(t, p, width):
    """``p`` (linear between the points ``t``) averaged over ``[t_i - width/2, t_i + width/2]``
    at each point (the window cut at the trace's ends)."""
    area = np.concatenate(([0.0], np.cumsum(np.diff(t) * 0.5 * (p[:-1] + p[1:]))))
    lo = np.maximum(t - 0.5 * width, t[0])
    hi = np.minimum(t + 0.5 * width, t[-1])
    span = hi - lo
    mean = (np.interp(hi, t, area) - np.interp(lo, t, area)) / np.where(span > 0, span, 1.0)
    return np.where(span > 0, mean, p)


def first_hump_end(t, p):
    """The end of a trace's first hump (its first local minimum, docs/model.md), the first hump
    being the first to reach half the trace's peak (noise before it, a scope's pre-trigger, is no
    hump): the lowest point of the first valley after it below half the peak so far, once the
    pressure ``p`` (averaged over :data:`HUMP_WINDOW` of the hump's width: noise is no rise)
    rises again by :data:`HUMP_RISE` of that peak above its least; without such a rise (a hump
    that dies away), the valley's first local minimum below ``HUMP_RISE`` of the peak; else (a
    trace that ends in its first hump, a crowbarred tail) the trace's last time. ``t``
    increasing, ``p >= 0``."""
    t = np.asarray(t, dtype=float)
    p = np.asarray(p, dtype=float)
    peak = np.maximum.accumulate(p)
    falling = np.nonzero((p < 0.5 * peak) & (peak >= 0.5 * peak[-1]))[0]
    if not falling.size:
        return float(t[-1])
    i0 = int(falling[0])
    top = float(peak[i0])
    up = int(np.nonzero(p[:i0 + 1] >= 0.5 * top)[0][0])  # the hump above half its peak: up..i0
    q = p[i0:]
    mean = running_mean(t, p, HUMP_WINDOW * (t[i0] - t[up]))[i0:]
    rises = np.nonzero(mean > np.minimum.accumulate(mean) + HUMP_RISE * top)[0]
    if rises.size:
        return float(t[i0 + int(np.argmin(q[:rises[0]]))])
    low = np.nonzero((q[:-1] <= q[1:]) & (q[:-1] <= HUMP_RISE * top))[0]
    return float(t[i0 + int(low[0])]) if low.size else float(t[-1])
