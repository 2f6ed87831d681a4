"""FE-verified inverse design (``python -m comparisons design``): the pulse whose FE (field-resolved)
end density meets a target.

The lumped model proposes, the FE corrects (docs/comparisons.md, "FE-verified design"):

1. the lumped design (:func:`lumped.design.amplitude_for` at the scene's period or a given one;
   :func:`lumped.design.optimal_pulse` with ``period="auto"``) gives ``p_m_lumped``;
2. the FE's mesh error there: the FE at ``p_m_lumped`` on the cross-check's refinement (three meshes
   refined by 2, the finest the scene's own; :func:`fem.refine.refined_plans`), its
   unloaded ``rho_end`` extrapolated by :func:`fem.refine.richardson`; a finer level is added while
   the estimated error is not below :data:`ERR_FRACTION` of the tolerance (at most :data:`MAX_LEVELS`);
   each level's offset from the extrapolated value is its mesh correction;
3. the search: on the coarsest mesh (its density less its offset), a secant iteration in ``p_m`` whose
   first slope is the lumped model's ``d rho_end / d p_m`` at ``p_m_lumped``, kept inside the bracket
   of the runs so far (bisection where the secant step leaves it), to :data:`SEARCH_FRACTION` of the
   tolerance;
4. the check: the FE at the answer on the scene's own mesh (what ``fem run`` runs), less its offset,
   is ``rho_fem``; its error bar is the extrapolation's error plus the drift of the coarse mesh's
   offset against the scene's between ``p_m_lumped`` and the answer (measured). Off by more than the
   tolerance less the error bar, the search goes on on that mesh, which decides what is reachable
   (with ``below_threshold``: no pulse at which ``fem run`` reaches zero porosity).

What is designed for: the scene's pulse train as given (``pulse.cycles``), ended as ``fem run``
ends it (docs/fem.md, "End of a run"); under an endless train that is the state at rest by the
FE's rest rule. With ``period="auto"`` one FE line search in the period at ``p_m_fem``
(:data:`PERIOD_FACTORS` around the lumped optimum, on the runner) says where the FE's densest
period lies.

Refusals (:class:`base.errors.InputError`, exit 2): what the lumped design refuses (a target at
or below the loose density, at or above ``rho_max``). A :class:`FeDesign` with ``reachable`` or
``converged`` false (exit 1 at the CLI): a target in the FE's zero-porosity band (within
:data:`fem.result.ZERO_POROSITY_TOL` of ``rho_max``), above the densest FE run below the FE's own
threshold (``below_threshold``), in a jump of the FE's ``rho_end(p_m)``, a mesh error not below the
tolerance, or a search that used ``max_runs`` FE runs.
"""
import math
import os
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from base.checks import Number

from .runs import FemPoints, Mesh
from .runs import mesh as fine_mesh
from .search import Step, closest, secant, stage_slope

if TYPE_CHECKING:
    from fem.refine import Extrapolation
    from lumped.amplitude import DesignResult
    from lumped.scene import Scene
    from lumped.solver import Prepared

    from .runs import Point

#: The estimated FE error must be at most this fraction of the tolerance ("well below").
ERR_FRACTION = 0.25
#: The search on the coarse mesh stops within this fraction of the tolerance.
SEARCH_FRACTION = 0.25
#: Most mesh levels of the error estimate (the cross-check's three, then finer ones).
MAX_LEVELS = 4
#: Default most FE runs of one design.
MAX_RUNS = 12
#: The periods of the FE line search with ``period="auto"``, relative to the lumped optimum.
PERIOD_FACTORS = (0.8, 0.9, 1.0, 1.12, 1.25)
#: Relative step of the lumped model's central difference ``d rho_end / d p_m``.
SLOPE_STEP = 1e-3

JSON_KEYS = ("p_m_lumped", "p_m_fem", "period", "rho_target", "rho_fem", "rho_fem_err",
             "rho_lumped_at_p_m_fem", "fem_evaluations", "converged", "reachable", "theta_min", "theta_max",
             "max_tension", "scale_lumped", "scale_fem")
#: Added with ``period="auto"``: the FE line search in the period at ``p_m_fem``.
PERIOD_KEYS = ("period_fem", "rho_fem_at_period_fem")


@dataclass(frozen=True)
class MeshError:
    """The FE's mesh error at one pulse: ``meshes`` coarsest first, ``points`` the runs on them,
    ``extrapolation`` (:class:`fem.refine.Extrapolation`) the estimate of the converged value."""

    meshes: tuple
    points: tuple  # comparisons.design.runs.Point per mesh
    extrapolation: "Extrapolation"

    @property
    def values(self):
        return tuple(pt.rho_end for pt in self.points)

    def offset(self, k):
        """Mesh ``k``'s density less the extrapolated one (its correction)."""
        return self.values[k] - self.extrapolation.value


@dataclass(frozen=True)
class PeriodSearch:
    """The FE at ``p_m`` over ``periods`` (its unloaded density, coarse mesh, corrected):
    ``period_fem`` the densest (a parabola in ``ln T`` through the best three) and its density;
    ``at_end`` if the densest lies at an end of the periods scanned."""

    p_m: float
    periods: tuple
    rho: tuple
    period_fem: float
    rho_at_period_fem: float
    at_end: bool


@dataclass
class FeDesign:
    """An FE-corrected design (SI); :meth:`summary` the JSON dict."""

    rho_target: float
    period: float | None
    tol: float
    lumped: "DesignResult"
    p_m_fem: float | None = None
    rho_fem: float | None = None
    rho_fem_err: float | None = None
    rho_fem_at_p_m_lumped: float | None = None
    rho_lumped_at_p_m_fem: float | None = None
    converged: bool = False
    reachable: bool = True
    message: str = ""
    mesh_error: MeshError | None = None
    final: "Point | None" = None  # the Point of the answer (on the scene's own mesh if the search got there)
    runs: FemPoints | None = None
    period_search: PeriodSearch | None = None
    slope_lumped: float | None = None
    below_threshold: bool = False
    check_mesh: int = 0  # index in mesh_error.meshes of the check's mesh (the scene's own)
    rho_max: float = math.nan  # the powder's full density (kg/m^3)
    history: list = field(default_factory=list)  # (p_m, corrected rho, zero, mesh index)
    scale_fem: float | None = None  # a trace: the factor on it as measured giving p_m_fem

    @property
    def scale_lumped(self):
        """A trace: the factor on it as measured giving ``p_m_lumped`` (None otherwise)."""
        return None if self.lumped is None else self.lumped.scale

    @property
    def p_m_lumped(self):
        return self.lumped.p_m

    @property
    def fem_evaluations(self):
        return 0 if self.runs is None else self.runs.evaluations

    @property
    def ok(self):
        return self.converged and self.reachable

    def summary(self):
        f = self.final.summary if self.final is not None else {}
        out = {"p_m_lumped": self.p_m_lumped, "p_m_fem": self.p_m_fem, "period": self.period,
               "rho_target": self.rho_target, "rho_fem": self.rho_fem, "rho_fem_err": self.rho_fem_err,
               "rho_lumped_at_p_m_fem": self.rho_lumped_at_p_m_fem, "fem_evaluations": self.fem_evaluations,
               "converged": self.converged, "reachable": self.reachable, "theta_min": f.get("theta_min"),
               "theta_max": f.get("theta_max"), "max_tension": f.get("max_tension"),
               "scale_lumped": self.scale_lumped, "scale_fem": self.scale_fem}
        if self.period_search is not None:
            ps = self.period_search
            out.update(zip(PERIOD_KEYS, (ps.period_fem, ps.rho_at_period_fem), strict=True))
        return out


#: The FE-verified design's options (``comparisons design --tol``, ``--max-runs`` and
#: :func:`fe_design`), each read by the one number reader wherever it is given.
TOL = Number("tol", 1e-6, 0.05, why="the relative tolerance of the FE density")
MAX_RUNS_OPTION = Number("max_runs", 3, 10_000, integer=True)


def check_tol(tol):
    """``tol`` checked (:data:`TOL`); returns it."""
    return TOL(tol)


def lumped_slope(prepared, p_m, T):
    """``d rho_end / d p_m`` of the lumped model at ``(p_m, T)`` (central difference)."""
    h = SLOPE_STEP * p_m
    return (prepared.summary(prepared.at(p_m + h, T))["rho_end"]
            - prepared.summary(prepared.at(p_m - h, T))["rho_end"]) / (2.0 * h)


def lumped_design(scene: "Scene", rho: float, *, period: float | str | None = None,
                  below_threshold: bool = False, prepared: "Prepared | None" = None) -> "DesignResult":
    """The lumped model's design the FE starts from: a target the lumped model cannot reach is
    refused here (:class:`base.errors.InputError`), before any FE run and before the command writes
    anything.

    Parameters
    ----------
    scene : Scene
        A validated scene.
    rho : float
        The target end density (kg/m^3).
    period : float or "auto", optional
        As :func:`fe_design`'s: None (the scene's), a period in s, or ``"auto"`` (the period of
        least amplitude, :func:`lumped.optimal_pulse`; else :func:`lumped.amplitude_for`).
    below_threshold : bool
        Only amplitudes below the threshold ``p_m0``.
    prepared : Prepared, optional
        The scene's :class:`lumped.solver.Prepared`, if the caller has it.

    Returns
    -------
    lumped.amplitude.DesignResult
        ``p_m``, ``period``, ``rho_end``, ``p_m0``, ``margin`` ...

    Examples
    --------
    >>> import lumped
    >>> from comparisons.design import lumped_design
    >>> d = lumped_design(lumped.load_scene("scenes/default.toml"), 3000.0)
    >>> print(f"p_m {d.p_m / 1e9:.4f} GPa, rho_end {d.rho_end:.2f} kg/m^3")
    p_m 0.5372 GPa, rho_end 3000.00 kg/m^3
    """
    from lumped.design import amplitude_for, optimal_pulse

    if period == "auto":
        return optimal_pulse(scene, rho, below_threshold=below_threshold, prepared=prepared)
    if isinstance(period, str):
        from base.errors import InputError

        raise InputError(f"period must be a time in s, None or 'auto' (got {period!r})")
    return amplitude_for(scene, rho, period=period, below_threshold=below_threshold, prepared=prepared)


def fe_design(scene: "Scene", rho: float, *, period: float | str | None = None, below_threshold: bool = False,
              tol: float = 1e-3, store_path: str | os.PathLike | None = None, workers: int | None = None,
              scheduler: str | None = None, allow_mixed_versions: bool = False, max_runs: int = MAX_RUNS,
              progress: bool = False, lumped: "DesignResult | None" = None,
              prepared: "Prepared | None" = None) -> "FeDesign":
    """The FE-corrected pulse for end density ``rho`` (kg/m^3) on ``scene`` (see the module
    docstring): the FE's mesh error at the lumped answer, a secant search on a coarse mesh, the
    check on the scene's own mesh.

    Parameters
    ----------
    scene : Scene
        A validated scene with its ``[fem]`` section (:func:`fem.load_scene`); its mesh is the
        check's.
    rho : float
        The target end density (kg/m^3).
    period : float or "auto", optional
        None (the scene's), a period in s, or ``"auto"``.
    below_threshold : bool
        Only amplitudes below the threshold.
    tol : float
        Relative tolerance of the FE density.
    store_path : str or os.PathLike, optional
        The SQLite store the FE runs are kept in (None: a temporary one, gone with the result; a
        store given is reused by the next design of the same scene).
    workers, scheduler, allow_mixed_versions
        Where the FE runs go (as the sweep runner's: local processes or a Dask scheduler).
    max_runs : int
        The most FE runs of the search.
    progress : bool
        Progress bars on stderr.
    lumped : DesignResult, optional
        The :func:`lumped_design` of the same arguments, if the caller has it.
    prepared : Prepared, optional
        The scene's :class:`lumped.solver.Prepared`, if the caller has it.

    Returns
    -------
    FeDesign
        ``p_m_fem``, ``rho_fem`` and ``rho_fem_err`` (kg/m^3), ``fem_evaluations``, ``converged``,
        ``reachable``, ``message``, the lumped design it started from (``lumped``) ...

    Examples
    --------
    A coarse mesh (a tenth of the automatic one) and a 1 % tolerance, so that it takes a second:

    >>> import fem
    >>> from comparisons.design import fe_design
    >>> scene = fem.load_scene("scenes/default.toml", {"fem.refinement": 0.1})
    >>> d = fe_design(scene, 3000.0, tol=1e-2, workers=1)
    >>> print(f"p_m {d.p_m_fem / 1e9:.4f} GPa: rho_fem {d.rho_fem:.1f} +- {d.rho_fem_err:.1f} kg/m^3, "
    ...       f"{d.fem_evaluations} FE runs, converged {d.converged}")
    p_m 0.5372 GPa: rho_fem 2996.5 +- 0.8 kg/m^3, 3 FE runs, converged True
    """
    from fem.result import ZERO_POROSITY_TOL
    from lumped.amplitude import DENSITY
    from lumped.solver import Prepared

    from ..sweeps.runner import WORKERS

    tol, max_runs, rho = check_tol(tol), MAX_RUNS_OPTION(max_runs), DENSITY(rho)
    workers = WORKERS.optional(workers)
    prepared = prepared if prepared is not None else Prepared(scene)
    lum = lumped if lumped is not None else lumped_design(scene, rho, period=period,
                                                          below_threshold=below_threshold, prepared=prepared)
    T_l = lum.period if lum.period is not None else scene.pulse.period  # the kernel's T (a step ignores it)
    d = FeDesign(rho_target=float(rho), period=lum.period, tol=tol, lumped=lum,
                 below_threshold=below_threshold, rho_max=scene.powder.rho_max)
    top = scene.powder.rho_max * (1.0 - ZERO_POROSITY_TOL)
    if rho >= top * (1.0 if below_threshold else 1.0 + tol):
        d.reachable = False
        d.message = (f"target {rho / 1e3:.6g} g/cm^3 lies in the FE's zero-porosity band (an FE run ends at "
                     f"zero porosity once its unloaded density reaches {top / 1e3:.6g} g/cm^3, "
                     f"rho_max (1 - {ZERO_POROSITY_TOL:g}))"
                     + (": not reachable below the FE's threshold" if below_threshold else ""))
        return d
    d.slope_lumped = lumped_slope(prepared, lum.p_m, T_l)
    d.runs = runs = FemPoints(scene, store_path, workers=workers, scheduler=scheduler,
                              allow_mixed_versions=allow_mixed_versions, progress=progress)
    d.mesh_error = err = mesh_error(runs, lum.p_m, lum.period, tol * rho)
    d.rho_fem_at_p_m_lumped = err.extrapolation.value
    if not err.extrapolation.error <= ERR_FRACTION * tol * rho:
        d.converged = False
        d.message = (f"the FE's estimated mesh error {err.extrapolation.error:.3g} kg/m^3 at p_m_lumped "
                     f"(meshes {', '.join(m.label() for m in err.meshes)}) is not well below the tolerance "
                     f"{tol * rho:.3g} kg/m^3 (at most {ERR_FRACTION:g} of it): refine the scene's mesh "
                     "(fem.refinement) or loosen --tol")
        return d
    coarse, own = 0, min(2, len(err.meshes) - 1)  # the search's mesh; the check's: the scene's own
    d.check_mesh = own

    def evaluate(p, k):
        pt = runs.one(p, lum.period, err.meshes[k], "search" if k == coarse else "check")
        d.history.append(Step(p, pt.rho_end - err.offset(k), pt.zero, k, pt))

    for k in sorted({coarse, own}):  # the refinement's runs at p_m_lumped start the history
        pt = err.points[k]
        d.history.append(Step(lum.p_m, pt.rho_end - err.offset(k), pt.zero, k, pt))
    status = secant(d, evaluate, coarse, d.slope_lumped, SEARCH_FRACTION * tol, max_runs, err.offset(coarse))
    if status != "runs" and own != coarse:
        # the check on the scene's own mesh, where the search goes on if it is off (that mesh decides
        # what is reachable: its threshold is `fem run`'s)
        evaluate(closest(d, coarse).p_m, own)
        stop = max(0.5 * tol, tol - err.extrapolation.error / rho)  # the error bar inside the tolerance
        status = secant(d, evaluate, own, stage_slope(d, coarse) or d.slope_lumped, stop, max_runs,
                        err.offset(own))
    _finish(d, prepared, T_l, status, own)
    if period == "auto" and d.ok:
        d.period_search = period_line_search(runs, d.p_m_fem, lum.period, err, coarse)
    return d


def mesh_error(runs, p_m, period, abs_tol):
    """:class:`MeshError` of the FE at ``(p_m, period)``: the cross-check's three levels
    (:func:`fem.refine.refined_plans`, the finest the scene's own mesh; each estimated before any
    runs), the coarsest in this process (it loads the compiled kernels before the runner's pool
    forks), the other two on the runner; then one finer level at a time while the estimated error
    exceeds ``ERR_FRACTION * abs_tol`` (up to :data:`MAX_LEVELS`)."""
    from fem.refine import refined_plans, richardson

    levels = 3
    scene = runs.scene_at(p_m, period)
    plans = refined_plans(scene, levels, finest=True, command="comparisons design")
    meshes = [Mesh(2.0 ** (k - levels + 1), pl.elements_powder, pl.elements_shell)
              for k, pl in enumerate(plans)]
    pts = [runs.one(p_m, period, meshes[0], "mesh")]
    pts += runs.at([(p_m, period, m) for m in meshes[1:]], "mesh")
    ex = richardson([pt.rho_end for pt in pts])
    while ex.error > ERR_FRACTION * abs_tol and len(meshes) < MAX_LEVELS:
        meshes.append(fine_mesh(scene, 2.0 * meshes[-1].factor))
        pts.append(runs.one(p_m, period, meshes[-1], "mesh"))
        ex = richardson([pt.rho_end for pt in pts])
    return MeshError(tuple(meshes), tuple(pts), ex)


def _finish(d, prepared, T_l, status, own):
    """The answer from the search's history: the last run on the last mesh searched (the closest
    one if the search failed), its error bar, the lumped density there, the message."""
    err = d.mesh_error
    k = d.history[-1].mesh  # the mesh the search ended on
    ans = d.history[-1] if status is None else closest(d, k)
    d.p_m_fem, d.rho_fem, d.final = ans.p_m, ans.rho, ans.point
    d.scale_fem = prepared.scene.pulse.scale_for(d.p_m_fem)
    # the drift of the coarse-to-own offset between p_m_lumped and the check (both meshes at one p_m)
    drift = 0.0
    if own != 0:
        pairs: dict[float, dict[int, float]] = {}
        for h in d.history:
            pairs.setdefault(h.p_m, {})[h.mesh] = h.point.rho_end
        both = [v for v in pairs.values() if 0 in v and own in v]
        base = err.values[0] - err.values[own]
        drift = max((abs((v[0] - v[own]) - base) for v in both), default=0.0)
    d.rho_fem_err = err.extrapolation.error + drift
    d.rho_lumped_at_p_m_fem = prepared.summary(prepared.at(d.p_m_fem, T_l))["rho_end"]
    d.converged = status is None
    d.reachable = status not in ("threshold", "jump")
    tgt = f"target {d.rho_target / 1e3:.6g} g/cm^3"
    best = f"FE {d.rho_fem / 1e3:.6g} g/cm^3 at p_m = {d.p_m_fem / 1e9:.6g} GPa"
    zero = [h.p_m for h in d.history if h.zero and h.mesh == k]
    d.message = {
        None: f"{tgt} reached: {best} (within {d.tol:g})",
        "runs": f"{tgt} not reached in {d.fem_evaluations} FE runs (--max-runs); closest: {best}",
        "threshold": (f"{tgt} not reachable below the FE's zero-porosity threshold ("
                      + (f"zero porosity from p_m = {min(zero) / 1e9:.6g} GPa on" if zero else
                         f"on {d.mesh_error.meshes[k].label()} a run ends at zero porosity before its "
                         "mesh-corrected density reaches the target")
                      + f"); densest below it: {best}"),
        "jump": f"{tgt} falls in a jump of the FE's rho_end(p_m); closest: {best}",
    }[status]
    if not d.lumped.reachable:
        d.message += f"; the lumped design did not reach the target ({d.lumped.message})"


def period_line_search(runs, p_m, T, err, k):
    """:class:`PeriodSearch`: the FE at ``p_m`` over :data:`PERIOD_FACTORS` times ``T`` on mesh
    ``k`` (on the runner), the densest period by a parabola in ``ln T`` through the best three."""
    periods = tuple(T * f for f in PERIOD_FACTORS)
    pts = runs.at([(p_m, t, err.meshes[k]) for t in periods], "period")
    rho = tuple(pt.rho_end - err.offset(k) for pt in pts)
    i = int(np.argmax(rho))
    if i in (0, len(rho) - 1):
        return PeriodSearch(p_m, periods, rho, periods[i], rho[i], at_end=True)
    x = np.log(periods[i - 1:i + 2])
    a, b, c = np.polyfit(x, rho[i - 1:i + 2], 2)
    x_best = -b / (2.0 * a) if a < 0 else x[1]
    return PeriodSearch(p_m, periods, rho, float(math.exp(x_best)), float(np.polyval([a, b, c], x_best)),
                        at_end=False)
