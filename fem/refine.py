"""Refinement study of ``rho_end`` (docs/fem.md, "Time integration": measure how ``rho_end`` converges,
report the observed order and an extrapolated value; with the viscosity of
:func:`fem.elements.bulk_viscosity` the mesh error of the default scene is at the 1e-4 level and
need not show a clean order).

:func:`refined_plans` gives the run plans of a study's levels, element sizes (and, implicit, the
step) halved per level: the one definition of refinement levels, used by ``fem refine``
(:func:`refinement_study`: the values, the observed order and the Richardson extrapolation of
:func:`richardson`) and by the comparisons (cross-check, validity map, work-precision).
"""
import math
from collections.abc import Sequence
from dataclasses import dataclass
from itertools import pairwise
from typing import Any

from base.checks import Number
from base.errors import InputError
from lumped.scene import Scene
from lumped.solver import LumpedResult

from .cost import MAX_MEMORY, MAX_STEPS, MAX_WORK, check, check_limits, check_memory
from .model import element_counts
from .plan import RunPlan, prepare
from .scene_run import run
from .settings import fem_scene, with_settings


@dataclass(frozen=True)
class Extrapolation:
    """Richardson extrapolation of a sequence refined by a constant ``ratio`` (finest last).

    ``value``: the extrapolated value; ``error``: its estimated error; ``order``: the observed
    order (None if not measurable); ``kind``: ``"richardson"`` (observed order from the last
    three values), ``"assumed_order"`` (two values, ``order`` given), ``"non_monotone"``
    (differences of alternating sign or an order <= 0: no extrapolation, the finest value with the
    largest of the last differences as its error) or ``"single"`` (one value, error unknown: nan).
    """

    value: float
    error: float
    order: float | None
    kind: str


def richardson(values: Sequence[float], ratio: float = 2.0, order: float | None = None) -> Extrapolation:
    """Extrapolate ``values`` (a sequence refined by ``ratio`` per level, finest last).

    Three or more values: the observed order ``p = log((b - a) / (c - b)) / log(ratio)`` of the
    last three ``a, b, c`` and ``c + (c - b) / (ratio^p - 1)``; two values (or ``order`` given):
    that order. The estimated error is the size of the correction ``|value - c|`` (for the
    extrapolated value a conservative bound: it is the estimated error of the finest value,
    of which the extrapolation removes the leading term).
    """
    v = [float(x) for x in values]
    if not v:
        raise ValueError("richardson: no values")
    if len(v) == 1:
        return Extrapolation(v[0], math.nan, order, "single")
    c, b = v[-1], v[-2]
    if order is None and len(v) >= 3:
        a = v[-3]
        d1, d2 = b - a, c - b
        if d2 == 0.0:  # converged to round-off (or the two finest agree by chance)
            return Extrapolation(c, abs(d1) if d1 != 0.0 else 0.0, None,
                                 "non_monotone" if d1 else "richardson")
        if d1 * d2 > 0:
            p = math.log(d1 / d2) / math.log(ratio)
            if p > 0:
                corr = d2 / (ratio ** p - 1.0)
                return Extrapolation(c + corr, abs(corr), p, "richardson")
            return Extrapolation(c, max(abs(d1), abs(d2)), p, "non_monotone")
        return Extrapolation(c, max(abs(d1), abs(d2)), None, "non_monotone")
    p = 1.0 if order is None else float(order)
    corr = (c - b) / (ratio ** p - 1.0)
    return Extrapolation(c + corr, abs(corr), p, "assumed_order")


def refined(scene: Scene, factor: float, integrator: str | None = None, dt: float | None = None) -> Scene:
    """``scene`` with its element sizes divided by ``factor`` (a power of two; below 1 coarser):
    element counts the scene sets multiplied by it (rounded down), ``fem.refinement`` (the
    automatic sizes) multiplied by it; ``integrator`` pinned and, implicit, the step ``dt``, if
    given."""
    scene = fem_scene(scene)
    fs = scene.fem
    changes = {"refinement": fs.refinement * factor}
    for key in ("elements_powder", "elements_shell"):
        n = getattr(fs, key)
        if n is not None:
            changes[key] = max(1, math.floor(n * factor + 1e-9))
    if integrator is not None:
        changes["integrator"] = integrator
    if dt is not None:
        changes["dt"] = dt
    return with_settings(scene, **changes)


#: Fewest powder elements a level of a refinement study may have.
MIN_LEVEL_ELEMENTS = 2
#: The powder element-count ratio of successive levels that counts as "refined by 2": 2 within the
#: rounding to whole elements (5 -> 2 or 3, 25 -> 12 are; a mesh held at its fewest elements is not).
LEVEL_RATIO = (1.5, 2.5)


#: The levels of a refinement study (``fem refine --levels``, :func:`refinement_study`, the
#: comparisons' ``--levels``): each doubles the elements (the memory estimate refuses the fine
#: levels of a long ladder first); 50 levels would be 1e15 times the mesh.
LEVELS = Number("levels", 1, 50, integer=True)


def check_levels(scene, levels, *, finest=False, command="fem refine"):
    """Refuse (:class:`base.errors.InputError`) a study of ``levels`` meshes refined by 2 that the
    mesh cannot support, from the element counts alone (nothing is built or solved): a coarsest
    level below :data:`MIN_LEVEL_ELEMENTS` powder elements, or successive levels whose powder element
    counts do not double (:data:`LEVEL_RATIO`), so that a report's "refined by 2" is what ran (the
    shell follows the automatic mesh, at least one element: the reports list its counts). Returns
    the counts ``[(powder, shell), ...]``, coarsest first."""
    levels = LEVELS.read(levels, f"{command}: --levels")
    top = levels - 1 if finest else 0
    elements_powder = element_counts(scene)[0]
    if elements_powder * 2.0 ** -top < MIN_LEVEL_ELEMENTS:
        raise InputError(f"{command}: {levels} levels refined by 2 with the finest at {elements_powder} "
                         f"powder elements would leave the coarsest with {elements_powder * 2.0 ** -top:.3g} "
                         f"(fewer than {MIN_LEVEL_ELEMENTS}); use fewer levels or a finer mesh")
    counts = [element_counts(refined(scene, 2.0 ** (k - top))) for k in range(levels)]
    lo, hi = LEVEL_RATIO
    for k, (a, b) in enumerate(pairwise(counts)):
        if not lo <= b[0] / a[0] <= hi:
            raise InputError(f"{command}: the powder mesh cannot be refined by 2 from level {k + 1} to "
                             f"{k + 2} "
                             f"({a[0]} -> {b[0]} powder elements; levels: "
                             + ", ".join(f"{p}+{s}" for p, s in counts)
                             + "); use fewer levels or a finer mesh (fem.elements_powder)")
    return counts


def refined_plans(scene: Scene, levels: int, *, finest: bool = False, lumped: LumpedResult | None = None,
                  max_steps: float = MAX_STEPS, max_memory: float = MAX_MEMORY,
                  max_work: float = MAX_WORK, command: str = "fem refine") -> list[RunPlan]:
    """The :class:`fem.plan.RunPlan` of ``levels`` meshes refined by 2 per level, coarsest first
    (the one definition of a refinement study's levels: ``fem refine`` and the comparisons).

    The scene's own mesh is the coarsest level (``finest=False``, ``fem refine``) or the finest
    (``finest=True``, the cross-check). Element sizes halve from level to level (:func:`refined`);
    the integrator is the one the scene's own plan uses, pinned (``"auto"`` could pick another on
    another mesh); implicit, the step halves with the elements. The lumped model is solved once
    (or given, ``lumped``) for all levels. Every level is prepared, and so estimated, before any
    runs: a level above the limits (``max_steps`` steps, ``max_memory`` bytes, ``max_work``
    element-steps; the study's total work too), or with fewer than :data:`MIN_LEVEL_ELEMENTS`
    powder elements, or levels that do not double the elements (:func:`check_levels`), refuses
    the study (:class:`base.errors.InputError`)."""
    levels = LEVELS.read(levels, f"{command}: --levels")
    max_steps, max_memory, max_work = check_limits(max_steps, max_memory, max_work)
    scene = fem_scene(scene)
    top = levels - 1 if finest else 0
    for f in (2.0 ** (k - top) for k in range(levels)):  # the finest are the largest: refuse by count first
        s = refined(scene, f)
        check_memory(sum(element_counts(s)), max_memory, s, f"{command} (level of {f:g} x the scene's mesh)")
    check_levels(scene, levels, finest=finest, command=command)
    base = prepare(scene, lumped=lumped, max_steps=math.inf, max_memory=max_memory, max_work=math.inf,
                   command=command)
    lumped = base.lumped
    factors = [2.0 ** (k - top) for k in range(levels)]
    plans = []
    for f in factors:
        if f == 1.0:
            plans.append(base)
            continue
        dt = base.dt / f if base.integrator == "implicit" and base.dt is not None else None
        plans.append(prepare(refined(scene, f, base.integrator, dt), lumped=lumped, max_steps=math.inf,
                             max_memory=max_memory, max_work=math.inf, command=command))
    for k, plan in enumerate(plans):
        check(plan.estimate, max_steps, max_memory, plan.scene,
              f"{command} (level {k + 1} of {levels}, {plan.elements_powder} powder elements)", max_work)
    total = sum(p.estimate.work for p in plans)
    if total > max_work:
        raise InputError(f"{command} refused: {levels} levels need ~{total:.3g} element-steps of work in "
                         f"all (the finest: {plans[-1].estimate.describe()}): more than --max-work "
                         f"{max_work:.3g}; use fewer levels or a coarser mesh, or raise the limit")
    return plans


def refinement_study(scene: Scene, levels: int = 3, progress: bool = False, max_steps: float = MAX_STEPS,
                     max_memory: float = MAX_MEMORY, max_work: float = MAX_WORK) -> dict:
    """``fem refine``: the scene's mesh and ``levels - 1`` refinements by 2 (:func:`refined_plans`),
    each run to its end; ``rho_end`` per level, the observed order and the Richardson
    extrapolation of the last three.

    Parameters
    ----------
    scene : Scene
        A validated scene; its mesh is the coarsest level.
    levels : int
        Meshes, each refined by 2 (at least 3 for an order and an extrapolation).
    progress : bool
        Progress bars on stderr.
    max_steps, max_memory, max_work : float
        The limits of each run (:func:`fem.prepare`), checked for all levels before the first runs.

    Returns
    -------
    dict
        ``levels`` (one row per mesh: ``elements_powder``, ``rho_end``, ``ended_by``, ``steps`` ...),
        ``order`` (observed), ``rho_extrapolated`` and ``rho_error`` (kg/m^3; ``None`` without a
        Richardson extrapolation).

    Examples
    --------
    >>> import fem
    >>> scene = fem.load_scene("scenes/default.toml", {"fem.elements_powder": 8, "fem.elements_shell": 2})
    >>> study = fem.refinement_study(scene, levels=3)
    >>> [row["elements_powder"] for row in study["levels"]]
    [8, 16, 32]
    >>> print(f"order {study['order']:.2f}, rho {study['rho_extrapolated']:.1f} +- {study['rho_error']:.2f}")
    order 2.65, rho 2913.5 +- 0.16
    """
    rows = []
    for plan in refined_plans(scene, levels, max_steps=max_steps, max_memory=max_memory, max_work=max_work):
        r = run(plan, progress=progress)
        rows.append({"elements_powder": plan.elements_powder, "elements_shell": plan.elements_shell,
                     "rho_end": r.rho_end, "ended_by": r.ended_by, "t_end": r.t_end, "steps": r.steps,
                     "runtime_s": r.runtime_s, "energy_residual": r.energy_residual,
                     "integrator": r.integrator})
    out: dict[str, Any] = {"levels": rows, "order": None, "rho_extrapolated": None, "rho_error": None}
    if levels >= 3:
        ex = richardson([row["rho_end"] for row in rows])
        out["order"] = ex.order
        if ex.kind == "richardson":
            out["rho_extrapolated"] = ex.value
            out["rho_error"] = ex.error
    return out
