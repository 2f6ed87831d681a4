"""The work-precision study (``python -m comparisons work-precision --out DIR``): error against run time.

For each scene (a short pulse, the default scene, a long pulse): the lumped solver over its
tolerance ``rtol``; the FE explicit over the mesh (element counts x2 per level, the step follows
the stable limit); the FE implicit over the time step (``fem.dt`` /2 per level, with the mesh
refined alongside so that the step is the error's cause and not a floor); and the FE in the stiff
limit (``elastic_scale`` 10 and 100, explicit over the mesh) on the default scene.

The end rule is tightened with the mesh (:func:`rest_tol`: ``fem.rest_tol`` 1e-4 on a series'
coarsest mesh, divided by 4 per halving of the elements): at the scene's own 1e-4 a run ends once
a window's gain falls below it, and what the later pulses would still add (measured: 6e-5 of
``rho_end`` on the default scene at 200-400 elements) is an error of the end rule that no mesh
removes, a floor the series would hit instead of converging.

References, established by convergence: the lumped model at ``rtol = 1e-13`` (its error: the change
from ``rtol = 1e-12``); the FE by runs beyond those plotted (:func:`reference_runs`:
:data:`REFERENCE_LEVELS` explicit meshes refined by 2 past the finest plotted, the end rule
tightened with them), Richardson extrapolation (:func:`fem.refine.richardson`) of the finest
plotted level and these, the same reference for both FE integrators of a scene: no plotted run is
its own reference. The stiff runs have their own references the same way (the stiff FE converges
to another limit; its distance from the lumped model is reported). Run time: the FE's own
``runtime_s`` (compiled code, warm: :func:`comparisons.fem_view.warm_fem` first), the lumped
solver's best of three (warm). The steps: the cases (:data:`SCENES`,
:data:`FULL`, :data:`QUICK`), the series (:func:`work_precision`), then the table and report
(:mod:`comparisons.work_precision.report`, its measures :mod:`comparisons.work_precision.measures`, its
plot :mod:`comparisons.work_precision.plots`).
"""
import math
import time
from collections.abc import Sequence

from base.progress import progress_bar
from lumped.scene import Scene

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
#: The end rule's ``fem.rest_tol`` on a series' coarsest mesh (the FE's default) and the power of
#: the refinement it is divided by (:func:`rest_tol`): 2, at least the observed orders of the mesh
#: error (1-3), so that the end rule's share falls at least as fast as the mesh's.
REST_TOL, REST_TOL_POWER = 1e-4, 2.0
#: Explicit meshes refined by 2 past a series' finest plotted one that make its reference (full
#: study, ``--quick``).
REFERENCE_LEVELS = {False: 2, True: 1}


def rest_tol(elements, coarsest):
    """The end rule's tolerance of a run on ``elements`` powder elements in a series whose coarsest
    mesh has ``coarsest``: :data:`REST_TOL` there, divided by ``2^REST_TOL_POWER`` per halving."""
    return REST_TOL * (coarsest / elements) ** REST_TOL_POWER


def _scene(name, base, over):
    from lumped.scene import with_overrides

    return with_overrides(base, over)


def lumped_series(scene, rtols=RTOLS, repeats=3):
    from lumped.solver import solve

    from ..crosscheck.study import warm_lumped

    warm_lumped(scene)  # load the compiled kernel: the runs timed are the compiled model's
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


def fem_series(scene, elements, implicit=None, scale=None, bar=None, coarsest=None, name=None):
    """FE runs over the mesh (``implicit=None``: explicit) or over (elements, steps per period),
    the end rule tightened with the mesh (:func:`rest_tol`, from ``coarsest`` powder elements,
    default the series' first); ``name``: the rows' model (default by integrator and scale)."""
    import fem
    from lumped.scene import with_overrides

    from ..fem_view import fem_row

    rows = []
    seq = elements if implicit is None else implicit
    if coarsest is None and seq:  # (an empty series: no runs)
        coarsest = seq[0] if implicit is None else seq[0][0]
    for item in seq:
        elements_powder, steps = (item, None) if implicit is None else item
        over = {"fem.elements_powder": elements_powder,
                "fem.integrator": "explicit" if implicit is None else "implicit",
                "fem.rest_tol": rest_tol(elements_powder, coarsest)}
        if steps is not None:
            over["fem.dt"] = scene.pulse.period / steps
        if scale is not None:
            over["fem.elastic_scale"] = scale
        s = with_overrides(scene, over)
        if bar is not None:
            bar.set_postfix_str(f"{over['fem.integrator']} {elements_powder} el."
                                + (f" T/{steps}" if steps else ""))
        plan = fem.prepare(s)  # the implicit step as run (a trace's rise may shorten fem.dt: fem.auto)
        r = fem.run(plan)
        row = fem_row(r, plan)
        model = name or (("fem-explicit" if implicit is None else "fem-implicit")
                         + (f"-stiff{scale:g}" if scale else ""))
        rows.append({"model": model, "knob": "elements" if implicit is None else "dt",
                     "value": elements_powder if implicit is None else row["dt"],
                     "elements_powder": elements_powder, "rest_tol": s.fem.rest_tol,
                     "dt": row["dt"], "rho_end": row["rho_end"], "runtime_s": row["runtime_s"],
                     "steps": row["steps"], "ended_by": row["ended_by"], "integrator": row["integrator"]})
        if bar is not None:
            bar.update()
    return rows


def reference_runs(scene, plotted, scale=None, bar=None, levels=REFERENCE_LEVELS[False]):
    """The explicit runs past the finest of ``plotted`` (explicit element counts, coarsest first):
    ``levels`` meshes refined by 2, the end rule tightened on with them (:func:`rest_tol` from the
    series' coarsest); their rows' model is ``"fem-reference"`` (``-stiff<scale>``)."""
    finest = plotted[-1]
    elements = [finest * 2 ** (k + 1) for k in range(levels)]
    return fem_series(scene, elements, scale=scale, bar=bar, coarsest=plotted[0],
                      name="fem-reference" + (f"-stiff{scale:g}" if scale else ""))


def fem_reference(finest_row, ref_rows):
    """``(value, error, which)``: the FE reference from the finest plotted explicit run and the runs
    past it (:func:`reference_runs`), by :func:`comparisons.work_precision.measures.reference`."""
    value, err, which = reference([finest_row, *ref_rows])
    meshes = ", ".join(str(r["elements_powder"]) for r in ref_rows)
    return value, err, (f"{which}: {finest_row['elements_powder']} el. (plotted) and {meshes} el. "
                        "(not plotted)")


def auto_choice(scene):
    """The integrator ``fem.integrator = "auto"`` picks for the scene (its run plan's)."""
    import fem

    return fem.prepare(scene, max_steps=math.inf, max_work=math.inf).integrator


#: The name of a scene given by its file (``--scene``): run on the default scene's levels.
OWN = "scene"


def work_precision(base: Scene, scenes: Sequence[str], quick: bool = False,
                   progress: bool = False) -> tuple[dict, dict]:
    """Error against run time: the lumped solver over its ``rtol``, both FE integrators over the
    mesh and the step, each error against a reference beyond the runs it measures (see the module).

    Parameters
    ----------
    base : lumped.scene.Scene
        The scene the series are run on (as validated by ``fem.load_scene``: its ``[fem]`` too).
    scenes : sequence of str
        Names of :data:`SCENES` (``"short"``, ``"default"``, ``"long"``: ``base`` with their
        pulse), or :data:`OWN` (``"scene"``): ``base`` itself, any pulse shape, on the default
        scene's levels.
    quick : bool
        The coarse levels of :data:`QUICK` (explicit 10, 20, 40 powder elements) instead of
        :data:`FULL`.
    progress : bool
        A progress bar over the FE runs.

    Returns
    -------
    (dict, dict)
        Per scene name, its series (``"lumped"``, ``"explicit"``, ``"implicit"``,
        ``"reference_runs"``: rows with ``rho_end``, ``runtime_s`` (warm), ``steps`` and
        ``error``; ``"fem_ref"`` and how it was made, ``"crossover"``, ``"winners"``); and the
        stiff series of ``"default"`` by elastic scale (empty without it).

    Examples
    --------
    The short pulse (one hump of 5 us) on the quick levels: the explicit FE's error falls with the
    mesh against a reference from a finer mesh it does not plot:

    >>> import fem
    >>> from comparisons.work_precision import work_precision
    >>> base = fem.load_scene("scenes/default.toml", {"pulse.period": 5e-6, "pulse.cycles": 1})
    >>> out, stiff = work_precision(base, ["scene"], quick=True)
    >>> [f"{r['error']:.1e}" for r in out["scene"]["explicit"]], stiff
    (['6.8e-04', '1.3e-04', '2.3e-05'], {})
    """
    from fem.model import build_model

    warm_fem(base)
    plan = QUICK if quick else FULL
    plans = {n: plan["default" if n == OWN else n] for n in scenes}
    levels = REFERENCE_LEVELS[quick]
    total = sum(len(plans[n][0]) + len(plans[n][1]) + levels for n in scenes)
    total += len(STIFF) * (len(STIFF_ELEMENTS[quick]) + levels) * ("default" in scenes)
    bar = progress_bar(total=total, desc="FE runs", unit="run", enabled=progress)
    out = {}
    for name in scenes:
        scene = base if name == OWN else _scene(name, base, SCENES[name])
        lrows, lref, lerr = lumped_series(scene)
        for r in lrows:
            r["error"] = abs(r["rho_end"] - lref) / lref
        expl = fem_series(scene, plans[name][0], bar=bar)
        impl = fem_series(scene, None, implicit=plans[name][1], bar=bar)
        refs = reference_runs(scene, plans[name][0], bar=bar, levels=levels)
        ref, err, which = fem_reference(expl[-1], refs)
        for r in expl + impl + refs:
            r["error"] = abs(r["rho_end"] - ref) / ref
        m = build_model(scene)
        out[name] = {"scene": scene, "lumped": lrows, "lumped_ref": lref, "lumped_ref_err": lerr / lref,
                     "explicit": expl, "implicit": impl, "reference_runs": refs, "fem_ref": ref,
                     "fem_ref_err": err / ref,
                     "fem_ref_from": which, "T_over_transit": scene.pulse.period / m.transit_time(),
                     "auto": auto_choice(scene), "crossover": crossover(expl, impl),
                     "winners": winners(expl, impl)}
    stiff = {}
    if "default" in out:
        scene = out["default"]["scene"]
        for sc in STIFF:
            rows = fem_series(scene, STIFF_ELEMENTS[quick], scale=sc, bar=bar)
            refs = reference_runs(scene, STIFF_ELEMENTS[quick], scale=sc, bar=bar, levels=levels)
            ref, err, which = fem_reference(rows[-1], refs)
            for r in rows + refs:
                r["error"] = abs(r["rho_end"] - ref) / ref
            stiff[sc] = {"rows": rows, "reference_runs": refs, "ref": ref, "ref_err": err / ref,
                         "from": which}
    bar.close()
    return out, stiff
