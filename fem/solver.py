"""A run: ``integrate(model, settings)`` for a built model (docs/fem.md, "Time integration", "What every run
must report"); :func:`fem.scene_run.run` runs a scene end to end (estimate, output directory, Ctrl-C).

The run's state (:class:`fem.stepper.State`) is advanced by a stepper (the contract
:class:`fem.stepper.Stepper`: :class:`fem.explicit.ExplicitStepper` or :class:`fem.implicit.HHTStepper`)
window by window; between calls the run samples its history
(:class:`History`), writes frames (:class:`fem.output.FrameWriter`) and applies the end rule
(:mod:`fem.end_rule`). The result is a :class:`fem.result.FemResult`.
"""
import time

import numpy as np

from base.errors import RunFailed
from lumped.compaction_time import t_compacted
from lumped.pulse import p_c

from .auto import implicit_dt, implicit_max_step, max_step, resolve
from .contact import gaps
from .end_rule import EndRule, default_time_cap
from .mesh import POWDER
from .result import (
    HISTORY_KEYS,
    FemResult,
    elastic_strain,
    loaded_density,
    reached_zero_porosity,
    result_warnings,
    unloaded_density,
    unloaded_element_density,
)
from .status import KE, TENSION, W_CONTACT, W_EL, W_EXT, W_NUM, W_PL, W_VISC, Status
from .stepper import State

#: Steps between history samples of the explicit integrator (the implicit one samples every step).
HISTORY_EVERY = 100
#: Element-steps the explicit integrator takes per call at most (about a second's work): between
#: calls the run writes frames, shows its progress, notices Ctrl-C.
BATCH_WORK = 2e7


class FemRunError(RunFailed):
    """A run that went wrong (NaN, inverted element, Newton without convergence). The message
    names the time and the element; ``result`` holds the state reached (if any)."""

    def __init__(self, message, t=None, element=None, result=None):
        super().__init__(message)
        self.t, self.element, self.result = t, element, result


class History:
    """Time series sampled during a run (:data:`fem.result.HISTORY_KEYS`), every ``every`` steps (the
    steppers sample it, :meth:`fem.stepper.Stepper.advance`), and the largest kinetic energy sampled
    since the run last asked (:meth:`kinetic_max`, what the end rule observes)."""

    def __init__(self, every=1):
        self.every = every
        self.data = {k: [] for k in HISTORY_KEYS}
        self._kinetic = None

    def kinetic_max(self):
        """The largest kinetic energy sampled since the last call (None if none)."""
        k, self._kinetic = self._kinetic, None
        return k

    def _observe(self, kinetic):
        self._kinetic = kinetic if self._kinetic is None else max(self._kinetic, kinetic)

    def extend(self, rows):
        """Samples taken by compiled steps: one row per sample, the columns in
        :data:`fem.result.HISTORY_KEYS` order."""
        for k, col in zip(HISTORY_KEYS, rows.T, strict=True):
            self.data[k].extend(col.tolist())
        self._observe(float(rows[:, HISTORY_KEYS.index("kinetic")].max()))

    def record(self, model, state, observed=True):
        """A sample of ``state`` (``observed``: its kinetic energy counts for the end rule)."""
        d = self.data
        if observed:
            self._observe(state.en[KE])
        d["t"].append(state.t)
        d["R"].append(state.x[model.n_powder_nodes])
        d["R_c"].append(state.x[-1])
        d["p_c"].append(p_c(state.t, model.pulse))
        d["kinetic"].append(state.en[KE])
        d["work"].append(state.en[W_EXT])
        d["sigma_r_inner"].append(state.sig[0, 0])
        d["rho_unloaded"].append(unloaded_density(model, state.th))
        d["rho_loaded"].append(loaded_density(model, state.x))
        d["tension"].append(max(state.en[TENSION], 0.0))
        d["dilation"].append(float(state.dil.max()))
        g_rod, g_shell = gaps(model, state.x)
        d["gap_rod"].append(g_rod)
        d["gap_shell"].append(g_shell)
        state.en[TENSION] = 0.0

    def arrays(self):
        return {k: np.array(v) for k, v in self.data.items()}


def _element_name(model, state, e):
    e = int(max(0, min(e, model.n_elements - 1)))
    a = model.left[e]
    reg = "powder" if model.region[e] == POWDER else "shell"
    return (f"element {e} ({reg}, r0 = {model.r0[a] * 1e3:.4g}..{model.r0[a + 1] * 1e3:.4g} mm, "
            f"now at r = {state.x[a] * 1e3:.4g} mm)")


def _result(model, state, ended_by, runtime, integrator, history, times, recomp=None):
    pw = model.powder
    rho = model.mass_e / model.volumes(state.x)
    m = model.mass_e[pw] if pw.any() else np.ones(1)
    th = state.th[pw] if pw.any() else np.full(1, np.nan)
    tmean = float(np.sum(m * th) / m.sum())
    rho_end = unloaded_density(model, state.th)
    hist = history.arrays()
    t_c = t_compacted(hist["t"], hist["rho_unloaded"])
    after = hist["t"] > t_c
    max_tension = float(hist["tension"][after].max()) if after.any() else 0.0
    # a closed contact's gap is zero up to the round-off of the radii (the last bits of x): report 0
    eps = 16.0 * np.finfo(float).eps * float(np.max(np.abs(state.x)))
    gap_rod, gap_shell = (0.0 if abs(g) <= eps else g for g in gaps(model, state.x))
    en = state.en
    W = en[W_EXT]
    resid = W - en[KE] - en[W_EL] - en[W_PL] - en[W_VISC] - en[W_CONTACT] - en[W_NUM]
    strain = elastic_strain(hist)
    return FemResult(
        rho_end=rho_end, rho_loaded=loaded_density(model, state.x), theta_min=float(th.min()),
        theta_max=float(th.max()), theta_std=float(np.sqrt(np.sum(m * (th - tmean) ** 2) / m.sum())),
        theta_end=1.0 - rho_end / model.rho_max, reached_zero=bool(reached_zero_porosity(model, rho_end)),
        t_end=state.t, t_compacted=t_c, ended_by=ended_by, energy_residual=float(resid / W) if W > 0 else 0.0,
        max_tension=max_tension, dilation=float(state.dil.max()), gap_rod=gap_rod, gap_shell=gap_shell,
        steps=int(state.steps), runtime_s=float(runtime), integrator=integrator,
        recompaction_rate=None if recomp is None else float(recomp.rate),
        rho_limit=None if recomp is None or recomp.rho_limit is None else float(recomp.rho_limit),
        elastic_strain=strain, warnings=result_warnings(strain, hist, model.rho_max),
        r0=model.r0.copy(), x=state.x.copy(), v=state.v.copy(), theta=state.th.copy(), rho=rho,
        rho_unloaded=unloaded_element_density(model, state.th), sigma=state.sig.copy(),
        Gamma0=np.where(pw, state.Gm, 0.0), eps_p=state.ep.copy(), region=model.region.copy(),
        left=model.left.copy(),
        mass_e=model.mass_e.copy(), mass_node=model.mass_node.copy(),
        energy={"work": W, "kinetic": en[KE], "elastic": en[W_EL], "plastic": en[W_PL], "viscous": en[W_VISC],
                "contact": en[W_CONTACT], "numerical": en[W_NUM], "residual": resid},
        history=hist, times=list(times))


def _write(writer, model, state):
    if writer is None:
        return
    rho = model.mass_e / model.volumes(state.x)
    writer.write(state.t, state.x - model.r0, state.v, state.th, rho,
                 unloaded_element_density(model, state.th), state.sig, np.where(model.powder, state.Gm, 0.0),
                 state.yflag)
    state.yflag[:] = 0


def _stepper(model, settings, integrator):
    if integrator == "explicit":
        from .explicit import ExplicitStepper

        return ExplicitStepper(model, settings, max_step(model))
    from .implicit import HHTStepper

    return HHTStepper(model, settings, min(implicit_dt(model, settings), implicit_max_step(model)))


def integrate(model, settings, writer=None, progress=False, integrator=None, t_max=None):
    """Run ``model`` with the ``[fem]`` settings (:class:`fem.settings.FemSettings`) to the end
    rule; returns a :class:`fem.result.FemResult`.

    ``t_max``: the time cap (default ``fem.t_max``, else :func:`fem.end_rule.default_time_cap`;
    :func:`fem.scene_run.run` passes its plan's, :func:`fem.plan.prepare`). ``writer``: a
    :class:`fem.output.FrameWriter` or None. Raises :class:`FemRunError` when the run goes wrong
    (the writer keeps the frames written so far)."""
    integrator, settings = resolve(model, settings, integrator)
    if t_max is None:
        t_max = settings.t_max if settings.t_max is not None else default_time_cap(model)
    state = State(model)
    every = settings.output_every
    history = History(1 if integrator == "implicit" else min(every, HISTORY_EVERY))
    end = EndRule(model, settings.rest_tol)
    end.start(state.th, 0)
    stepper = _stepper(model, settings, integrator)
    stepper.start(state)
    # steps per call: to the next frame if frames are written, else about a second's work
    batch = max(history.every, round(BATCH_WORK / model.n_elements / history.every) * history.every)
    bar = None
    if progress:
        from base.progress import progress_bar

        bar = progress_bar(total=round(t_max * 1e6, 3), unit="us", desc=f"fem {integrator}", leave=False,
                           enabled=True,
                           bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} us [{elapsed}<{remaining}]")
    t0 = time.perf_counter()
    _write(writer, model, state)
    history.record(model, state, observed=False)
    try:
        while True:
            t_before = state.t
            nmax = every - state.steps % every if writer is not None else batch
            report = stepper.advance(state, min(end.next_check, t_max), nmax, history)
            if bar is not None:
                bar.update(round((state.t - t_before) * 1e6, 6))
            if report.failed:
                msg = (f"FE run failed at t = {state.t * 1e6:.6g} us: {report.message} in "
                       f"{_element_name(model, state, report.element)}")
                _write(writer, model, state)
                raise FemRunError(msg, state.t, report.element)
            if report.status == Status.ZERO_POROSITY:
                ended_by = "zero_porosity"
                break
            kinetic = history.kinetic_max()
            if kinetic is not None:
                end.observe(kinetic)
            if state.steps % every == 0:
                _write(writer, model, state)
            if state.t >= end.next_check * (1.0 - 1e-12):
                ended_by = end.check(state.th, state.steps, state.en[KE], state.en[W_EXT])
                if ended_by is not None:  # "rest" or "recompacting"
                    break
            if state.t >= t_max * (1.0 - 1e-12):
                ended_by = "time_cap"
                break
    finally:
        if bar is not None:
            bar.close()
    if history.data["t"][-1] < state.t:
        history.record(model, state, observed=False)
    if writer is not None and (not writer.times or writer.times[-1] < state.t):
        _write(writer, model, state)
    return _result(model, state, ended_by, time.perf_counter() - t0, integrator, history,
                   writer.times if writer is not None else [], end.recompaction)
