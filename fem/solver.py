"""Running a model: the integrators' drivers (fem.md, "Time integration"); the end rule is
:mod:`fem.end_rule`, the result :mod:`fem.result`.
"""
import math
import time

import numpy as np
from scipy.linalg import solve_banded

from lumped.compaction_time import t_compacted
from lumped.pulse import SIN2

from .auto import choose_integrator
from .end_rule import EndRule, default_time_cap
from .kernels import (INVERTED, KE, NAN, T_LAST_YIELD, TENSION, W_EL, W_EXT, W_PL, W_VISC, YIELD_TOL,
                      ZERO_POROSITY, explicit_steps, net_force, tangent_force, update_elements)
from .mesh import POWDER
from .result import (HISTORY_KEYS, JSON_KEYS, FemResult, loaded_density, reached_zero_porosity,  # noqa: F401
                     unloaded_density, unloaded_element_density, zero_porosity_sum)

#: Fewest steps per pulse period (or step-pulse window) any integrator takes: a longer step cannot
#: resolve the pulse.
MIN_STEPS_PER_PERIOD = 20


class FemRunError(RuntimeError):
    """A run that went wrong (NaN, inverted element, Newton without convergence). The message
    names the time and the element; ``result`` holds the state reached (if any)."""

    def __init__(self, message, t=None, element=None, result=None):
        super().__init__(message)
        self.t, self.element, self.result = t, element, result


class State:
    """Mutable state of a run (nodal and per element arrays)."""

    def __init__(self, model):
        n = model.n_elements
        self.x = model.r0.copy()
        self.v = np.zeros(n + 1)
        self.a = np.zeros(n + 1)
        self.f = np.zeros(n + 1)
        self.sig = np.zeros((n, 3))
        self.th = model.theta0.astype(float).copy()
        self.Gm = np.zeros(n)
        self.ep = np.zeros(n)
        self.q = np.zeros(n)
        self.dvol = np.zeros(n)
        self.yflag = np.zeros(n, dtype=np.int64)
        self.thmin = self.th.copy()  # lowest porosity so far, per element
        self.dil = np.zeros(n)  # largest rise of the porosity above thmin (yielding in tension)
        self.en = np.zeros(7)
        self.t = 0.0
        self.dt_prev = 0.0
        self.steps = 0

    def volumes(self):
        x = self.x
        return np.pi * (x[1:] ** 2 - x[:-1] ** 2)


def _element_name(model, state, e):
    e = int(max(0, min(e, model.n_elements - 1)))
    reg = "powder" if model.region[e] == POWDER else "shell"
    return (f"element {e} ({reg}, r0 = {model.r0[e] * 1e3:.4g}..{model.r0[e + 1] * 1e3:.4g} mm, "
            f"now at r = {state.x[e] * 1e3:.4g} mm)")


def max_step(model):
    """The longest step any integrator takes: 1/:data:`MIN_STEPS_PER_PERIOD` of the rest window."""
    from .end_rule import window

    return window(model) / MIN_STEPS_PER_PERIOD


def implicit_dt(model, settings):
    """The implicit step: ``fem.dt``, else ``T/400`` (sin^2) or 1/100 of the rest window (step)."""
    from .end_rule import window

    if settings.dt is not None:
        return settings.dt
    return model.T / 400.0 if model.shape == SIN2 else window(model) / 100.0


class History:
    """Time series sampled during a run (:data:`fem.result.HISTORY_KEYS`)."""

    def __init__(self):
        self.data = {k: [] for k in HISTORY_KEYS}

    def record(self, model, state):
        from lumped.pulse import p_c

        d = self.data
        ip = int(np.count_nonzero(model.powder))
        d["t"].append(state.t)
        d["R"].append(state.x[ip])
        d["R_c"].append(state.x[-1])
        d["p_c"].append(p_c(state.t, model.p_m, model.T, model.shape, model.cycles))
        d["kinetic"].append(state.en[KE])
        d["work"].append(state.en[W_EXT])
        d["sigma_r_inner"].append(state.sig[0, 0])
        d["rho_unloaded"].append(unloaded_density(model, state.th))
        d["rho_loaded"].append(loaded_density(model, state.x))
        d["tension"].append(max(state.en[TENSION], 0.0))
        state.en[TENSION] = 0.0

    def arrays(self):
        return {k: np.array(v) for k, v in self.data.items()}


def _result(model, state, ended_by, runtime, integrator, history, times):
    pw = model.powder
    V = state.volumes()
    rho = model.mass_e / V
    m = model.mass_e[pw] if pw.any() else np.ones(1)
    th = state.th[pw] if pw.any() else np.full(1, np.nan)
    tmean = float(np.sum(m * th) / m.sum())
    rho_end = unloaded_density(model, state.th)
    hist = history.arrays()
    t_c = t_compacted(hist["t"], hist["rho_unloaded"])
    after = hist["t"] > t_c
    max_tension = float(hist["tension"][after].max()) if after.any() else 0.0
    en = state.en
    W = en[W_EXT]
    resid = W - en[KE] - en[W_EL] - en[W_PL] - en[W_VISC]
    return FemResult(
        rho_end=rho_end, rho_loaded=loaded_density(model, state.x), theta_min=float(th.min()),
        theta_max=float(th.max()), theta_std=float(np.sqrt(np.sum(m * (th - tmean) ** 2) / m.sum())),
        theta_end=1.0 - rho_end / model.rho_max, reached_zero=bool(reached_zero_porosity(model, rho_end)),
        t_end=state.t, t_compacted=t_c, ended_by=ended_by, energy_residual=float(resid / W) if W > 0 else 0.0,
        max_tension=max_tension, dilation=float(state.dil.max()), gap_rod=0.0, gap_shell=0.0,
        steps=int(state.steps), runtime_s=float(runtime), integrator=integrator,
        r0=model.r0.copy(), x=state.x.copy(), v=state.v.copy(), theta=state.th.copy(), rho=rho,
        rho_unloaded=unloaded_element_density(model, state.th), sigma=state.sig.copy(),
        Gamma0=np.where(pw, state.Gm, 0.0), eps_p=state.ep.copy(), region=model.region.copy(),
        mass_e=model.mass_e.copy(), mass_node=model.mass_node.copy(),
        energy={"work": W, "kinetic": en[KE], "elastic": en[W_EL], "plastic": en[W_PL], "viscous": en[W_VISC],
                "contact": 0.0, "residual": resid},
        history=hist, times=list(times))


def _write(writer, model, state):
    if writer is None:
        return
    rho = model.mass_e / state.volumes()
    writer.write(state.t, state.x - model.r0, state.v, state.th, rho, unloaded_element_density(model, state.th),
                 state.sig, np.where(model.powder, state.Gm, 0.0), state.yflag)
    state.yflag[:] = 0


def solve(model, settings, writer=None, progress=False, integrator=None, t_max=None):
    """Run ``model`` with the ``[fem]`` settings to the end rule (:mod:`fem.end_rule`); returns a
    :class:`fem.result.FemResult`.

    ``t_max``: the time cap (default ``fem.t_max``, else :func:`fem.end_rule.default_time_cap`;
    :func:`fem.run` passes :func:`fem.end_rule.time_cap` of the scene). ``writer``: a
    :class:`fem.output.FrameWriter` or None. Raises :class:`FemRunError` when the run goes wrong
    (the writer keeps the frames written so far)."""
    integrator = choose_integrator(model, integrator or settings.integrator)
    if t_max is None:
        t_max = settings.t_max if settings.t_max is not None else default_time_cap(model)
    state = State(model)
    history = History()
    end = EndRule(model, settings.rest_tol)
    end.start(state.th, 0)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=round(t_max * 1e6, 3), unit="us", desc=f"fem {integrator}", leave=False,
                   bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} us [{elapsed}<{remaining}]")
    t0 = time.perf_counter()
    _write(writer, model, state)
    history.record(model, state)
    step = _explicit if integrator == "explicit" else _implicit
    try:
        ended_by = step(model, settings, state, writer, history, t_max, end, bar)
    finally:
        if bar is not None:
            bar.close()
    if history.data["t"][-1] < state.t:
        history.record(model, state)
    if writer is not None and (not writer.times or writer.times[-1] < state.t):
        _write(writer, model, state)
    return _result(model, state, ended_by, time.perf_counter() - t0, integrator, history,
                   writer.times if writer is not None else [])


def _fail(model, state, what, e, writer):
    msg = f"FE run failed at t = {state.t * 1e6:.6g} us: {what} in {_element_name(model, state, e)}"
    _write(writer, model, state)
    raise FemRunError(msg, state.t, int(e))


#: Steps between history samples of the explicit integrator (the implicit one samples every step).
HISTORY_EVERY = 100


def _explicit(model, s, state, writer, history, t_max, end, bar):
    hx, hc, G_hi = model.hardening
    net_force(state.x, state.sig, state.q, 0.0, model.p_m, model.T, model.shape, model.cycles, state.f)
    every = s.output_every
    hist_every = min(every, HISTORY_EVERY)
    s_zero = zero_porosity_sum(model)
    dt_max = max_step(model)
    while True:
        t_stop = min(end.next_check, t_max)
        nmax = hist_every - state.steps % hist_every
        t_before = state.t
        status, e, k, t, dt_prev, _ = explicit_steps(
            state.x, state.v, state.f, model.mass_node, model.fixed_inner, state.sig, state.th, state.Gm,
            state.ep, state.q, state.dvol, model.region, model.Eb, model.nu, model.mass_e, hx, hc, G_hi,
            model.copper_hardening, s.viscosity_linear, s.viscosity_quadratic, s.cfl, model.p_m, model.T,
            model.shape, model.cycles, state.t, state.dt_prev, t_stop, nmax, state.en, state.yflag, s_zero,
            dt_max, state.thmin, state.dil)
        state.steps += k
        state.t, state.dt_prev = t, dt_prev
        if bar is not None:
            bar.update(round((t - t_before) * 1e6, 6))
        if status == NAN:
            _fail(model, state, "non-finite stress or velocity", e, writer)
        if status == INVERTED:
            _fail(model, state, "inverted element (non-positive length)", e, writer)
        if not (np.all(np.isfinite(state.x)) and np.all(np.isfinite(state.en))):
            _fail(model, state, "non-finite state", int(np.argmax(~np.isfinite(state.x[:-1]))), writer)
        if status == ZERO_POROSITY:
            return "zero_porosity"
        if state.steps % hist_every == 0:
            history.record(model, state)
        if state.steps % every == 0:
            _write(writer, model, state)
        if t >= end.next_check * (1.0 - 1e-12):
            if end.check(state.th, state.steps, state.en[KE], state.en[W_EXT]):
                return "rest"
        if t >= t_max * (1.0 - 1e-12):
            return "time_cap"


# ---------------------------------------------------------------------------------------------
# implicit Newmark / HHT-alpha with Newton on the consistent tangent
def _implicit(model, s, state, writer, history, t_max, end, bar):
    from lumped.pulse import p_c

    alpha = s.hht_alpha
    beta = 0.25 * (1.0 - alpha) ** 2
    gamma = 0.5 - alpha
    hx, hc, G_hi = model.hardening
    n = model.n_elements
    N = n + 1
    M = model.mass_node
    dt_nom = min(implicit_dt(model, s), max_step(model))
    fi_n = np.zeros(N)
    fe_n = np.zeros(N)
    # buffers
    sig1 = np.empty((n, 3))
    th1, G1, ep1, dpl = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    deps, depsp = np.empty((n, 3)), np.empty((n, 3))
    D = np.empty((n, 3, 3))
    Klo, Kdi, Kup, fi1 = np.empty(N), np.empty(N), np.empty(N), np.empty(N)
    ab = np.zeros((3, N))
    scale_x = float(model.r0[-1])
    two_pi = 2.0 * math.pi
    fe_n[-1] = -two_pi * state.x[-1] * p_c(0.0, model.p_m, model.T, model.shape, model.cycles)
    state.a[:] = fe_n / M
    if model.fixed_inner:
        state.a[0] = 0.0
    dt = dt_nom
    every = s.output_every

    def residual(du, dt, p1):
        """HHT residual, its Jacobian (banded, in ``ab``) and the force scale at increment ``du``;
        ``None, element`` if an element inverts or a stress is not finite."""
        x1 = state.x + du
        a1 = (du - dt * state.v) / (beta * dt * dt) - (0.5 / beta - 1.0) * state.a
        bad = update_elements(state.x, du, state.sig, state.th, state.Gm, state.ep, model.region, model.Eb,
                              model.nu, hx, hc, G_hi, model.copper_hardening, True, sig1, th1, G1, ep1, dpl,
                              deps, depsp, D)
        if bad >= 0:
            return None, bad
        tangent_force(state.x, du, sig1, D, Klo, Kdi, Kup, fi1)
        fe1 = np.zeros(N)
        fe1[-1] = -two_pi * x1[-1] * p1
        R = M * a1 + (1.0 + alpha) * (fi1 - fe1) - alpha * (fi_n - fe_n)
        if model.fixed_inner:
            R[0] = 0.0
        if not np.all(np.isfinite(R)):
            return None, int(np.argmax(~np.isfinite(R[:-1])))
        # scale of the element contributions (the net nodal force is their small difference)
        fscale = max(two_pi * x1[-1] * np.abs(sig1[:, :2]).max(), np.abs(fe1).max(), np.abs(M * a1).max(), 1e-300)
        return (R, fscale, x1, a1, fe1), -1

    def jacobian(dt, p1):
        ab[0, 1:] = (1.0 + alpha) * Kup[:-1]
        ab[1, :] = M / (beta * dt * dt) + (1.0 + alpha) * Kdi
        ab[1, -1] += (1.0 + alpha) * two_pi * p1
        ab[2, :-1] = (1.0 + alpha) * Klo[:-1]
        if model.fixed_inner:
            ab[1, 0] = 1.0
            ab[0, 1] = 0.0
            ab[2, 0] = 0.0

    def attempt(dt):
        """One HHT step by Newton on the consistent tangent with a backtracking line search on
        |R| (elastic/plastic switching can make plain Newton cycle between two states)."""
        t1 = state.t + dt
        p1 = p_c(t1, model.p_m, model.T, model.shape, model.cycles)
        du = dt * state.v + 0.5 * dt * dt * state.a  # the unknown: displacement increment
        if model.fixed_inner:
            du[0] = 0.0
        out, e = residual(du, dt, p1)
        if out is None:
            return None, e
        for it in range(40):
            R, fscale, x1, a1, fe1 = out
            jacobian(dt, p1)
            dx = solve_banded((1, 1), ab, -R)
            r0 = np.abs(R).max()
            step = 1.0
            for ls in range(8):
                trial, e = residual(du + step * dx, dt, p1)
                if trial is not None and (np.abs(trial[0]).max() < (1.0 - 1e-4 * step) * r0 or ls == 7):
                    break
                step *= 0.5
            if trial is None:
                return None, e
            du = du + step * dx
            out = trial
            R, fscale = out[0], out[1]
            if step * np.abs(dx).max() <= 1e-12 * scale_x and np.abs(R).max() <= 1e-8 * fscale:
                break
        else:
            return None, min(int(np.argmax(np.abs(out[0]))), n - 1)
        R, fscale, x1, a1, fe1 = out  # sig1, th1, ... hold the state at this increment
        return (x1, du, a1, fe1, fi1.copy()), -1

    while True:
        t_stop = min(end.next_check, t_max)
        h = min(dt, t_stop - state.t)
        if t_stop - state.t - h < 1e-3 * h:
            h = t_stop - state.t
        for cut in range(12):
            out, e = attempt(h)
            if out is not None:
                break
            h *= 0.5
        else:
            what = "inverted element" if e >= 0 and np.any(np.diff(state.x) <= 0) else "Newton without convergence"
            _fail(model, state, f"{what} (step cut to {h * 1e6:.3g} us)", max(e, 0), writer)
        dt = h if cut > 0 else min(dt_nom, 2.0 * dt)  # after a cut, recover by doubling
        x1, du, a1, fe1, fi1c = out
        v1 = state.v + h * ((1.0 - gamma) * state.a + gamma * a1)
        # energies (trapezoidal on the stress power; no artificial viscosity in the implicit run)
        xm = state.x + 0.5 * du
        Vm = np.pi * (xm[1:] ** 2 - xm[:-1] ** 2)
        sm = 0.5 * (state.sig + sig1)
        state.en[W_PL] += np.sum(np.sum(sm * depsp, axis=1) * Vm)
        state.en[W_EL] += np.sum(np.sum(sm * (deps - depsp), axis=1) * Vm)
        state.en[W_EXT] += 0.5 * (fe_n[-1] + fe1[-1]) * du[-1]
        state.en[KE] = 0.5 * np.sum(M * v1 * v1)
        yielded = dpl > YIELD_TOL
        state.yflag[yielded] = 1
        state.x, state.v, state.a = x1, v1, a1
        state.sig[:] = sig1
        state.th[:] = th1
        state.Gm[:] = G1
        state.ep[:] = ep1
        fi_n, fe_n = fi1c, fe1
        state.t += h
        state.steps += 1
        if yielded.any():
            state.en[T_LAST_YIELD] = state.t
        pw = model.powder
        if pw.any():
            state.en[TENSION] = max(state.en[TENSION], sig1[pw, :2].max())
        lower = pw & (th1 < state.thmin)
        state.thmin[lower] = th1[lower]
        state.dil[:] = np.maximum(state.dil, np.where(pw, th1 - state.thmin, 0.0))
        if bar is not None:
            bar.update(round(h * 1e6, 6))
        if not (np.all(np.isfinite(state.x)) and np.all(np.isfinite(state.sig))):
            _fail(model, state, "non-finite state", 0, writer)
        if reached_zero_porosity(model, unloaded_density(model, state.th)):
            return "zero_porosity"
        history.record(model, state)
        if state.steps % every == 0:
            _write(writer, model, state)
        if state.t >= end.next_check * (1.0 - 1e-12):
            if end.check(state.th, state.steps, state.en[KE], state.en[W_EXT]):
                return "rest"
        if state.t >= t_max * (1.0 - 1e-12):
            return "time_cap"
