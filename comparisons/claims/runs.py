"""The FE runs of one point of a claim's curve: the sweep models of ``claims`` (each ``f(scene) ->
dict``, JSON-able, SI; :mod:`comparisons.sweeps.registry`).

:func:`fem_point`: the unloaded ``rho_end`` (docs/fem.md) under each pulse train of
:data:`TRAINS`, at two meshes (:func:`fem.refine.refined_plans`: the
scene's mesh and half of it, one integrator for both): the finer mesh's value, its error the
change from the coarser (:func:`fem.refine.richardson` at first order).

:func:`fem_threshold`: the FE's own threshold ``p_m0`` (Fig. 1): the least amplitude at which the
FE reaches zero porosity (:attr:`fem.result.FemResult.reached_zero`), by the bisection of
:func:`lumped.threshold.least_amplitude` on FE runs, to :data:`THRESHOLD_RTOL`, at both meshes and
both trains (one pulse first): the coarser mesh's search starts from the lumped ``p_m0`` (one
pulse) or the one-pulse answer (the endless train) with brackets of :data:`FIRST_STEP`, the finer
mesh's from the coarser one's answer with :data:`NEXT_STEP`.

A run the FE refuses (beyond its step or memory limit, :func:`fem.plan.prepare`) or one that fails
is a result (``status`` ``"refused"`` or ``"failed"`` with the reason), so that each point says so.
"""
from base.errors import InputError
from lumped.scene import SceneError, with_overrides

#: The FE's pulse trains: the paper's endless one (``None``, ``pulse.cycles`` unset) and one pulse.
TRAINS = {"fem": None, "fem_one_pulse": 1}
#: Relative tolerance of the FE threshold's bisection (below the change between the two meshes).
THRESHOLD_RTOL = 5e-3
#: The bracketing factors of a search from another train's answer, and from the coarser mesh's.
FIRST_STEP, NEXT_STEP = 1.25, 1 + 2 * THRESHOLD_RTOL


def _train(scene, cycles):
    return scene if cycles is None else with_overrides(scene, {"pulse.cycles": cycles})


def _plans(scene):
    from fem.refine import refined_plans

    return refined_plans(scene, 2, finest=True, command="claims")


def _not_run(err):
    from fem.solver import FemRunError

    status = "failed" if isinstance(err, (FemRunError, FloatingPointError)) else "refused"
    return {"status": status, "why": str(err).splitlines()[0] if str(err) else type(err).__name__}


def _errors():
    from fem.solver import FemRunError

    return (SceneError, InputError, FemRunError, FloatingPointError)


def rho_at_two_meshes(scene):
    """``rho_end`` of ``scene`` at its mesh and half of it (see the module docstring)."""
    import fem
    from fem.refine import richardson

    from ..fem_view import fem_row

    try:
        plans = _plans(scene)
        rows = []
        for plan in plans:
            r = fem.run(plan, progress=False)
            rows.append(fem_row(r, plan))
    except _errors() as err:
        return _not_run(err)
    coarse, fine = rows
    ex = richardson([coarse["rho_end"], fine["rho_end"]], order=1)
    return {"status": "ok", "rho_end": fine["rho_end"], "rho_err": ex.error, "rho_coarse": coarse["rho_end"],
            "elements": [coarse["elements_powder"], fine["elements_powder"]],
            "elements_shell": fine["elements_shell"], "integrator": fine["integrator"],
            "ended_by": fine["ended_by"], "ended_by_coarse": coarse["ended_by"],
            "recompaction_rate": fine["recompaction_rate"], "rho_limit": fine["rho_limit"],
            "t_end": fine["t_end"], "theta_spread": fine["theta_max"] - fine["theta_min"],
            "reached_zero": fine["reached_zero"], "runs": 2, "steps": coarse["steps"] + fine["steps"],
            "fem_runtime_s": coarse["runtime_s"] + fine["runtime_s"]}


def fem_point(scene):
    """One point of a ``rho_end`` curve: :func:`rho_at_two_meshes` under each train."""
    return {train: rho_at_two_meshes(_train(scene, cycles)) for train, cycles in TRAINS.items()}


def fem_threshold(scene):
    """One point of Fig. 1: the FE's threshold at the scene's period (see the module docstring)."""
    import fem
    from lumped.threshold import least_amplitude, p_m0

    try:
        levels = [p.scene for p in _plans(scene)]  # coarse, fine; the integrator pinned
    except _errors() as err:
        return {train: _not_run(err) for train in TRAINS}
    start = p_m0(scene, rtol=1e-4)
    out = {}
    for train, cycles in sorted(TRAINS.items(), key=lambda kv: kv[1] is None):  # one pulse first
        count = {"runs": 0, "steps": 0, "fem_runtime_s": 0.0, "ends": {}}

        def reaches(p, base, count=count):
            r = fem.run(with_overrides(base, {"pulse.amplitude": p}), progress=False)
            count["runs"] += 1
            count["steps"] += int(r.steps)
            count["fem_runtime_s"] += float(r.runtime_s)
            count["ends"][r.ended_by] = count["ends"].get(r.ended_by, 0) + 1
            return bool(r.reached_zero)

        found, guess, step = [], start, FIRST_STEP
        try:
            for base in levels:
                b = _train(base, cycles)
                p = least_amplitude(lambda p, b=b: reaches(p, b), guess, rtol=THRESHOLD_RTOL, step=step)
                found.append(p)
                guess, step = p, NEXT_STEP
        except _errors() as err:
            out[train] = {**_not_run(err), **count}
            continue
        start = found[0]
        out[train] = {"status": "ok", "p_m0": found[1], "p_m0_err": abs(found[1] - found[0]) + found[1]
                      * THRESHOLD_RTOL, "p_m0_coarse": found[0], "elements": [lv.fem.elements_powder for lv in
                                                                                 levels], **count}
    return out


fem_point.sources = fem_threshold.sources = ("fem", "lumped", "base", __name__, "comparisons.fem_view")


def lumped_point(prepared, scene, rtols=(1e-10, 1e-8)):
    """The lumped model at a point: ``(rho_end, error, cruder value, ended_by)``: the value at the
    first tolerance of ``rtols``, its error the change at the second (``prepared``: ``{rtol:
    lumped.solver.Prepared}`` of the point's scene, made as needed)."""
    from lumped.solver import Prepared

    res = []
    for rtol in rtols:
        if rtol not in prepared:
            prepared[rtol] = Prepared(scene, rtol=rtol)
        res.append(prepared[rtol].result(scene.pulse.load()))
    return res[0].rho_end, abs(res[0].rho_end - res[1].rho_end), res[1].rho_end, res[0].ended_by


def lumped_threshold(scene, rtols=(1e-10, 1e-8), guess=None):
    """The lumped ``p_m0`` at the scene's period: ``(value, error, cruder value)`` as
    :func:`lumped_point` (the bisection to 1e-6, well below the change)."""
    from lumped.solver import Prepared
    from lumped.threshold import p_m0

    vals = [p_m0(scene, rtol=1e-6, guess=guess, prepared=Prepared(scene, rtol=r)) for r in rtols]
    return vals[0], abs(vals[0] - vals[1]) + vals[0] * 1e-6, vals[1]
