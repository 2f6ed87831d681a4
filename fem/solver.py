"""Running a model: integrators' drivers, the end rule, the result (fem.md, "Time integration",
"What every run must report").

End rule (fem.md): the run ends

- ``"rest"``: at the end of a whole pulse period ``T`` (a zero of ``p_c``) in which no quadrature
  point yielded (plastic increment above round-off, :data:`fem.kernels.YIELD_TOL`), i.e. one whole
  period after the last compaction; under a ``step`` pulse (which never returns to zero) the
  window is five elastic transit times of the whole radius and the kinetic energy must also have
  decayed below 1e-4 of the work, and densities are taken under load;
- ``"zero_porosity"``: when every powder point is below porosity 1e-3 (the FE approaches 0
  asymptotically, Psi ~ 1/theta);
- ``"time_cap"``: at ``fem.t_max`` (default: endless ``sin2``: 30 periods; ``cycles`` periods:
  ``cycles + 30`` periods; ``step``: 100 transit times), reported as such. (The elastic ringing
  of compact and shell after the compaction keeps yielding the powder at the rod for many periods:
  the default scene rests after 20 periods.) A field model cannot
  follow the lumped model's creep through millions of periods (model.md): with an endless pulse
  that keeps compacting a little every period the FE run ends by the time cap; compare with a
  finite pulse train (``pulse.cycles``).
"""
import math
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import solve_banded

from .kernels import (INVERTED, KE, MAX_TENSION, NAN, T_LAST_YIELD, W_EL, W_EXT, W_PL, W_VISC, YIELD_TOL,
                      ZERO_POROSITY, explicit_steps, net_force, tangent_force, update_elements)
from .mesh import POWDER

THETA_ZERO = 1e-3
JSON_KEYS = ("rho_end", "theta_min", "theta_max", "theta_std", "t_end", "ended_by", "energy_residual",
             "max_tension", "steps", "runtime_s")


class FemRunError(RuntimeError):
    """A run that went wrong (NaN, inverted element, Newton without convergence). The message
    names the time and the element; ``result`` holds the state reached (if any)."""

    def __init__(self, message, t=None, element=None, result=None):
        super().__init__(message)
        self.t, self.element, self.result = t, element, result


@dataclass
class FemResult:
    """The result of a run, with named fields (like scipy's ``OdeResult``); SI units.

    ``summary()`` gives the JSON keys of the CLI. Arrays are the final state: ``r0`` (initial nodal
    radii), ``x`` (current), ``v``; per element ``theta``, ``rho`` (``m_e / V_e``), ``sigma``
    (n, 3: r, theta, z), ``Gamma0``, ``eps_p`` (copper), ``region``. ``energy`` holds
    ``work``, ``kinetic``, ``elastic``, ``plastic``, ``viscous`` (J/m). ``history`` holds
    time series sampled at every output interval: ``t``, ``R``, ``R_c``, ``p_c``, ``kinetic``,
    ``work``, ``sigma_r_inner`` (radial stress of the innermost element: the load on the rod).
    """

    rho_end: float
    theta_min: float
    theta_max: float
    theta_std: float
    t_end: float
    ended_by: str
    energy_residual: float
    max_tension: float
    steps: int
    runtime_s: float
    integrator: str = "explicit"
    r0: np.ndarray = None
    x: np.ndarray = None
    v: np.ndarray = None
    theta: np.ndarray = None
    rho: np.ndarray = None
    sigma: np.ndarray = None
    Gamma0: np.ndarray = None
    eps_p: np.ndarray = None
    region: np.ndarray = None
    mass_initial: float = 0.0
    mass_final: float = 0.0
    energy: dict = field(default_factory=dict)
    history: dict = field(default_factory=dict)
    times: list = field(default_factory=list)

    def summary(self):
        """The run's JSON keys (SI units) as a dict."""
        out = {}
        for k in JSON_KEYS:
            v = getattr(self, k)
            out[k] = v if isinstance(v, str) else (int(v) if k == "steps" else float(v))
        return out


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


def _check_period(model, settings):
    if model.shape == 1:  # step
        return 5.0 * model.transit_time()
    return model.T


def implicit_dt(model, settings):
    """The implicit step: ``fem.dt``, else ``T/400`` (sin^2) or 1/100 of the check window (step)."""
    if settings.dt is not None:
        return settings.dt
    return model.T / 400.0 if model.shape == 0 else _check_period(model, settings) / 100.0


def _default_t_max(model):
    if model.shape == 1:
        return 100.0 * model.transit_time()
    if math.isfinite(model.cycles):
        return (model.cycles + 30.0) * model.T
    return 30.0 * model.T


def _result(model, state, ended_by, steps, runtime, integrator, history, times):
    pw = model.powder
    V = state.volumes()
    rho = model.mass_e / V
    m = model.mass_e
    if pw.any():
        mp = m[pw]
        rho_end = float(np.sum(mp * rho[pw]) / mp.sum())
        th = state.th[pw]
        tmean = float(np.sum(mp * th) / mp.sum())
        theta_std = float(np.sqrt(np.sum(mp * (th - tmean) ** 2) / mp.sum()))
        theta_min, theta_max = float(th.min()), float(th.max())
    else:
        rho_end = theta_std = theta_min = theta_max = float("nan")
    en = state.en
    W = en[W_EXT]
    resid = W - en[KE] - en[W_EL] - en[W_PL] - en[W_VISC]
    return FemResult(
        rho_end=rho_end, theta_min=theta_min, theta_max=theta_max, theta_std=theta_std, t_end=state.t,
        ended_by=ended_by, energy_residual=float(resid / W) if W > 0 else 0.0,
        max_tension=float(en[MAX_TENSION]), steps=int(steps), runtime_s=float(runtime),
        integrator=integrator, r0=model.r0.copy(), x=state.x.copy(), v=state.v.copy(), theta=state.th.copy(),
        rho=rho, sigma=state.sig.copy(), Gamma0=np.where(pw, state.Gm, 0.0), eps_p=state.ep.copy(),
        region=model.region.copy(), mass_initial=float(model.mass_e.sum()), mass_final=float(np.sum(rho * V)),
        energy={"work": W, "kinetic": en[KE], "elastic": en[W_EL], "plastic": en[W_PL], "viscous": en[W_VISC],
                "residual": resid},
        history={k: np.array(v) for k, v in history.items()}, times=list(times))


def _write(writer, model, state):
    if writer is None:
        return
    rho = model.mass_e / state.volumes()
    writer.write(state.t, state.x - model.r0, state.v, state.th, rho, state.sig,
                 np.where(model.powder, state.Gm, 0.0), state.yflag)
    state.yflag[:] = 0


def _record(history, model, state):
    from lumped.pulse import p_c

    ip = int(np.count_nonzero(model.powder))
    history["t"].append(state.t)
    history["R"].append(state.x[ip])
    history["R_c"].append(state.x[-1])
    history["p_c"].append(p_c(state.t, model.p_m, model.T, model.shape, model.cycles))
    history["kinetic"].append(state.en[KE])
    history["work"].append(state.en[W_EXT])
    history["sigma_r_inner"].append(state.sig[0, 0])


def solve(model, settings, writer=None, progress=False, integrator=None):
    """Run ``model`` with the ``[fem]`` settings to the end rule; returns a :class:`FemResult`.

    ``writer``: a :class:`fem.output.FrameWriter` or None. Raises :class:`FemRunError` when the
    run goes wrong (the writer keeps the frames written so far)."""
    integrator = integrator or settings.integrator
    t_max = settings.t_max if settings.t_max is not None else _default_t_max(model)
    P = _check_period(model, settings)
    state = State(model)
    history = {k: [] for k in ("t", "R", "R_c", "p_c", "kinetic", "work", "sigma_r_inner")}
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=round(t_max * 1e6, 3), unit="us", desc=f"fem {integrator}", leave=False,
                   bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} us [{elapsed}<{remaining}]")
    t0 = time.perf_counter()
    _write(writer, model, state)
    _record(history, model, state)
    step = _explicit if integrator == "explicit" else _implicit
    try:
        ended_by = step(model, settings, state, writer, history, t_max, P, bar)
    finally:
        if bar is not None:
            bar.close()
    _record(history, model, state)
    if writer is not None and (not writer.times or writer.times[-1] < state.t):
        _write(writer, model, state)
    return _result(model, state, ended_by, state.steps, time.perf_counter() - t0, integrator, history,
                   writer.times if writer is not None else [])


def _rest(model, state, check_start):
    """No yielding during the whole window ending now (and, under a step, motion has ceased)."""
    if state.en[T_LAST_YIELD] > check_start:
        return False
    if model.shape == 1:
        return state.en[KE] <= 1e-4 * max(state.en[W_EXT], 1e-300)
    return True


def _fail(model, state, what, e, writer, history, t0=None):
    msg = f"FE run failed at t = {state.t * 1e6:.6g} us: {what} in {_element_name(model, state, e)}"
    _write(writer, model, state)
    raise FemRunError(msg, state.t, int(e))


def _explicit(model, s, state, writer, history, t_max, P, bar):
    hx, hc, G_hi = model.hardening
    net_force(state.x, state.sig, state.q, 0.0, model.p_m, model.T, model.shape, model.cycles, state.f)
    next_check = P
    every = s.output_every
    while True:
        t_stop = min(next_check, t_max)
        nmax = every - state.steps % every
        t_before = state.t
        status, e, k, t, dt_prev, _ = explicit_steps(
            state.x, state.v, state.f, model.mass_node, model.fixed_inner, state.sig, state.th, state.Gm,
            state.ep, state.q, state.dvol, model.region, model.Eb, model.nu, model.mass_e, hx, hc, G_hi,
            model.copper_hardening, s.viscosity_linear, s.viscosity_quadratic, s.cfl, model.p_m, model.T,
            model.shape, model.cycles, state.t, state.dt_prev, t_stop, nmax, state.en, state.yflag, THETA_ZERO)
        state.steps += k
        state.t, state.dt_prev = t, dt_prev
        if bar is not None:
            bar.update(round((t - t_before) * 1e6, 6))
        if status == NAN:
            _fail(model, state, "non-finite stress or velocity", e, writer, history)
        if status == INVERTED:
            _fail(model, state, "inverted element (non-positive length)", e, writer, history)
        if not (np.all(np.isfinite(state.x)) and np.all(np.isfinite(state.en))):
            _fail(model, state, "non-finite state", int(np.argmax(~np.isfinite(state.x[:-1]))), writer, history)
        if status == ZERO_POROSITY:
            return "zero_porosity"
        if state.steps % every == 0:
            _write(writer, model, state)
            _record(history, model, state)
        if t >= next_check * (1.0 - 1e-12):
            if _rest(model, state, next_check - P):
                return "rest"
            next_check += P
        if t >= t_max * (1.0 - 1e-12):
            return "time_cap"


# ---------------------------------------------------------------------------------------------
# implicit Newmark / HHT-alpha with Newton on the consistent tangent
def _implicit(model, s, state, writer, history, t_max, P, bar):
    from lumped.pulse import p_c

    alpha = s.hht_alpha
    beta = 0.25 * (1.0 - alpha) ** 2
    gamma = 0.5 - alpha
    hx, hc, G_hi = model.hardening
    n = model.n_elements
    N = n + 1
    M = model.mass_node
    dt_nom = implicit_dt(model, s)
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
    next_check = P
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
        t_stop = min(next_check, t_max)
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
            _fail(model, state, f"{what} (step cut to {h * 1e6:.3g} us)", max(e, 0), writer, history)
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
            state.en[MAX_TENSION] = 0.0
        else:
            tens = sig1[model.powder, 0]
            if tens.size and tens.max() > state.en[MAX_TENSION]:
                state.en[MAX_TENSION] = tens.max()
        if bar is not None:
            bar.update(round(h * 1e6, 6))
        if not (np.all(np.isfinite(state.x)) and np.all(np.isfinite(state.sig))):
            _fail(model, state, "non-finite state", 0, writer, history)
        if model.powder.any() and state.th[model.powder].max() <= THETA_ZERO:
            return "zero_porosity"
        if state.steps % every == 0:
            _write(writer, model, state)
            _record(history, model, state)
        if state.t >= next_check * (1.0 - 1e-12):
            if _rest(model, state, next_check - P):
                return "rest"
            next_check += P
        if state.t >= t_max * (1.0 - 1e-12):
            return "time_cap"
