"""The amplitude search at one period (docs/model.md, eqs. (1)-(10)): the amplitude whose end density
is the target (:func:`amplitude_for`, :func:`search_amplitude`), the runs it counts
(:class:`CountedRuns`), the result (:class:`DesignResult`) and the checks of the target. The bracket,
what is assumed and checked, and what is never an answer: :mod:`lumped.design`.
"""
import math
from dataclasses import dataclass
from itertools import pairwise

from scipy.optimize import brentq

from base.checks import Number
from base.errors import InputError, RunFailed

from . import kernel, path
from .scene import Scene
from .sections import AMPLITUDE, AMPLITUDE_MAX, AMPLITUDE_MIN, check_pulse
from .solver import ENDED_BY, Prepared
from .threshold import NoThreshold
from .threshold import p_m0 as _threshold

#: Relative tolerance of the threshold ``p_m0(T)`` reported with each design (and of the margin).
P_M0_RTOL = 1e-7
#: Relative noise allowed in ``rho_end`` before two evaluations count as out of order (measured: the
#: end density is smooth to ~1e-10 in ``p_m`` on the default scene; alpha-AM at T = 75 us, 1.82 GPa
#: shows steps of 3e-9 between amplitudes 1e-9 apart).
MONOTONE_RTOL = 1e-8
#: The options of a design (``amplitude_for``, ``optimal_pulse``, ``design_chart``, ``lumped design
#: --rtol``, ``--density``), each read by the one number reader wherever it is given.
RTOL = Number("rtol", 1e-12, 1e-2, hi_open=True,
              why="the relative tolerance in density: below 1e-12 the end density is not resolved by the "
                  "runs themselves (integrated to 1e-10)")
DENSITY = Number("target density", 0.0, lo_open=True, unit="kg/m^3")
P_MAX = AMPLITUDE.named("p_max")
#: The keys of ``lumped design --json`` (:meth:`DesignResult.summary`).
JSON_KEYS = ("p_m", "period", "rho_end", "p_m0", "margin", "reachable", "evaluations", "scale")


class DesignError(RunFailed):
    """A run the design cannot use (stopped by the time cap): a failed run (exit 1), not an answer."""


@dataclass(frozen=True)
class DesignResult:
    """A designed pulse (SI units), in the manner of scipy's ``OptimizeResult``.

    ``p_m`` (Pa) and ``period`` (s; ``None`` for a step pulse) the pulse; ``rho_end`` (kg/m^3) the end
    density it reaches; ``rho_target`` the target; ``reachable`` whether ``rho_end`` is within ``rtol``
    of it (if not, ``p_m`` and ``rho_end`` are the best found); ``p_m0`` (Pa) the threshold at that
    period (``None`` if no amplitude up to ``p_max`` reaches zero porosity) and ``margin`` =
    ``p_m0 / p_m - 1`` (> 0: below the threshold, no impact); ``ended_by`` how the run at ``p_m`` ends;
    ``evaluations`` lumped runs used in all; ``monotone`` whether ``rho_end(p_m)`` was monotone over the
    search's evaluations; ``period_bracket`` (:func:`optimal_pulse` only) the final interval in ``T``
    holding the optimum; ``at_bound`` whether the optimum lies at an end of the period range;
    ``message`` in words; ``scale`` (a trace only, else None): the factor on the trace as measured
    that gives its peak pressure ``p_m`` (:meth:`lumped.sections.Pulse.scale_for`: the scene key
    ``pulse.scale`` of the designed pulse).
    """

    p_m: float
    period: float | None
    rho_end: float
    rho_target: float
    reachable: bool
    p_m0: float | None
    margin: float | None
    ended_by: str
    evaluations: int
    monotone: bool
    message: str
    period_bracket: tuple | None = None
    at_bound: bool = False
    scale: float | None = None

    def summary(self) -> dict:
        """The CLI's JSON dict (SI): exactly :data:`JSON_KEYS`."""
        return {k: getattr(self, k) for k in JSON_KEYS}


class CountedRuns:
    """A :class:`lumped.solver.Prepared` that counts its runs, refuses time-capped ones and
    remembers each period's threshold (the threshold search calls :meth:`run` too)."""

    def __init__(self, scene: Scene, prepared: Prepared | None = None) -> None:
        self.prepared = prepared if prepared is not None else Prepared(scene)
        if prepared is not None and prepared.scene != scene:
            raise InputError("prepared was built for another scene")
        self.scene = scene
        self.count = 0
        self._p_m0: dict[float, float | None] = {}
        P = self.prepared
        self.p_start = float(path.path_resistance(scene.geometry.powder_radius, P.par))

    def run(self, pulse):
        """The :data:`lumped.kernel.End` of the run under ``pulse``; a time-capped one refused."""
        self.count += 1
        out = self.prepared.run(pulse)
        if out.code == kernel.END_CAP:
            cap = self.prepared.time_cap(pulse)
            raise DesignError(f"the lumped run at p_m = {pulse.p_m / 1e9:.6g} GPa, "
                              f"T = {pulse.T * 1e6:.6g} us was stopped by the time cap ({cap * 1e6:.6g} us) "
                              "before its end state; not taken as an answer")
        return out

    def end(self, p_m, T):
        """``(rho_end, ended_by)`` of the run at ``(p_m, T)``."""
        end = self.run(self.prepared.at(p_m, T))
        return self.prepared.rho_end(end), ENDED_BY[end.code]

    def threshold(self, T, p_max, guess=None):
        """``p_m0(T)`` to :data:`P_M0_RTOL`, or ``None`` if no amplitude up to ``p_max`` reaches zero."""
        if T not in self._p_m0:
            try:
                self._p_m0[T] = _threshold(self.scene, T=T, rtol=P_M0_RTOL, prepared=self, p_max=p_max,
                                           guess=guess or min(self.scene.pulse.amplitude, p_max))
            except NoThreshold:
                self._p_m0[T] = None
        return self._p_m0[T]


def check_target(scene: Scene, rho: float, rtol: float) -> float:
    """The target density ``rho`` (kg/m^3) checked against the scene's powder (between its loose and
    its full density) and ``rtol`` (:data:`RTOL`); returns it as a float."""
    pw = scene.powder
    rho, rtol = DENSITY(rho), RTOL(rtol)
    if rho <= pw.rho0 * (1.0 + rtol):
        hint = f" (numbers without a unit are kg/m^3: did you mean {rho:g}g/cm3?)" \
            if pw.rho0 < rho * 1e3 < pw.rho_max else ""
        raise InputError(f"target density {rho / 1e3:.6g} g/cm^3 is at or below the loose density "
                         f"{pw.rho0 / 1e3:.6g} g/cm^3 of {pw.name} (theta0 = {pw.theta0:g}): "
                         "nothing to compact"
                         + hint)
    if rho >= pw.rho_max:
        raise InputError(f"target density {rho / 1e3:.6g} g/cm^3 is at or above the full density rho_max = "
                         f"{pw.rho_max / 1e3:.6g} g/cm^3 of {pw.name}: not reachable by compaction "
                         f"(zero porosity is reached from the threshold p_m0 on, with an elastic impact)")
    return rho


def check_period(scene: Scene, T, what="period") -> float:
    """A design's period ``T`` (s), checked as the scene's ``pulse.period`` is, at the scene's
    amplitude (:func:`lumped.sections.check_pulse`); returns it as a float."""
    return check_pulse(scene.pulse.amplitude, T, scene.geometry, scene.powder, "sin2", what=f"{what}: ",
                       error=InputError)[1]


def is_monotone(evals):
    """Is ``rho_end`` non-decreasing in ``p_m`` over ``[(p_m, rho_end, ended_by), ...]``?"""
    pts = sorted(evals)
    return all(b[1] >= a[1] * (1.0 - MONOTONE_RTOL) for a, b in pairwise(pts))


def search_amplitude(runs, rho, T, rtol, below_threshold, p_max, stop_rtol=None, guess=None,
                     threshold=True):
    """The amplitude search at period ``T`` with the runs of ``runs`` (:class:`CountedRuns`; see
    :func:`amplitude_for`). The search stops within
    ``stop_rtol`` (default ``rtol``) of ``rho``; within ``rtol`` counts as reached. ``guess`` starts
    the bracketing (default: the scene's amplitude); ``threshold``: also find ``p_m0(T)``."""
    stop_rtol = rtol if stop_rtol is None else stop_rtol
    scene = runs.scene
    step = scene.pulse.shape == "step"
    start = runs.count
    evals, seen = [], {}

    def end(p):
        if p not in seen:
            seen[p] = runs.end(p, T)
            evals.append((p, *seen[p]))
        return seen[p][0]

    def dev(r):
        return r / rho - 1.0

    def f(u):  # the tolerance band counts as the root (Brent's method stops there), zero porosity not:
        p = math.exp(u)  # below the threshold the end density comes within ~1e-8 of rho_max
        d = dev(end(p))
        return 0.0 if abs(d) <= stop_rtol and seen[p][1] != "zero_porosity" else d

    # bracket: nothing moves at or below the start resistance (rho_end = rho0 < rho); step up by 2
    # from the guess until the target is passed, or zero porosity reached, or p_max
    lo, hi, p0 = runs.p_start, None, None
    if 0.0 < lo < AMPLITUDE_MIN:  # no run below the least amplitude (at it, nothing moves measurably)
        lo = AMPLITUDE_MIN
    p = min(max(guess or scene.pulse.amplitude, lo * 2.0), p_max)  # lo = 0 if nothing resists at first
    while hi is None:
        r = end(p)
        if seen[p][1] == "zero_porosity" and below_threshold:  # stay below: just under p_m0
            p0 = runs.threshold(T, p_max, guess=p)
            hi = p0 / (1.0 + P_M0_RTOL)
            end(hi)
            if seen[hi][1] == "zero_porosity":  # the threshold's bisection said otherwise
                raise DesignError(f"the run at {hi:.6g} Pa, below the threshold p_m0 = {p0:.6g} Pa, reaches "
                                  "zero porosity: the threshold is not sharp here")
        elif dev(r) >= -stop_rtol or p >= p_max:
            hi = p
        else:
            lo, p = p, min(2.0 * p, p_max)
    if lo <= 0.0:  # no start resistance (tau0(0) = 0 and no shell): step down until below the target
        lo = hi
        while dev(end(lo)) >= -stop_rtol:
            if lo / 4.0 < max(1e-12 * hi, AMPLITUDE_MIN):
                raise DesignError(f"no amplitude down to {lo:.3g} Pa ends below the target {rho:.9g} kg/m^3")
            lo /= 4.0
    if dev(end(hi)) > stop_rtol or seen[hi][1] == "zero_porosity":
        brentq(f, math.log(lo), math.log(hi), xtol=1e-14, maxiter=200)
    reachable = any(abs(dev(e[1])) <= rtol for e in evals)
    # the least amplitude found within the search's tolerance, else the closest within rtol, else the
    # closest found (below the threshold if required); zero porosity only if nothing else qualifies
    def rank(e):
        d, zero = abs(dev(e[1])), e[2] == "zero_porosity"
        hit = d <= stop_rtol and not zero
        return not hit, d > rtol, zero, 0.0 if hit else d, e[0]

    p, r, how = min(evals, key=rank)
    monotone = is_monotone(evals)
    if threshold and p0 is None:
        p0 = runs.threshold(T, p_max, guess=p)
    margin = None if p0 is None else p0 / p - 1.0
    where = "step pulse" if step else f"T = {T * 1e6:.6g} us"
    target = f"target {rho / 1e3:.10g} g/cm^3"
    scale = scene.pulse.scale_for(p)  # a trace: its factor as measured, beside its peak pressure p_m
    if reachable:
        traced = "" if scale is None else f" (peak pressure; scale {scale:.6g} on the trace as measured)"
        msg = f"{target} reached at p_m = {p / 1e9:.6g} GPa{traced}, {where}"
        if how == "creep":
            msg += " (in the limit of the endless train: ended by creep)"
        if how == "zero_porosity":
            msg += " (at zero porosity, with an elastic impact: the target is within rtol of rho_max)"
    elif r < rho and hi >= p_max:
        msg = (f"{target} not reachable at {where} by any amplitude up to {p_max / 1e9:.6g} GPa; "
               f"densest: {r / 1e3:.7g} g/cm^3")
    elif r < rho and below_threshold and p0 is not None:
        msg = (f"{target} not reachable below the threshold p_m0 = {p0 / 1e9:.6g} GPa at {where}; "
               f"densest below it: {r / 1e3:.10g} g/cm^3 at p_m = {p / 1e9:.6g} GPa")
    else:
        msg = f"{target} falls in a jump of rho_end(p_m) at {where}; closest: {r / 1e3:.10g} g/cm^3 at " \
              f"p_m = {p / 1e9:.6g} GPa"
    if not monotone:
        msg += ("; rho_end(p_m) was not monotone over the search: a smaller amplitude may also reach "
                "the target")
    return DesignResult(p_m=p, period=None if step else T, rho_end=r, rho_target=rho, reachable=reachable,
                        p_m0=p0, margin=margin, ended_by=how, evaluations=runs.count - start,
                        monotone=monotone, message=msg, scale=scale)


def amplitude_for(scene: Scene, rho: float, *, period: float | None = None, rtol: float = 1e-6,
                  below_threshold: bool = False, prepared: Prepared | None = None,
                  p_max: float = AMPLITUDE_MAX) -> DesignResult:
    """The amplitude (Pa) whose end density is ``rho`` (kg/m^3) at ``period`` (s; default the scene's).

    Bracketed root search of ``rho_end(p_m) = rho`` to relative ``rtol`` in density, between the start
    resistance and the threshold ``p_m0(period)`` (or ``p_max`` if none), Brent's method in ``ln p_m``;
    the least amplitude found within ``rtol`` is returned.

    Parameters
    ----------
    scene : Scene
        The scene (its amplitude is not used).
    rho : float
        The target end density (kg/m^3), between the loose density and ``rho_max``.
    period : float, optional
        The period (s); default the scene's (a step pulse has none).
    rtol : float
        Relative tolerance in density.
    below_threshold : bool
        The search stays below ``p_m0`` (no zero porosity, no impact).
    prepared : Prepared, optional
        A :class:`lumped.solver.Prepared` of ``scene`` to reuse.
    p_max : float
        The largest amplitude tried (Pa).

    Returns
    -------
    DesignResult
        ``p_m``, ``rho_end``, ``p_m0``, ``margin``, ``reachable`` ...; a target at or below the loose
        density, at or above ``rho_max``, raises ``InputError`` (a ``ValueError``); a time-capped run
        raises :class:`DesignError`.

    Examples
    --------
    >>> import lumped
    >>> d = lumped.amplitude_for(lumped.load_scene("scenes/default.toml"), 3000.0, rtol=1e-4)
    >>> print(f"p_m {d.p_m / 1e9:.3f} GPa, rho_end {d.rho_end:.0f} kg/m^3, margin {d.margin:.2f}")
    p_m 0.537 GPa, rho_end 3000 kg/m^3, margin 1.07
    """
    rho = check_target(scene, rho, rtol)
    p_max = P_MAX(p_max)
    if period is not None and scene.pulse.shape == "step":
        raise InputError("a step pulse has no period: leave the period out (the step is p_m/2)")
    T = scene.pulse.period if period is None else check_period(scene, period)
    runs = CountedRuns(scene, prepared)
    return search_amplitude(runs, rho, T, rtol, below_threshold, p_max)
