"""Compiled integration of the lumped model: eq. (1) along the uniform path (:mod:`lumped.path`),
DOP853 steps with error control, located events, and the stop / restart / creep / zero-porosity
logic of docs/model.md.

Everything here runs under numba; :mod:`lumped.solver` prepares the inputs and wraps the output.
The scene enters as the parameter vector of :mod:`lumped.path`.
"""
import math

import numpy as np
from numba import njit
from scipy.integrate import DOP853

from .path import CYCLES, P_M, SHAPE, T, path_accel, path_accel_at, path_resistance, quasi_static_radius
from .pulse import SIN2, next_start, p_c
from .zero_porosity import finish

# how a motion phase ends (BUDGET: its share of steps is used up, to be resumed)
STOPPED, SWITCHED, CAPPED, NO_MOTION, FAILED, BUDGET = range(6)
# how a run ends (the names are lumped.solver.ENDED_BY; END_FAILED is raised as an error; END_MORE:
# the call's step budget is used up, call again with the returned state to go on)
END_REST, END_CREEP, END_ZERO, END_CAP, END_FAILED, END_MORE = range(6)
# the resumable state of a run (a float vector): time, radius, speed, step, stops, R at the last
# stop, phase (0 at rest, 1 moving)
ST_T, ST_R, ST_V, ST_H, ST_STOPS, ST_R_PREV, ST_PHASE, N_ST = range(8)

# Dormand-Prince 8(5,3) tableau, as scipy has it
_A = np.ascontiguousarray(DOP853.A)
_B = np.ascontiguousarray(DOP853.B)
_C = np.ascontiguousarray(DOP853.C)
_E3 = np.ascontiguousarray(DOP853.E3)
_E5 = np.ascontiguousarray(DOP853.E5)
_A_EXTRA = np.ascontiguousarray(DOP853.A_EXTRA)
_C_EXTRA = np.ascontiguousarray(DOP853.C_EXTRA)
_D = np.ascontiguousarray(DOP853.D)


@njit(cache=True, error_model="numpy")
def dop853_step(t, R, v, h, par, xs, C, a0, K):
    """One DOP853 step of ``(R, v)`` from ``t`` with the acceleration ``a0`` at the start.
    Returns ``(R_new, v_new, K)``; ``K[:, 0:2]`` are the stages' rates of ``(R, v)``, ``K[:, 2]``
    the pulse at the stage times, which does not depend on the state: it is evaluated first, all
    at once (the sines then overlap instead of queueing)."""
    shape, p_m, T_, cycles = int(par[SHAPE]), par[P_M], par[T], par[CYCLES]
    for s in range(1, 12):
        K[s, 2] = p_c(t + _C[s] * h, p_m, T_, shape, cycles)
    K[12, 2] = p_c(t + h, p_m, T_, shape, cycles)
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
        K[s, 1] = path_accel_at(K[s, 2], Rs, vs, par, xs, C)
    dR = 0.0
    dv = 0.0
    for j in range(12):
        dR += _B[j] * K[j, 0]
        dv += _B[j] * K[j, 1]
    R1 = R + h * dR
    v1 = v + h * dv
    K[12, 0] = v1
    K[12, 1] = path_accel_at(K[12, 2], R1, v1, par, xs, C)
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
def locate(t, R, v, R1, v1, h, which, target, par, xs, C, K):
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
        K[row, 1] = path_accel(t + _C_EXTRA[e] * h, R + h * dR, v + h * dv, par, xs, C)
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
def motion_phase(t, R, v, par, xs, C, R_sw, R_min, t_cap, h, rtol, v_scale, buf, n, record, h_min, budget):
    """Integrate inward motion from ``(t, R, v)`` until the body stops (``v`` back to 0), reaches
    ``R_sw`` (near zero porosity), the time cap, or ``budget`` step attempts (``BUDGET``: resume
    from the returned state; a phase resumed with ``v < 0`` is moving). A step that would have to
    be shorter than ``h_min`` (or ``1e-15 t``) ends the phase as ``FAILED`` once moving (no
    answer can be integrated) and as ``NO_MOTION`` before. A body started from rest counts as moving only
    once a step has given it an inward speed, so the start itself is never taken for a stop.
    Steps are kept from jumping past ``R_min`` (where (1) has no value); right after a rejected
    step the next one shrinks by the ratio that the rejection needed (the error grows step by step
    on the approach to zero porosity, where a plain controller alternates rejections and
    acceptances). Returns ``(code, t, R, v, h, buf, n, attempts)``."""
    K = np.empty((16, 3))
    moving = v < 0.0
    a0 = path_accel(t, R, v, par, xs, C)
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
        h_floor = max(h_min, 1e-15 * abs(t))
        h = min(h, t_cap - t)
        if v < 0.0:
            h = min(h, 0.9 * (R - R_min) / -v)
        R1, v1, K = dop853_step(t, R, v, h, par, xs, C, a0, K)
        err = error_norm(R, v, R1, v1, h, K, rtol, v_scale)
        if not (err <= 1.0) or not (R1 > 0.0):  # NaN (stages beyond zero porosity) or too large
            h_rejected = h
            h *= 0.2 if not (err == err and R1 > 0.0) else max(0.2, 0.9 * err ** (-1.0 / 8.0))
            if h < h_floor:
                return NO_MOTION if not moving else FAILED, t, R, v, h, buf, n, attempts
            continue
        if moving and v1 >= 0.0:
            hh, R1, v1 = locate(t, R, v, R1, v1, h, 0, 0.0, par, xs, C, K)
            t += hh
            if record:
                buf, n = push(buf, n, t, R1, 0.0)
            return STOPPED, t, R1, 0.0, h, buf, n, attempts
        if R1 <= R_sw:
            hh, R1, v1 = locate(t, R, v, R1, v1, h, 1, R_sw, par, xs, C, K)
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
def run(par, xs, C, R_sw, R_min, alpha, gamma, t_cap, h0, h_min, rtol, v_scale, creep_fraction, record,
        st, buf, n, budget):
    """The lumped run from rest at ``R0``, resumable: ``st`` (layout ``ST_*``, updated in place)
    holds the state to go on from, ``buf[:n]`` the trajectory so far. At most ``budget`` step
    attempts are made per call (so that the caller gets control back now and then: Ctrl-C, a
    step limit). Returns ``(ended_by, t_end, R_end, impact_speed, stops, buf, n, attempts)``;
    ``ended_by == END_MORE``: call again with ``st``, ``buf``, ``n``."""
    t, R, v, h = st[ST_T], st[ST_R], st[ST_V], st[ST_H]
    stops, R_prev, phase = int(st[ST_STOPS]), st[ST_R_PREV], int(st[ST_PHASE])
    if record and n == 0:
        buf, n = push(buf, n, t, R, v)
    endless = par[CYCLES] == math.inf and int(par[SHAPE]) == SIN2
    used = 0
    while True:
        if phase == 0:
            t_r = next_start(t, path_resistance(R, par, xs, C), par[P_M], par[T], int(par[SHAPE]),
                             par[CYCLES])
            if t_r == math.inf:
                return END_REST, t, R, 0.0, stops, buf, n, used
            if t_r >= t_cap:
                return END_CAP, t_cap, R, 0.0, stops, buf, n, used
            if record and t_r > t:
                buf, n = push(buf, n, t_r, R, 0.0)
            t, v, phase = t_r, 0.0, 1
        code, t, R, v, h, buf, n, k = motion_phase(t, R, v, par, xs, C, R_sw, R_min, t_cap, h, rtol, v_scale,
                                                   buf, n, record, h_min, budget - used)
        used += k
        if code == BUDGET:
            st[ST_T], st[ST_R], st[ST_V], st[ST_H] = t, R, v, h
            st[ST_STOPS], st[ST_R_PREV], st[ST_PHASE] = stops, R_prev, 1
            return END_MORE, t, R, 0.0, stops, buf, n, used
        phase = 0
        if code == NO_MOTION:
            return END_REST, t, R, 0.0, stops, buf, n, used
        if code == FAILED:
            return END_FAILED, t, R, v, stops, buf, n, used
        if code == CAPPED:  # still moving at the cap: no impact (the speed is not one)
            return END_CAP, t, R, 0.0, stops, buf, n, used
        if code == SWITCHED:
            f = path_accel(t, R, v, par, xs, C) - gamma / alpha / math.sqrt(R - R_min)
            reached, R, impact, dt = finish(R, v, R_min, alpha, gamma, f)
            t += dt
            if record:
                buf, n = push(buf, n, t, R, -impact)
            if reached:
                return END_ZERO, t, R, impact, stops, buf, n, used
        stops += 1
        if endless and path_resistance(R, par, xs, C) < par[P_M]:
            R_qs = quasi_static_radius(R, par, xs, C)
            if R_prev - R <= creep_fraction * (R - R_qs):
                if record:
                    buf, n = push(buf, n, t, R_qs, 0.0)
                return END_CREEP, t, R_qs, 0.0, stops, buf, n, used
        R_prev = R
        h = h0
