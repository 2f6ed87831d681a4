"""Compiled integration of the lumped model: eq. (1) along the uniform path (:mod:`lumped.path`),
DOP853 steps with error control, located events, and the stop / restart / creep / zero-porosity
logic of docs/model.md.

Everything here runs under numba, or interpreted (the same source, :mod:`base.compiled`) while a
process has not imported numba and its first :data:`INTERPRETED_STEPS` step attempts last
(:func:`run_from_python`); :mod:`lumped.solver` prepares the inputs and wraps the output.
The scene enters as named bundles: the pulse (:data:`lumped.pulse.Load`), the path and its
hand-over to zero porosity (:data:`lumped.path.Path`), the integration's control
(:data:`Control`) and the resumable state (:data:`State`); a run returns its :data:`End`.
"""
import math
import warnings
from collections import namedtuple

import numpy as np
from scipy.integrate import DOP853

from base.compiled import INTERPRETER_ERRORS, interpreted, njit, numba_loaded

from .path import Path, path_accel, path_accel_at, path_resistance, quasi_static_radius
from .pulse import TABLE, Load, endless, impulse, next_start, p_c
from .zero_porosity import finish

# how a motion phase ends (BUDGET: its share of steps is used up, to be resumed)
STOPPED, SWITCHED, CAPPED, NO_MOTION, FAILED, BUDGET = range(6)
# how a run ends (the names are lumped.solver.ENDED_BY; END_FAILED is raised as an error; END_MORE:
# the call's step budget is used up, call again with the returned state to go on)
END_REST, END_CREEP, END_ZERO, END_CAP, END_FAILED, END_MORE = range(6)
#: How a run is integrated: its cap in time ``t_cap`` (s), the first step of each motion phase
#: ``h0`` and the least step ``h_min`` (s), the relative tolerance ``rtol`` and the speed scale of
#: the absolute one ``v_scale`` (m/s), the creep rule's ``creep_fraction``, and whether to
#: ``record`` the trajectory.
Control = namedtuple("Control", "t_cap h0 h_min rtol v_scale creep_fraction record")
#: The resumable state of a run: time, radius, speed, step, stops so far, ``R`` at the last stop,
#: ``phase`` (0 at rest, 1 moving). :func:`start` is the state at ``t = 0``.
State = namedtuple("State", "t R v h stops R_prev phase")
#: How a run ended: ``code`` (``END_*``; ``END_MORE``: call again with the returned state),
#: ``t_end`` (s), ``R_end`` (m), ``impact_speed`` (m/s, at zero porosity), ``stops`` and the step
#: ``attempts`` made (this call's, in :func:`run`).
End = namedtuple("End", "code t_end R_end impact_speed stops attempts")


def start(R0, h0):
    """The :data:`State` at rest at ``R0``, ``t = 0``, first step ``h0``."""
    return State(0.0, float(R0), 0.0, float(h0), 0, float(R0), 0)

# Dormand-Prince 8(5,3) tableau, as scipy has it
_A = np.ascontiguousarray(DOP853.A)
_B = np.ascontiguousarray(DOP853.B)
_C = np.ascontiguousarray(DOP853.C)
_E3 = np.ascontiguousarray(DOP853.E3)
_E5 = np.ascontiguousarray(DOP853.E5)
_A_EXTRA = np.ascontiguousarray(DOP853.A_EXTRA)
_C_EXTRA = np.ascontiguousarray(DOP853.C_EXTRA)
_D = np.ascontiguousarray(DOP853.D)


def _trace_weights(degree=7):
    """The stage pressures of a trace from its impulse (see :func:`trace_stages`): ``(x, W)``, the
    Chebyshev-Lobatto nodes ``x_j`` on ``[0, 1]`` and ``W[s, j]``, the derivative at the time of
    stage ``s`` (the 13 stages and the 3 of the dense output) of the polynomial interpolating at
    ``x_j`` (Lagrange basis ``j``): ``p_s = sum_j W[s, j] (I(t + x_j h) - I(t)) / h``."""
    x = 0.5 * (1.0 - np.cos(np.pi * np.arange(degree + 1) / degree))
    c = np.concatenate((DOP853.C, [1.0], DOP853.C_EXTRA))
    W = np.zeros((c.size, x.size))
    for j in range(x.size):
        others = np.delete(x, j)
        denom = np.prod(x[j] - others)
        D = c[:, None] - others[None, :]  # d/dc prod_(k != j) (c - x_k), at every stage at once
        W[:, j] = sum(np.prod(np.delete(D, m, axis=1), axis=1) for m in range(others.size)) / denom
    return np.ascontiguousarray(x), np.ascontiguousarray(W)


_X_TRACE, _W_TRACE = _trace_weights()


@njit(cache=True, error_model="numpy")
def trace_stages(t, h, pulse, K, q):
    """``K[:, 2]``, the pressure of a trace at the 16 stage times of a step ``h`` from ``t``, from
    its exact impulse over the step (:func:`lumped.pulse.impulse`): the derivative of the degree-7
    polynomial interpolating the impulse at 8 Chebyshev-Lobatto points of the step. A trace is
    linear between its points: a kink at every one, which a high-order step would resolve only by
    stepping onto each (its error estimate sees them all); through its impulse the step takes the
    pulse's integral over the step exactly and sees the pulse's shape, not its sampling (for a
    smooth pressure, the stage pressures to ``O(h^7)``: the step's local error in the pulse
    ``O(h^8)``; a higher degree amplifies the kinks' trace in the impulse: benchmarks/bench_pulse.py
    measured degrees 6-10, 7 the cheapest at the same accuracy). ``a0`` is then taken at the step's
    own stage pressure (the last step's, another polynomial's, would make the step inconsistent:
    errors of ~1e-9 whatever ``rtol``). ``q``: work space, ``q[:8]`` the impulses over the step,
    ``q[8:10]`` the impulse at the last step's end ``(t, I)`` (the next step's start, once
    accepted)."""
    n = _X_TRACE.size
    I0 = q[n + 1] if q[n] == t else impulse(t, pulse)
    for j in range(1, n):
        q[j] = impulse(t + _X_TRACE[j] * h, pulse) - I0
    q[n], q[n + 1] = t + h, q[n - 1] + I0
    for s in range(16):
        acc = 0.0
        for j in range(1, n):
            acc += _W_TRACE[s, j] * q[j]
        K[s, 2] = acc / h


@njit(cache=True, error_model="numpy", inline="always")
def dop853_step(t, R, v, h, pulse, par, a0, K, q):
    """One DOP853 step of ``(R, v)`` from ``t`` with the acceleration ``a0`` at the start.
    Returns ``(R_new, v_new, K)``; ``K[:, 0:2]`` are the stages' rates of ``(R, v)``, ``K[:, 2]``
    the pulse at the stage times, which does not depend on the state: it is evaluated first, all
    at once (the sines then overlap instead of queueing). A trace's stage pressures are
    :func:`trace_stages` (the three of the dense output too; ``q`` its work space), and ``a0`` is
    then taken at its own."""
    if pulse.shape >= TABLE:
        trace_stages(t, h, pulse, K, q)
        a0 = path_accel_at(K[0, 2], R, v, par)
    else:
        for s in range(1, 12):
            K[s, 2] = p_c(t + _C[s] * h, pulse)
        K[12, 2] = p_c(t + h, pulse)
    K[0, 0] = v
    K[0, 1] = a0
    for s in range(1, 12):
        dR = 0.0
        dv = 0.0
        for j in range(s):
            dR += _A[s, j] * K[j, 0]
            dv += _A[s, j] * K[j, 1]
        Rs = R + h * dR
        vs = v + h * dv
        K[s, 0] = vs
        K[s, 1] = path_accel_at(K[s, 2], Rs, vs, par)
    dR = 0.0
    dv = 0.0
    for j in range(12):
        dR += _B[j] * K[j, 0]
        dv += _B[j] * K[j, 1]
    R1 = R + h * dR
    v1 = v + h * dv
    K[12, 0] = v1
    K[12, 1] = path_accel_at(K[12, 2], R1, v1, par)
    return R1, v1, K


@njit(cache=True, error_model="numpy")
def error_norm(R, v, R1, v1, h, K, rtol, v_scale):
    """DOP853's error estimate (scipy's formula) scaled by ``atol + rtol |y|``."""
    sR = rtol * max(abs(R), abs(R1))
    sv = rtol * (v_scale + max(abs(v), abs(v1)))
    e5R = e5v = e3R = e3v = 0.0
    for j in range(13):
        e5R += _E5[j] * K[j, 0]
        e5v += _E5[j] * K[j, 1]
        e3R += _E3[j] * K[j, 0]
        e3v += _E3[j] * K[j, 1]
    e5 = (e5R / sR) ** 2 + (e5v / sv) ** 2
    e3 = (e3R / sR) ** 2 + (e3v / sv) ** 2
    if e5 == 0.0 and e3 == 0.0:
        return 0.0
    return abs(h) * e5 / math.sqrt((e5 + 0.01 * e3) * 2.0)


@njit(cache=True, error_model="numpy")
def dense_value(F, y0, comp, x):
    """DOP853's dense output of component ``comp`` at ``x = (t - t_old)/h`` (scipy's form)."""
    y = 0.0
    for i in range(7):
        y += F[6 - i, comp]
        y *= x if i % 2 == 0 else 1.0 - x
    return y0 + y


@njit(cache=True, error_model="numpy")
def locate(t, R, v, R1, v1, h, which, target, pulse, par, K):
    """Where, within the accepted step from ``(t, R, v)`` to ``(t + h, R1, v1)`` (stages in ``K``),
    ``v`` (``which = 0``) or ``R`` (``which = 1``) reaches ``target``: on DOP853's 7th-order dense
    output (three more stages, as scipy's event location does), by Illinois regula falsi.
    Returns ``(hh, R, v)`` there."""
    for e in range(3):
        row = 13 + e
        dR = 0.0
        dv = 0.0
        for j in range(row):
            dR += _A_EXTRA[e, j] * K[j, 0]
            dv += _A_EXTRA[e, j] * K[j, 1]
        K[row, 0] = v + h * dv
        if pulse.shape < TABLE:  # a trace's are set by its step (trace_stages)
            K[row, 2] = p_c(t + _C_EXTRA[e] * h, pulse)
        K[row, 1] = path_accel_at(K[row, 2], R + h * dR, v + h * dv, par)
    F = np.empty((7, 2))
    for comp in range(2):
        dy = (R1 - R) if comp == 0 else (v1 - v)
        F[0, comp] = dy
        F[1, comp] = h * K[0, comp] - dy
        F[2, comp] = 2.0 * dy - h * (K[12, comp] + K[0, comp])
        for k in range(4):
            acc = 0.0
            for j in range(16):
                acc += _D[k, j] * K[j, comp]
            F[3 + k, comp] = h * acc
    y0 = v if which == 0 else R
    comp = 1 if which == 0 else 0  # F's columns: 0 for R, 1 for v
    lo, hi = 0.0, 1.0
    flo = y0 - target
    fhi = (v1 if which == 0 else R1) - target
    x = 1.0
    side = 0
    for _ in range(200):
        if fhi == flo:
            break
        x = hi - fhi * (hi - lo) / (fhi - flo)
        if not (lo < x < hi):
            x = 0.5 * (lo + hi)
        fx = dense_value(F, y0, comp, x) - target
        if fx == 0.0:
            break
        if (fx > 0.0) == (fhi > 0.0):
            hi, fhi = x, fx
            if side == 1:
                flo *= 0.5
            side = 1
        else:
            lo, flo = x, fx
            if side == -1:
                fhi *= 0.5
            side = -1
        if hi - lo <= 1e-15:
            break
    return x * h, dense_value(F, R, 0, x), dense_value(F, v, 1, x)


@njit(cache=True, error_model="numpy")
def push(buf, n, t, R, v):
    """Append a trajectory point to a growing ``(cap, 3)`` buffer."""
    if n >= buf.shape[0]:
        new = np.empty((2 * buf.shape[0], 3))
        new[:n] = buf[:n]
        buf = new
    buf[n, 0] = t
    buf[n, 1] = R
    buf[n, 2] = v
    return buf, n + 1


@njit(cache=True, error_model="numpy")
def motion_phase(t, R, v, h, pulse, par, ctl, buf, n, budget):
    """Integrate inward motion from ``(t, R, v)`` with first step ``h`` until the body stops (``v``
    back to 0), reaches ``par.R_sw`` (near zero porosity), the time cap, or ``budget`` step attempts
    (``BUDGET``: resume from the returned state; a phase resumed with ``v < 0`` is moving). A step
    that would have to be shorter than ``ctl.h_min`` (or ``1e-15 t``) ends the phase as ``FAILED``
    once moving (no answer can be integrated) and as ``NO_MOTION`` before. A body started from
    rest counts as moving only once a step has given it an inward speed, so the start itself is
    never taken for a stop.
    Steps are kept from jumping past ``R_min`` (where (1) has no value); right after a rejected
    step the next one shrinks by the ratio that the rejection needed (the error grows step by step
    on the approach to zero porosity, where a plain controller alternates rejections and
    acceptances). Returns ``(code, t, R, v, h, buf, n, attempts)``."""
    K = np.empty((16, 3))
    q = np.full(_X_TRACE.size + 2, np.nan)  # trace_stages' work space
    R_sw, R_min = par.R_sw, par.R_min
    t_cap, rtol, v_scale, record = ctl.t_cap, ctl.rtol, ctl.v_scale, ctl.record
    moving = v < 0.0
    a0 = path_accel(t, R, v, pulse, par)
    if not math.isfinite(a0):
        return FAILED, t, R, v, h, buf, n, 0
    h_rejected = 0.0  # size of the step rejected just before, 0 if none
    attempts = 0
    while True:
        if t >= t_cap:
            return CAPPED, t, R, v, h, buf, n, attempts
        if attempts >= budget:
            return BUDGET, t, R, v, h, buf, n, attempts
        attempts += 1
        h_floor = max(ctl.h_min, 1e-15 * abs(t))
        h = min(h, t_cap - t)
        if v < 0.0:
            h = min(h, 0.9 * (R - R_min) / -v)
        R1, v1, K = dop853_step(t, R, v, h, pulse, par, a0, K, q)
        err = error_norm(R, v, R1, v1, h, K, rtol, v_scale)
        if not (err <= 1.0) or not (R1 > 0.0):  # NaN (stages beyond zero porosity) or too large
            h_rejected = h
            h *= 0.2 if not (err == err and R1 > 0.0) else max(0.2, 0.9 * err ** (-1.0 / 8.0))
            if h < h_floor:
                return NO_MOTION if not moving else FAILED, t, R, v, h, buf, n, attempts
            continue
        if moving and v1 >= 0.0:
            hh, R1, v1 = locate(t, R, v, R1, v1, h, 0, 0.0, pulse, par, K)
            t += hh
            if record:
                buf, n = push(buf, n, t, R1, 0.0)
            return STOPPED, t, R1, 0.0, h, buf, n, attempts
        if R1 <= R_sw:
            hh, R1, v1 = locate(t, R, v, R1, v1, h, 1, R_sw, pulse, par, K)
            t += hh
            if record:
                buf, n = push(buf, n, t, R1, v1)
            return SWITCHED, t, R1, v1, h, buf, n, attempts
        if v1 >= 0.0:  # a start from rest that did not start: the first step was too long to see
            h *= 0.1  # the excess (e.g. tau0's infinite slope at Gamma0 = 0 lifts p_el at once)
            if h < h_floor:
                return NO_MOTION, t, R, v, h, buf, n, attempts
            continue
        moving = True
        t += h
        R, v = R1, v1
        a0 = K[12, 1]
        if record:
            buf, n = push(buf, n, t, R, v)
        factor = 10.0 if err == 0.0 else min(10.0, 0.9 * err ** (-1.0 / 8.0))
        if h_rejected > 0.0:
            factor = min(factor, h / h_rejected)
            h_rejected = 0.0
        h *= max(0.2, factor)


@njit(cache=True, error_model="numpy")
def _out(code, t, R, impact, stops, used, v, h, R_prev, phase, buf, n):
    return End(code, t, R, impact, stops, used), State(t, R, v, h, stops, R_prev, phase), buf, n


@njit(cache=True, error_model="numpy")
def run(pulse, par, ctl, st, buf, n, budget):
    """The lumped run from rest at ``R0`` under ``pulse`` (:data:`lumped.pulse.Load`) along the
    path ``par`` (:data:`lumped.path.Path`), resumable: ``st`` (:data:`State`) is the state to go
    on from, ``buf[:n]`` the trajectory so far. At most ``budget`` step attempts are made per call
    (so that the caller gets control back now and then: Ctrl-C, a step limit). Returns ``(end,
    state, buf, n)``: the :data:`End`, the :data:`State` reached and the trajectory;
    ``end.code == END_MORE``: call again with ``state``, ``buf``, ``n``. A body at rest restarts
    at :func:`lumped.pulse.next_start`; it creeps (``END_CREEP``) under the undamped endless train
    only."""
    t, R, v, h = st.t, st.R, st.v, st.h
    stops, R_prev, phase = st.stops, st.R_prev, st.phase
    if ctl.record and n == 0:
        buf, n = push(buf, n, t, R, v)
    creeps = endless(pulse)
    t_cap, record = ctl.t_cap, ctl.record
    used = 0
    while True:
        if phase == 0:
            t_r = next_start(t, path_resistance(R, par), pulse)
            if t_r == math.inf:
                return _out(END_REST, t, R, 0.0, stops, used, 0.0, h, R_prev, 0, buf, n)
            if t_r >= t_cap:
                return _out(END_CAP, t_cap, R, 0.0, stops, used, 0.0, h, R_prev, 0, buf, n)
            if record and t_r > t:
                buf, n = push(buf, n, t_r, R, 0.0)
            t, v, phase = t_r, 0.0, 1
        code, t, R, v, h, buf, n, k = motion_phase(t, R, v, h, pulse, par, ctl, buf, n, budget - used)
        used += k
        if code == BUDGET:
            return _out(END_MORE, t, R, 0.0, stops, used, v, h, R_prev, 1, buf, n)
        phase = 0
        if code == NO_MOTION:
            return _out(END_REST, t, R, 0.0, stops, used, 0.0, h, R_prev, 0, buf, n)
        if code == FAILED:
            return _out(END_FAILED, t, R, v, stops, used, v, h, R_prev, 0, buf, n)
        if code == CAPPED:  # still moving at the cap: no impact (the speed is not one)
            return _out(END_CAP, t, R, 0.0, stops, used, v, h, R_prev, 0, buf, n)
        if code == SWITCHED:
            f = path_accel(t, R, v, pulse, par) - par.gamma / par.alpha / math.sqrt(R - par.R_min)
            reached, R, impact, dt = finish(R, v, par.R_min, par.alpha, par.gamma, f)
            t += dt
            if record:
                buf, n = push(buf, n, t, R, -impact)
            if reached:
                return _out(END_ZERO, t, R, impact, stops, used, 0.0, h, R_prev, 0, buf, n)
        stops += 1
        if creeps and path_resistance(R, par) < pulse.p_m:
            R_qs = quasi_static_radius(R, pulse.p_m, par)
            if R_prev - R <= ctl.creep_fraction * (R - R_qs):
                if record:
                    buf, n = push(buf, n, t, R_qs, 0.0)
                return _out(END_CREEP, t, R_qs, 0.0, stops, used, 0.0, h, R_prev, 0, buf, n)
        R_prev = R
        h = ctl.h0


@njit(cache=True, error_model="numpy")
def run_plain(pulse, par, ctl, st, buf, n, budget):
    """:func:`run` on plain tuples (what :func:`run_from_python` calls, compiled or interpreted)."""
    end, st, buf, n = run(Load(*pulse), Path(*par), Control(*ctl), State(*st), buf, n, budget)
    return (end.code, end.t_end, end.R_end, end.impact_speed, end.stops, end.attempts), (
        st.t, st.R, st.v, st.h, st.stops, st.R_prev, st.phase), buf, n


#: Step attempts a process runs interpreted before it loads the compiled kernel: at about 0.6 ms
#: an attempt interpreted (against 2-5 us compiled) about 0.2 s, under half of what the loading
#: costs (numba's import, its compiler's start and the cached kernel, 0.4-0.5 s), so that a
#: process that needs the compiled kernel in the end pays at most that much more, and a single
#: run (20-200 attempts; the default scene 20, 12 ms interpreted) never loads it.
#: benchmarks/bench_startup.py measures the start-up it buys.
INTERPRETED_STEPS = 300


class Interpreted:
    """The process's interpreted step attempts still to spend (:data:`INTERPRETED_STEPS`; 0 once
    the compiled kernel is asked for or an interpreted run met what only compiled code handles;
    unused once numba is imported: a process that has the FE, or anything compiled, runs the
    compiled kernel from its first lumped run, so a warm-up run loads it as before).
    State of the process as numba's loaded kernels are: it decides how fast, not what, a run
    computes (the two agree to rounding, tests/lumped/test_startup.py)."""

    left = INTERPRETED_STEPS


def load_compiled():
    """Run the compiled kernel from now on in this process (loaded, or compiled, at the next run):
    what a study that times runs calls first, so that its run times are the compiled model's."""
    Interpreted.left = 0


def run_from_python(pulse, par, ctl, st, buf, n, budget):
    """:func:`run` called from Python, the same arguments and results. numba types a namedtuple
    argument field by field in Python (about 1.5 us each, as long as a short run's integration),
    a plain tuple in C: the bundles cross as plain tuples and are named again on either side (the
    state only when the run is to go on: :data:`END_MORE`).

    Until the process has imported numba, its first :data:`INTERPRETED_STEPS` attempts run
    interpreted (no numba at all: a short run's start-up is numpy's and scipy's); a run longer
    than that goes on compiled from where it got (:data:`END_MORE`). Where Python raises what
    numba's ``error_model="numpy"`` turns into ``inf`` or ``nan`` (a stage beyond zero porosity,
    :data:`base.compiled.INTERPRETER_ERRORS`), the call is run again compiled from its start."""
    args = (tuple(pulse), tuple(par), tuple(ctl), tuple(st))
    out = None
    if Interpreted.left > 0 and not run_plain.compiled and not numba_loaded():
        try:
            with interpreted(), warnings.catch_warnings(), np.errstate(divide="raise", over="raise",
                                                                      invalid="raise"):
                warnings.simplefilter("error", RuntimeWarning)
                out = run_plain(*args, buf, n, min(budget, Interpreted.left))
            Interpreted.left -= out[0][5]
        except INTERPRETER_ERRORS:
            Interpreted.left, out = 0, None
    if out is None:
        out = run_plain(*args, buf, n, budget)
    end, st, buf, n = out
    end = End._make(end)
    return end, State._make(st) if end.code == END_MORE else st, buf, n
