"""One case of the stability study (:mod:`comparisons.stability.study`): both models under a wall-clock limit
(:func:`both_models`, each in a child process, :func:`comparisons.stability.time_limit.call_limited`), or
refused up front with the reason (:func:`fem_plan`: a scene the FE refuses, or an FE run whose
estimate (:mod:`fem.cost`) exceeds :data:`MAX_ELEMENT_STEPS` element-steps of work)."""
import math
import time

import numpy as np

from base.checks import Number
from lumped.scene import Scene

from .time_limit import call_limited

TIME_LIMIT_S = 60.0
#: ``stability --time-limit``: wall-clock seconds per model and case.
TIME_LIMIT = Number("--time-limit", 0.0, 86400.0, lo_open=True, unit="s")
#: FE runs estimated to need more work than this (explicit element-steps, fem.cost.step_cost)
#: are refused: at the explicit kernel's cost per element-step, about the default time limit
MAX_ELEMENT_STEPS = 3e8


def _lumped(scene):
    from lumped.solver import solve

    solve(scene)  # the first call in a process loads the compiled kernels: not the model's cost
    t0 = time.perf_counter()
    r = solve(scene)
    rt = time.perf_counter() - t0
    finite = bool(all(np.all(np.isfinite(a)) for a in (r.t, r.R, r.v, r.theta)))
    return {"ended_by": r.ended_by, "rho_end": r.rho_end, "theta_end": r.theta_end,
            "impact_speed": r.impact_speed, "t_end": r.t_end, "steps": int(len(r.t)), "runtime_s": rt,
            "finite": finite and math.isfinite(r.rho_end)}


FEM_KEYS = ("ended_by", "rho_end", "rho_loaded", "theta_min", "theta_max", "t_end", "steps", "dt",
            "runtime_s", "energy_residual", "max_tension", "dilation", "integrator", "finite", "reached_zero",
            "elements_powder", "elements_shell", "recompaction_rate", "rho_limit")


def _fem(plan):
    import fem

    from ..fem_view import fem_row

    r = fem.run(plan)
    row = fem_row(r, plan)
    return {k: row[k] for k in FEM_KEYS}


def fem_plan(scene):
    """``(plan, None)``: the FE's :class:`fem.plan.RunPlan` of the scene (prepared once, run by the
    child), or ``(None, reason)``: a scene the FE refuses, or a run whose estimated work to its
    expected end (:mod:`fem.cost`, either integrator) exceeds :data:`MAX_ELEMENT_STEPS`."""
    import fem
    from base.errors import InputError

    try:
        plan = fem.prepare(scene, max_steps=math.inf, max_work=math.inf)
    except InputError as err:  # a scene the FE refuses
        return None, str(err)
    est = plan.estimate
    if est.work > MAX_ELEMENT_STEPS:
        return None, (f"the FE run would need ~{est.work:.2g} element-steps (> {MAX_ELEMENT_STEPS:.0e}, "
                      f"about the time limit): {est.describe()}{rise_note(plan)}")
    return plan, None


def rise_note(plan):
    """Why an implicit run's step is short where a trace's rise sets it (:func:`fem.auto.implicit_max_step`),
    else ``""``."""
    from fem.auto import RISE_STEPS, implicit_dt, implicit_max_step, max_step
    from lumped.pulse import rise_time

    m = plan.model
    longest = min(implicit_dt(m, plan.settings), max_step(m))
    if plan.integrator != "implicit" or implicit_max_step(m) >= longest:
        return ""
    return (f"; the implicit step resolves the trace's fastest rise by half its peak "
            f"({rise_time(plan.model.pulse) * 1e9:.3g} ns) in {RISE_STEPS} steps")


def both_models(scene: Scene, limit: float = TIME_LIMIT_S) -> dict:
    """The stability row of one scene: each model run in a child process under a wall-clock limit,
    or refused up front with a reason (the FE when its cost estimate exceeds the limit's work).

    Parameters
    ----------
    scene : lumped.scene.Scene
        The scene (as validated by ``fem.load_scene``: its ``[fem]`` too).
    limit : float
        Each model's wall-clock limit (s).

    Returns
    -------
    dict
        Per model (``lumped_``, ``fem_`` prefixes): ``outcome`` (its ``ended_by``, ``"refused"``,
        ``"time_limit"`` or ``"failed"``), ``reason`` where it did not run to its end, ``wall_s``
        and the run's summary keys (``rho_end``, ``steps``, ``finite``, the FE's
        ``energy_residual`` ...); ``time_limit_s``.

    Examples
    --------
    >>> import fem
    >>> from comparisons.stability import both_models
    >>> row = both_models(fem.load_scene("scenes/default.toml", {"fem.elements_powder": 8}), limit=60)
    >>> row["lumped_outcome"], row["fem_outcome"], f"{row['fem_rho_end'] / row['lumped_rho_end'] - 1:+.2%}"
    ('rest', 'rest', '-0.05%')
    """
    out: dict = {"time_limit_s": limit}
    for which, fn in (("lumped", _lumped), ("fem", _fem)):
        arg, why = scene, None
        if which == "fem":
            try:
                arg, why = fem_plan(scene)
            except Exception as err:  # noqa: BLE001 - a prediction that fails is reported, the run still tried
                arg = scene
                out["fem_note"] = f"no cost prediction: {type(err).__name__}: {err}"
        if why:
            out[f"{which}_outcome"] = "refused"
            out[f"{which}_reason"] = why
            continue
        status, value, wall = call_limited(fn, arg, limit)
        out[f"{which}_wall_s"] = wall
        if status.startswith("ok"):
            out.update({f"{which}_{k}": v for k, v in value.items()})
            out[f"{which}_outcome"] = value["ended_by"]
            if status != "ok":
                out[f"{which}_note"] = "run without a time limit (no child process possible here)"
        elif status == "time_limit":
            out[f"{which}_outcome"] = "time_limit"
            out[f"{which}_reason"] = f"not finished within {limit:g} s"
        else:
            out[f"{which}_outcome"] = "failed"
            out[f"{which}_reason"] = value
    return out
