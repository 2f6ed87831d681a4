"""The runs behind :mod:`comparisons.crosscheck.causes`: each model once per distinct scene, the FE as
ladders of refined meshes (:class:`Ladder`), the stiff limit searched over the elastic scale
(:class:`StiffLimit`).

The lumped model's end on an endless train may be creep (docs/model.md), which a field model cannot
follow; should the FE refuse a scene's endless train (:class:`TrainRefused`), both are then
compared on a finite train (:data:`CREEP_CYCLES` periods at most), and a note says so.
"""
import math
from dataclasses import dataclass

import numpy as np

from base.errors import InputError
from fem.cost import MAX_STEPS_OPTION, MAX_WORK_OPTION
from fem.cost import MAX_WORK as FEM_MAX_WORK
from lumped.scene import SceneError, scene_from_dict, with_overrides

from ..fem_view import fem_row

#: At most this many periods when the endless train is compared on a finite one.
CREEP_CYCLES = 5
#: The cross-check's limits of one FE run (``crosscheck --max-steps``, ``--max-work``; read by
#: :data:`fem.cost.MAX_STEPS_OPTION`, :data:`fem.cost.MAX_WORK_OPTION`). A run is judged by the work
#: it is expected to need, to the end its end rule is expected to reach (:mod:`fem.cost`): that
#: follows from the scene. The steps to the time cap are not limited by default: the cap lies far
#: beyond a run's end (30 periods for a train that comes to rest in a few), and the stiff limit's
#: runs multiply them by ``sqrt(fem.elastic_scale)``, so a limit on them refused in-domain scenes
#: (a thick shell, a thin layer, a long pulse) whose runs end by rest long before the cap.
MAX_STEPS = math.inf
MAX_WORK = FEM_MAX_WORK


class TrainRefused(InputError):
    """The FE refuses the scene's endless train (the message says why; bad input to the FE, caught by
    :func:`comparisons.crosscheck.causes.split`, which then compares a finite train)."""


@dataclass(frozen=True)
class Ladder:
    """The FE's ``rho_end`` of one scene at meshes refined by 2 (coarsest first), extrapolated.

    ``scene``: the scene (its own mesh settings); ``label``: what it is (``"train"``, ``"one pulse"``,
    ``"stiff limit"``); ``plans``: the :class:`fem.plan.RunPlan` per level (``fem.refine.refined_plans``);
    ``rows``: :func:`comparisons.fem_view.fem_row` per level run; ``results``: the
    :class:`fem.result.FemResult` per level run; ``extrapolation``: :class:`fem.refine.Extrapolation`."""

    scene: object
    label: str
    plans: tuple
    rows: tuple
    results: tuple
    extrapolation: object

    @property
    def value(self):
        return self.extrapolation.value

    @property
    def error(self):
        return self.extrapolation.error


@dataclass(frozen=True)
class StiffLimit:
    """The elastic scale of the stiff limit: ``scale`` (that of the stiff ladder); ``compared``: the
    two scales last compared on the coarsest mesh (None if none could be); ``change``: the relative
    change of ``rho_end`` between them; ``converged``: the ladder's scale and the next agree within
    ``tolerance`` (relative); ``why``: what stopped the search otherwise; ``search_runs``: the runs
    of the search on the coarsest mesh."""

    scale: float
    compared: tuple | None
    change: float
    converged: bool
    tolerance: float
    why: str = ""
    search_runs: int = 1

    def describe(self):
        if self.converged:
            return (f"Stiff limit at elastic scale {self.scale:g}: x{self.compared[1] / self.compared[0]:g} "
                    f"changes rho_end by {100 * self.change:.2g} % (within {100 * self.tolerance:.2g} %)")
        return (f"The stiff limit is not shown to be reached ({self.why}); the uniformity part is the value "
                f"at elastic scale {self.scale:g}, its error includes the last change "
                f"({100 * self.change:.2g} %).")


def lumped(scene):
    """The lumped model of ``scene``, solved once."""
    return timed_lumped(scene)[0]


def timed_lumped(scene):
    """``(lumped result, run time in s)``."""
    import time

    from lumped.solver import solve

    t0 = time.perf_counter()
    r = solve(scene)
    return r, time.perf_counter() - t0


def lumped_train(scene):
    """``(lumped result, scene compared, note or None, run time in s)``: the scene itself, or where its
    endless train ends by creep, a finite train of as many periods as the creep's last stop needs (at
    most :data:`CREEP_CYCLES`)."""
    lum, t = timed_lumped(scene)
    if lum.ended_by != "creep":
        return lum, scene, None, t
    n = int(min(CREEP_CYCLES, max(1, math.ceil(lum.t_end / scene.pulse.period))))
    crept = lum
    scene = with_overrides(scene, {"pulse.cycles": n})
    note = (f"The lumped model on the endless train ends by creep (rho_end {crept.rho_end:.1f} kg/m^3, the "
            "quasi-static limit of infinitely many periods), which a field model cannot follow: both models "
            f"are compared on a finite train of {n} period(s) (pulse.cycles = {n}).")
    lum, t = timed_lumped(scene)
    return lum, scene, note, t


def finite_train(scene, why):
    """``(scene, lumped result, note, run time in s)`` on a train of :data:`CREEP_CYCLES` periods, where
    the FE refuses the endless one, damped or not (``why``)."""
    n = CREEP_CYCLES
    what = pulse_words(scene.pulse)
    scene = with_overrides(scene, {"pulse.cycles": n})
    lum, t = timed_lumped(scene)
    return scene, lum, (f"The FE refuses {what} ({why}): both models are compared on a finite train of {n} "
                        f"periods (pulse.cycles = {n})."), t


def pulse_words(pulse):
    """The scene's pulse in a note's words: ``"the endless train"``, ``"the damped train"``, ..."""
    if pulse.shape == "sin2":
        if pulse.cycles is not None:
            return f"the train of {pulse.cycles} period(s)"
        if pulse.decrement == 1.0:
            return "the endless train"
        return f"the damped train (decrement {pulse.decrement:g})"
    return {"step": "the step", "table": "the pressure trace", "current": "the current trace"}[pulse.shape]


def one_pulse(scene):
    """``scene`` on the first hump of its pulse alone (:meth:`lumped.sections.Pulse.first_hump`:
    one period of ``sin2`` at its decrement, a trace cut at the end of its first hump), validated
    as any scene; ``scene`` itself where its pulse is its own first hump (:func:`is_one_pulse`)."""
    hump = scene.pulse.first_hump()
    if hump is scene.pulse:
        return scene
    raw = dict(scene.raw if scene.raw is not None else scene.to_dict())
    raw["pulse"] = hump.to_dict()
    return scene_from_dict(raw, source=scene.source, sections=scene.sections)


def is_one_pulse(scene):
    """Is the scene's pulse its own first hump (one period, a trace within its first hump, a
    step)? Then its train is its one pulse: no recompaction."""
    return scene.pulse.first_hump() is scene.pulse


def _run(plan, label, progress):
    import fem

    if progress is not None:
        progress(f"{label}, {plan.elements_powder} powder elements")
    r = fem.run(plan, progress=False)
    return r, fem_row(r, plan)


def limits(max_steps=None, max_work=None):
    """``(max_steps, max_work)`` of one FE run of the cross-check, each checked by the one number
    reader (None: :data:`MAX_STEPS`, :data:`MAX_WORK`; ``inf``: no limit)."""
    return (MAX_STEPS_OPTION(MAX_STEPS if max_steps is None else max_steps),
            MAX_WORK_OPTION(MAX_WORK if max_work is None else max_work))


def ladder_finest(scene, levels, finest=None):
    """``(finest, note)``: the powder elements of a ladder's finest level. ``finest`` if given, else
    the scene's own mesh (None), except where that is the automatic mesh and too coarse for
    ``levels`` levels refined by 2 (a thin layer's automatic mesh has a few elements; the coarsest
    level needs :data:`fem.refine.MIN_LEVEL_ELEMENTS`): then the least that is, with a note saying
    so (never beyond :data:`fem.mesh.N_POWDER`, a thick layer's). A mesh set in the scene
    (``fem.elements_powder``) is kept, and refused as before where too coarse
    (:func:`fem.refine.check_levels`)."""
    from fem.mesh import N_POWDER
    from fem.model import element_counts
    from fem.refine import MIN_LEVEL_ELEMENTS

    if finest is not None or scene.fem.elements_powder is not None:
        return finest, None
    own, need = element_counts(scene)[0], MIN_LEVEL_ELEMENTS * 2 ** (levels - 1)
    if own >= need or need > N_POWDER:  # beyond a thick layer's automatic mesh: refused as before
        return None, None
    return need, (f"The scene's automatic mesh has {own} powder elements, fewer than {levels} levels refined "
                  f"by 2 need: the finest level has {need} (fem.elements_powder).")


def plans_of(scene, levels, lumped, finest=None, max_steps=None, max_work=None):
    """The run plans of ``levels`` meshes refined by 2, the finest with ``finest`` powder elements or
    the scene's own mesh (:func:`fem.refine.refined_plans`; the lumped result passed in; a level
    estimated above the limits of :func:`limits` refused, naming the options that raise them).
    Raises :class:`TrainRefused` when the FE refuses an endless train."""
    from fem.refine import refined_plans

    max_steps, max_work = limits(max_steps, max_work)
    top = scene if finest is None else with_overrides(scene, {"fem.elements_powder": int(finest)})
    try:
        return refined_plans(top, levels, finest=True, lumped=lumped, command="crosscheck",
                             max_steps=max_steps, max_work=max_work)
    except SceneError as err:  # the scene was validated: the FE's refusal of an endless train
        if scene.pulse.shape == "sin2" and scene.pulse.cycles is None:
            raise TrainRefused(str(err)) from None
        raise


def ladder(plans, label, progress=None, upto=None, first=None):
    """Run the plans (coarsest first): all of them, or (``upto``: a tolerance, kg/m^3) from the coarsest
    until the extrapolation's error is within it (at least two levels); ``first``: the coarsest
    level's ``(result, row)`` when already run."""
    from fem.refine import richardson

    rows, results = ([first[1]], [first[0]]) if first is not None else ([], [])
    for plan in plans[len(rows):]:
        r, row = _run(plan, label, progress)
        results.append(r)
        rows.append(row)
        if upto is not None and len(rows) >= 2 and richardson([x["rho_end"] for x in rows]).error <= upto:
            break
    return Ladder(plans[-1].scene, label, tuple(plans), tuple(rows), tuple(results),
                  richardson([x["rho_end"] for x in rows]))


def stiff_ladder(one, lum_one, tol, scales, progress=None, max_steps=None, max_work=None):
    """The stiff limit of the one-pulse ladder ``one``: on its coarsest mesh, the elastic scale raised
    along ``scales`` until the next one changes ``rho_end`` by at most ``tol`` (kg/m^3), then that
    scale's ladder over the levels its error ``tol`` needs (at least two). The integrator and the
    implicit step are those of the elastic runs, so that only the moduli differ. A scale is tried
    only where its whole ladder is within the limits (:func:`limits`: the finer levels cost the
    most); the search ends at the last scale that is. Returns ``(Ladder, StiffLimit)``."""
    import fem
    from fem.refine import refined

    max_steps, max_work = limits(max_steps, max_work)
    top = one.plans[-1]
    same = {"fem.integrator": top.integrator, **({"fem.dt": top.dt} if top.dt is not None else {})}
    L1 = lum_one.rho_end
    levels = len(one.plans)
    factor = 2.0 ** -(levels - 1)  # the coarsest level's element size, as refined_plans makes it

    def stiffer(scale):
        return with_overrides(top.scene, {"fem.elastic_scale": scale, **same})

    def coarse(scale):
        """The coarsest level run at ``scale`` and the plans of its finer levels (planned first:
        a scale whose ladder the limits refuse is refused before it runs)."""
        finer = (list(plans_of(stiffer(scale), levels - 1, lum_one, max_steps=max_steps, max_work=max_work))
                 if levels > 1 else [])
        dt = top.dt / factor if top.dt is not None else None  # the step grows with the elements
        plan = fem.prepare(refined(stiffer(scale), factor, top.integrator, dt), lumped=lum_one,
                           command="crosscheck", max_steps=max_steps, max_work=max_work)
        return (*_run(plan, f"stiff limit x{scale:g}", progress), plan, finer)

    k, base, runs = 0, coarse(scales[0]), 1
    compared, change, why = None, math.nan, ""
    while k + 1 < len(scales):
        try:
            nxt = coarse(scales[k + 1])
        except InputError as err:  # the FE's estimate refuses the stiffer run or its ladder
            why = f"the run at elastic scale {scales[k + 1]:g} is refused ({err})"
            break
        runs += 1
        change, compared = abs(nxt[1]["rho_end"] - base[1]["rho_end"]) / L1, (scales[k], scales[k + 1])
        if change * L1 <= tol:
            break
        base, k = nxt, k + 1
    else:
        why = f"no elastic scale beyond {scales[k]:g} is allowed"
    converged = compared is not None and compared[0] == scales[k] and change * L1 <= tol
    if not converged and not why:
        why = f"x{compared[1] / compared[0]:g} still changes rho_end by {100 * change:.2g} %"
    change = change if math.isfinite(change) else 0.0
    limit = StiffLimit(scales[k], compared, change, converged, tol / L1, why, runs)
    # the coarsest level is the search's run; the finer ones are the levels of the scale's own study
    plans = [base[2]] + base[3]
    return ladder(plans, "stiff limit", progress, upto=tol, first=base[:2]), limit


def gain_per_period(result, T):
    """The relative gain of the unloaded density over the last period of a run's history."""
    t = np.asarray(result.history["t"])
    rho = np.asarray(result.history["rho_unloaded"])
    if t[-1] - t[0] < T:
        return math.nan
    before = np.interp(t[-1] - T, t, rho)
    return float((rho[-1] - before) / rho[-1])


def unrest_note(train, scene):
    """A note when the FE under the train had not come to rest (finest mesh), else None: it ended as
    ``recompacting`` (the endless undamped train, with its measured rate, docs/fem.md "End of a
    run") or by the time cap (any pulse but a finite ``sin2`` train: a damped train and a trace
    must come to rest, their humps die away)."""
    r = train.results[-1]
    pulse = scene.pulse
    if r.ended_by in ("rest", "zero_porosity") or (pulse.shape == "sin2" and pulse.cycles is not None):
        return None
    T, what = pulse.period, pulse_words(pulse)
    if r.ended_by == "recompacting":
        limit = ("" if r.rho_limit is None else
                 f"; its gains, extrapolated, would level off at {r.rho_limit:.1f} kg/m^3")
        return (f"The FE under {what} keeps recompacting: it ended after {r.t_end / T:.0f} "
                f"periods still gaining {100 * r.recompaction_rate:.2g} % per period{limit}. The "
                "recompaction part is the value measured at that end, not a converged rest.")
    rate = gain_per_period(r, T)
    return (f"The FE under {what} had not come to rest after {r.t_end / T:.0f} periods "
            f"({r.ended_by}): the unloaded density still gained {100 * rate:.2g} % in the last period, so "
            "the recompaction part is the value measured there, not a converged rest.")
