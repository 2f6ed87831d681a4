"""The work-precision study (``python -m comparisons work-precision --out DIR``): error against run time.

For each scene (a short pulse, the default scene, a long pulse): the lumped solver over its
tolerance ``rtol``; the FE explicit over the mesh (element counts x2 per level, the step follows
the stable limit); the FE implicit over the time step (``fem.dt`` /2 per level, with the mesh
refined alongside so that the step is the error's cause and not a floor); and the FE in the stiff
limit (``elastic_scale`` 10 and 100, explicit over the mesh) on the default scene.

References, established by convergence (each with its own estimated error, on the plot): the
lumped model at ``rtol = 1e-13`` (its error: the change from ``rtol = 1e-12``); the FE by
Richardson extrapolation (:func:`fem.refine.richardson`) of the three finest levels of the
sequence with the smaller estimated error (explicit or implicit), the same reference for both
FE integrators of a scene. The stiff runs have their own reference (the stiff FE converges to
another limit; its distance from the lumped model is reported). Run time: the FE's own
``runtime_s``, the lumped solver's best of three (warm). The steps: the cases (:data:`SCENES`,
:data:`FULL`, :data:`QUICK`), the series (:func:`work_precision`), then the table and report
(:mod:`comparisons.work_precision.report`, its measures :mod:`comparisons.work_precision.measures`, its
plot :mod:`comparisons.work_precision.plots`).
"""
import math
import time

from base.progress import progress_bar

from ..fem_view import warm_fem
from .measures import RTOL_REF, crossover, reference, winners

US = 1e-6
#: the short pulse is a single hump: under the endless 5 us train the FE ratchets on to its time cap
#: where the lumped model rests (see the validity map), which is no end to converge to
SCENES = {"short": {"pulse.period": 5 * US, "pulse.cycles": 1}, "default": {},
          "long": {"pulse.period": 500 * US}}
RTOLS = (1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12)
#: (explicit element counts, implicit (elements, steps per period)) per scene; the implicit steps
#: reach T/1600, beyond the equal-error step "auto" takes when it picks the implicit integrator
#: (fem.auto)
FULL = {"short": ((25, 50, 100, 200), ((25, 50), (50, 100), (100, 200), (200, 400))),
        "default": ((25, 50, 100, 200), ((25, 50), (50, 100), (100, 200), (200, 400), (200, 800),
                                         (200, 1600))),
        "long": ((25, 50, 100), ((25, 50), (50, 100), (100, 200), (200, 400), (100, 800), (100, 1600)))}
QUICK = {"default": ((10, 20, 40), ((10, 50), (20, 100), (40, 200)))}
STIFF = (10.0, 100.0)
STIFF_ELEMENTS = {False: (25, 50, 100), True: (10, 20, 40)}


def _scene(name, base, over):
    from lumped.scene import with_overrides

    return with_overrides(base, over)


def lumped_series(scene, rtols=RTOLS, repeats=3):
    from lumped.solver import solve

    solve(scene)  # load the compiled kernels
    rows = []
    ref = solve(scene, rtol=RTOL_REF).rho_end
    ref_prev = solve(scene, rtol=RTOL_REF * 10).rho_end
    for rt in rtols:
        best = math.inf
        for _ in range(repeats):
            t0 = time.perf_counter()
            r = solve(scene, rtol=rt)
            best = min(best, time.perf_counter() - t0)
        rows.append({"model": "lumped", "knob": "rtol", "value": rt, "rho_end": r.rho_end, "runtime_s": best,
                     "steps": int(len(r.t)), "ended_by": r.ended_by})
    return rows, ref, abs(ref - ref_prev)


def fem_series(scene, elements, implicit=None, scale=None, bar=None):
    """FE runs over the mesh (``implicit=None``: explicit) or over (elements, steps per period)."""
    import fem
    from lumped.scene import with_overrides

    from ..fem_view import fem_row

    rows = []
    seq = elements if implicit is None else implicit
    for item in seq:
        elements_powder, steps = (item, None) if implicit is None else item
        over = {"fem.elements_powder": elements_powder,
                "fem.integrator": "explicit" if implicit is None else "implicit"}
        if steps is not None:
            over["fem.dt"] = scene.pulse.period / steps
        if scale is not None:
            over["fem.elastic_scale"] = scale
        s = with_overrides(scene, over)
        if bar is not None:
            bar.set_postfix_str(f"{over['fem.integrator']} {elements_powder} el."
                                + (f" T/{steps}" if steps else ""))
        r = fem.run(s)
        row = fem_row(r, s)
        name = ("fem-explicit" if implicit is None else "fem-implicit") + (f"-stiff{scale:g}" if scale
                                                                           else "")
        rows.append({"model": name, "knob": "elements" if implicit is None else "dt",
                     "value": elements_powder if implicit is None else s.fem.dt,
                     "elements_powder": elements_powder,
                     "dt": s.fem.dt, "rho_end": row["rho_end"], "runtime_s": row["runtime_s"],
                     "steps": row["steps"], "ended_by": row["ended_by"], "integrator": row["integrator"]})
        if bar is not None:
            bar.update()
    return rows


def auto_choice(scene):
    """The integrator ``fem.integrator = "auto"`` picks for the scene (its run plan's)."""
    import fem

    return fem.prepare(scene, max_steps=math.inf, max_work=math.inf).integrator


def work_precision(base, scenes, quick=False, progress=False):

    from fem.model import build_model

    warm_fem(base)
    plan = QUICK if quick else FULL
    total = sum(len(plan[n][0]) + len(plan[n][1]) for n in scenes) + len(STIFF) * len(STIFF_ELEMENTS[quick])
    bar = progress_bar(total=total, desc="FE runs", unit="run", enabled=progress)
    out = {}
    for name in scenes:
        scene = _scene(name, base, SCENES[name])
        lrows, lref, lerr = lumped_series(scene)
        for r in lrows:
            r["error"] = abs(r["rho_end"] - lref) / lref
        expl = fem_series(scene, plan[name][0], bar=bar)
        impl = fem_series(scene, None, implicit=plan[name][1], bar=bar)
        ref, err, which = reference(expl, impl)
        for r in expl + impl:
            r["error"] = abs(r["rho_end"] - ref) / ref
        m = build_model(scene)
        out[name] = {"scene": scene, "lumped": lrows, "lumped_ref": lref, "lumped_ref_err": lerr / lref,
                     "explicit": expl, "implicit": impl, "fem_ref": ref, "fem_ref_err": err / ref,
                     "fem_ref_from": which, "T_over_transit": scene.pulse.period / m.transit_time(),
                     "auto": auto_choice(scene), "crossover": crossover(expl, impl),
                     "winners": winners(expl, impl)}
    stiff = {}
    if "default" in out:
        scene = out["default"]["scene"]
        for sc in STIFF:
            rows = fem_series(scene, STIFF_ELEMENTS[quick], scale=sc, bar=bar)
            ref, err, which = reference(rows)
            for r in rows:
                r["error"] = abs(r["rho_end"] - ref) / ref
            stiff[sc] = {"rows": rows, "ref": ref, "ref_err": err / ref, "from": which}
    bar.close()
    return out, stiff
