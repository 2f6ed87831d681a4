"""What the comparisons read from one FE run (docs/fem.md, "What every run must report"), in one place.

:func:`fem_row` gives the quantities compared with the lumped model (the UNLOADED density
``rho_end``, the final porosity field's min/max/std, ``t_compacted``) and the FE's own (loaded
density, tension, gaps, energy residual, integrator, steps). The levels of a refinement study are
:func:`fem.refine.refined_plans`'s (the one definition).
"""
import numpy as np

FEM_COLUMNS = ("elements_powder", "elements_shell", "dt", "integrator", "rho_end", "rho_loaded", "theta_min",
               "theta_max", "theta_std", "t_compacted", "t_end", "ended_by", "steps", "runtime_s",
               "energy_residual", "max_tension", "dilation", "gap_rod", "gap_shell", "reached_zero", "finite",
               "recompaction_rate", "rho_limit",
               "elastic_strain", "warnings")


def powder_mask(result):
    from fem.mesh import POWDER

    return np.asarray(result.region) == POWDER


def element_nodes(result):
    """Index of each element's inner node in ``result.x``: with powder and shell in unilateral
    contact each body has its own interface node (one node more than elements + 1)."""
    if getattr(result, "left", None) is not None:
        return np.asarray(result.left)
    n = np.asarray(result.theta).size
    left = np.arange(n)
    if np.asarray(result.x).size == n + 2:
        left = left + (left >= int(np.count_nonzero(powder_mask(result))))
    return left


def theta_profile(result):
    """(current mid-radius of each powder element, m; its final porosity)."""
    pw = powder_mask(result)
    x = np.asarray(result.x)
    left = element_nodes(result)
    mid = 0.5 * (x[left] + x[left + 1])
    return mid[pw], np.asarray(result.theta)[pw]


def density_history(result):
    """(t, unloaded mean density, loaded mean density) of the powder along the run's history."""
    h = result.history
    return np.asarray(h["t"]), np.asarray(h["rho_unloaded"]), np.asarray(h["rho_loaded"])


def warm_fem(scene, integrators=("explicit", "implicit"), lumped=None):
    """Run the FE once per integrator on a tiny mesh of ``scene`` for a tenth of a period, results
    dropped: the first run in a process loads (or, after an edit or install, compiles) the compiled
    kernels, which is not the model's cost. Studies that report run times call it before their
    first timed run, so that every run time is of compiled code, warm. ``lumped``: the scene's
    lumped result if the caller has it (else the FE's plan solves it)."""
    import fem
    from lumped.scene import with_overrides

    for integ in integrators:
        tiny = with_overrides(scene, {"fem.elements_powder": 4, "fem.elements_shell": 1,
                                      "fem.integrator": integ, "fem.t_max": 0.1 * scene.pulse.period})
        fem.run(tiny if lumped is None else fem.prepare(tiny, lumped=lumped), progress=False)


def fem_row(result, plan):
    """The CSV/JSON row of one FE run (SI); ``plan``: the run's :class:`fem.plan.RunPlan` (or its
    scene, whose ``fem.dt`` is then the implicit step reported)."""
    pw = powder_mask(result)
    fields = [result.x, result.v, result.theta, result.sigma]
    finite = bool(all(np.all(np.isfinite(np.asarray(f))) for f in fields if f is not None))
    dt = plan.dt if hasattr(plan, "dt") else plan.fem.dt
    return {"elements_powder": int(pw.sum()), "elements_shell": int((~pw).sum()),
            "dt": dt if result.integrator == "implicit" else None, "integrator": result.integrator,
            "rho_end": float(result.rho_end), "rho_loaded": float(result.rho_loaded),
            "theta_min": float(result.theta_min), "theta_max": float(result.theta_max),
            "theta_std": float(result.theta_std), "t_compacted": float(result.t_compacted),
            "t_end": float(result.t_end), "ended_by": result.ended_by, "steps": int(result.steps),
            "runtime_s": float(result.runtime_s), "energy_residual": float(result.energy_residual),
            "max_tension": float(result.max_tension), "dilation": float(result.dilation),
            "elastic_strain": float(result.elastic_strain), "warnings": "; ".join(result.warnings),
            "gap_rod": float(result.gap_rod), "gap_shell": float(result.gap_shell),
            "reached_zero": bool(result.reached_zero), "finite": finite,
            "recompaction_rate": result.recompaction_rate, "rho_limit": result.rho_limit}
