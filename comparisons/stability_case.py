"""One case of the stability study (:mod:`comparisons.stability`): both models under a wall-clock limit
(:func:`both_models`, each in a child process, :func:`comparisons.time_limit.call_limited`), or
refused up front with the reason (:func:`refusal`: a scene the FE refuses, or an explicit FE run
predicted to need more than :data:`MAX_ELEMENT_STEPS` element-steps)."""
import math
import time

import numpy as np

from .time_limit import call_limited

TIME_LIMIT_S = 60.0
#: explicit FE runs predicted to need more element-steps than this are refused (at ~0.1-0.2 us per
#: element-step: about the default time limit)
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


def _fem(scene):
    import fem

    from .fem_view import fem_row

    r = fem.run(scene)
    row = fem_row(r, scene)
    return {k: row[k] for k in ("ended_by", "rho_end", "rho_loaded", "theta_min", "theta_max", "t_end",
                                "steps", "runtime_s", "energy_residual", "max_tension", "dilation",
                                "integrator", "finite", "reached_zero", "elements_powder", "elements_shell")}


def predicted_explicit_steps(scene):
    """(steps, elements, stable step, duration): explicit steps to a likely end, the stable step of
    the initial mesh with the powder at the lumped model's final porosity (the step shrinks as the
    powder stiffens), against the lumped model's time to rest plus four periods (the FE's end rule
    needs whole periods)."""
    from fem.elements import wave_speed
    from fem.model import build_model
    from fem.result import unloaded_element_density
    from lumped.solver import solve

    m = build_model(scene)
    lum = solve(scene)
    h = m.r0[m.left + 1] - m.r0[m.left]
    th = np.where(m.powder, max(lum.theta_end, 1e-3), 0.0)
    rho = unloaded_element_density(m, th)
    c = np.array([wave_speed(int(g), E, n, t, r)
                  for g, E, n, t, r in zip(m.region, m.Eb, m.nu, th, rho, strict=True)])
    dt = scene.fem.cfl * float(np.min(h / c))
    window = 4 * scene.pulse.period if scene.pulse.shape == "sin2" else 5 * m.transit_time()
    return (lum.t_end + window) / dt, m.n_elements, dt, lum.t_end + window


def refusal(scene, which):
    """The reason a solver is not run on this scene, or None."""
    if which == "fem":
        from fem.plan import prepare
        from lumped.cliutil import InputError

        try:
            plan = prepare(scene, max_steps=math.inf)
        except InputError as err:  # a scene the FE refuses (an endless train it cannot end, ...)
            return str(err)
        if plan.integrator != "explicit":
            return None
        n, ne, dt, dur = predicted_explicit_steps(scene)
        if n * ne > MAX_ELEMENT_STEPS:
            return (f"explicit FE would need ~{n:.2g} steps x {ne} elements (> {MAX_ELEMENT_STEPS:.0e} "
                    f"element-steps): stable step {dt * 1e9:.3g} ns against ~{dur * 1e6:.4g} us to the end")
    return None


def both_models(scene, limit=TIME_LIMIT_S):
    """The stability row of one scene: each model under ``limit`` s, or refused with a reason."""
    out = {"time_limit_s": limit}
    for which, fn in (("lumped", _lumped), ("fem", _fem)):
        try:
            why = refusal(scene, which)
        except Exception as err:  # noqa: BLE001 - a prediction that fails is reported, the run still tried
            why = None
            out[f"{which}_note"] = f"no cost prediction: {type(err).__name__}: {err}"
        if why:
            out[f"{which}_outcome"] = "refused"
            out[f"{which}_reason"] = why
            continue
        status, value, wall = call_limited(fn, scene, limit)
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
