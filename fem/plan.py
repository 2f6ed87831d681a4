"""A run prepared once: ``prepare(scene) -> RunPlan`` (docs/fem.md, "Time integration", "End of a run").

A :class:`RunPlan` is everything a run of a scene is decided by, resolved once and frozen: the
built model (mesh and materials), the integrator (``"auto"`` resolved, :mod:`fem.auto`), the
settings it runs with, the implicit step, the time cap and the cost estimate
(:mod:`fem.cost`). :func:`fem.run` runs a plan (or prepares a scene itself);
:mod:`fem.refine` prepares the plans of a refinement study; the comparisons share them, so a study
of n meshes builds n models and solves the lumped model once.

The time cap (:func:`fem.end_rule.time_cap`) lies beyond the lumped model's time to rest, and the
estimate and the automatic integrator use its end and its peak speed: the lumped result comes in as
``lumped=`` (a caller that has solved it) or is solved here, once, and kept in the plan
(``plan.lumped``); the end rule never solves it.
"""
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from base.errors import InputError

from .auto import implicit_dt, implicit_max_step, max_step, resolve
from .cost import (
    MAX_MEMORY,
    MAX_STEPS,
    MAX_WORK,
    Estimate,
    check,
    check_limits,
    check_memory,
    estimate_model,
)
from .end_rule import expected_end, time_cap
from .model import Model, build_model, element_counts
from .settings import FemSettings, fem_scene

if TYPE_CHECKING:
    from lumped.scene import Scene
    from lumped.solver import LumpedResult

#: Largest matrix Poisson ratio the FE accepts (ceramics: 0.2-0.3): near 0.5 the bulk wave, and so
#: the explicit step count, grows without bound.
NU_S_MAX = 0.45


@dataclass(frozen=True)
class RunPlan:
    """One FE run, fully resolved (see the module). ``settings``: the scene's ``[fem]`` settings
    as the run uses them (``dt`` set when ``"auto"`` chose the implicit integrator); ``dt``: the
    implicit step (None, explicit); ``dt_max``: the longest step either integrator takes;
    ``t_max``: the time cap; ``lumped``: the lumped result the cap came from (None when the
    lumped model failed)."""

    scene: "Scene"
    model: Model
    settings: FemSettings
    integrator: str
    dt: float | None
    dt_max: float
    t_max: float
    estimate: Estimate
    lumped: "LumpedResult | None" = None

    @property
    def elements_powder(self):
        return int(self.model.powder.sum())

    @property
    def elements_shell(self):
        return int(self.model.n_elements - self.elements_powder)


def check_elastic(scene):
    """The FE needs the powder's elastic data (a custom powder has none by default), with a
    Poisson ratio of at most :data:`NU_S_MAX`."""
    pw = scene.powder
    for key, value in (("E_s", pw.E_s), ("nu_s", pw.nu_s)):
        if value is None:
            raise InputError(f"the FE model needs scene key 'powder.{key}' (the solid's "
                             f"{'Young modulus, Pa' if key == 'E_s' else 'Poisson ratio, in (-1, 0.5)'}) "
                             f"for the custom powder '{pw.name}'")
    if pw.nu_s > NU_S_MAX:
        raise InputError(f"scene key 'powder.nu_s' must be at most {NU_S_MAX} for the FE model (got "
                         f"{pw.nu_s!r}): a near-incompressible matrix makes the bulk wave, and so the "
                         "explicit step count, grow without bound; the built-in powders have 0.23")


def solve_lumped(scene):
    """The lumped result of ``scene`` for the time cap, or None if the lumped model fails on it."""
    from lumped.solver import solve

    try:
        return solve(scene)
    except (FloatingPointError, ValueError):
        return None


def peak_speed(lumped):
    """The lumped model's largest powder surface speed (m/s; 0 without a result)."""
    if lumped is None or lumped.v is None or not len(lumped.v):
        return 0.0
    v = np.abs(np.asarray(lumped.v, dtype=float))
    return float(v[np.isfinite(v)].max()) if np.isfinite(v).any() else 0.0


def end_porosity(lumped):
    """The lumped model's end porosity (0, the densest, without a result)."""
    if lumped is None or not np.isfinite(lumped.theta_end):
        return 0.0
    return float(max(lumped.theta_end, 0.0))


def prepare(scene: "Scene", *, lumped: "LumpedResult | None" = None, integrator: str | None = None,
            max_steps: float = MAX_STEPS, max_memory: float = MAX_MEMORY, max_work: float = MAX_WORK,
            command: str = "fem run") -> RunPlan:
    """The :class:`RunPlan` of ``scene``: the run prepared once (mesh, integrator, step, time cap,
    cost estimate), to be passed to :func:`fem.run`.

    Refused up front (:class:`base.errors.InputError`, nothing of the run's size allocated): a
    custom powder without elastic data, a mesh above ``max_memory`` bytes, a run estimated above
    ``max_steps`` steps to the cap or ``max_work`` element-steps to its expected end (:mod:`fem.cost`).

    Parameters
    ----------
    scene : Scene
        A validated scene; one read by the lumped loader has its ``[fem]`` section validated first
        (:func:`fem.settings.fem_scene`).
    lumped : LumpedResult, optional
        The scene's lumped result if the caller has it (else solved here: the cap, the expected end
        and the compaction's speed come from it).
    integrator : {"explicit", "implicit", "auto"}, optional
        Force one (else the scene's ``fem.integrator``).
    max_steps, max_memory, max_work : float
        The limits above which the run is refused (steps to the cap, bytes, element-steps).
    command : str
        Names the command in the messages.

    Returns
    -------
    RunPlan
        ``scene``, ``model``, ``settings``, ``integrator``, ``dt``, ``t_max``, ``estimate``,
        ``lumped``, ``elements_powder``, ``elements_shell``.

    Examples
    --------
    >>> import fem
    >>> plan = fem.prepare(fem.load_scene("scenes/default.toml", {"fem.refinement": 0.125}))
    >>> plan.integrator, plan.elements_powder, plan.elements_shell, plan.t_max   # t_max: s
    ('explicit', 25, 3, 0.00087)
    """
    max_steps, max_memory, max_work = check_limits(max_steps, max_memory, max_work)
    if integrator is not None and integrator not in ("explicit", "implicit", "auto"):
        raise InputError(f"integrator must be 'auto', 'explicit' or 'implicit' (got {integrator!r})")
    scene = fem_scene(scene)
    check_elastic(scene)
    check_memory(sum(element_counts(scene)), max_memory, scene, command)
    model = build_model(scene)
    if lumped is None:
        lumped = solve_lumped(scene)
    t_max = time_cap(model, scene.fem, lumped)
    t_expected = expected_end(model, lumped, t_max)
    v_peak = peak_speed(lumped)
    chosen, settings = resolve(model, scene.fem, integrator, t_expected=t_expected, v_peak=v_peak,
                               theta_end=end_porosity(lumped))
    dt_max = max_step(model)
    dt = min(implicit_dt(model, settings), implicit_max_step(model)) if chosen == "implicit" else None
    est = estimate_model(model, settings, chosen, t_max, t_expected, dt=dt, dt_max=dt_max, v_peak=v_peak,
                         theta_end=end_porosity(lumped))
    check(est, max_steps, max_memory, scene, command, max_work)
    return RunPlan(scene=scene, model=model, settings=settings, integrator=chosen, dt=dt, dt_max=dt_max,
                   t_max=t_max, estimate=est, lumped=lumped)


def estimate(scene: "Scene", **options: Any) -> Estimate:
    """The cost of the FE run of ``scene``, before it runs: its :func:`prepare` plan's estimate.

    Parameters
    ----------
    scene : Scene
        A validated scene.
    **options
        Passed on to :func:`prepare` (no limit on the steps).

    Returns
    -------
    fem.cost.Estimate
        ``steps`` (to the time cap), ``t_expected``, ``work`` (element-steps to the expected end),
        ``memory`` and ``output`` (bytes) ...; ``describe()`` in words.

    Examples
    --------
    >>> import fem
    >>> e = fem.estimate(fem.load_scene("scenes/default.toml", {"fem.refinement": 0.125}))
    >>> e.integrator, e.elements, e.steps, e.t_expected   # t_expected: s
    ('explicit', 28, 54254, 0.000116)
    """
    return prepare(scene, max_steps=math.inf, **options).estimate

