"""Inverse design: the pulse that compacts a scene's powder to a target end density.

The scene gives geometry, powder and pulse shape (and ``cycles``); the design finds the pulse:

- :func:`amplitude_for`: at a fixed period, the amplitude ``p_m`` whose ``rho_end`` equals the target,
  to a relative density tolerance ``rtol`` (default 1e-6), by a bracketed root search (Brent's method
  in ``ln p_m``) on the lumped model's end state (docs/model.md, eqs. (1)-(10));
- :func:`optimal_pulse`: the pair ``(T, p_m)`` of least amplitude reaching the target, the period found
  to a relative tolerance ``period_rtol`` (default 1e-3) within ``period_range`` (default 1 us - 1 ms).

The bracket. Below the start resistance ``p_el(theta0) + p_c,el(R0)`` nothing moves (``rho_end`` is
the loose density). From the threshold ``p_m0(T)`` (Fig. 1) on, the run reaches zero porosity
(``rho_end = rho_max``, with an elastic impact). In between ``rho_end(p_m)`` rises from the loose
density to (just below) ``rho_max``: so ``[start resistance, p_m0]`` brackets every target, and the
answer lies below the threshold unless the target is within ``rtol`` of ``rho_max``.

What is assumed, and checked. The root search needs only a sign change; that its root is *the*
amplitude (the least one) needs ``rho_end`` monotone in ``p_m`` at fixed ``T``. Every search checks
this on its own evaluations (``monotone`` in the result; a violation is named in ``message``), and the
tests check it on a fine grid for the default scene. The period search assumes the least amplitude
``p_m(T)`` is unimodal within one cell of a log-spaced scan (``n_scan`` periods over the range; the
scan's best cell is refined by golden section). ``p_m(T)`` can have more than one local minimum
(the default scene at 3.5 g/cm^3 has a shallow one near 6 us); the scan picks the deepest it sees.

Runs the design never takes as an answer: a run stopped by the time cap (``ended_by = "time_cap"``)
raises :class:`DesignError`. A run ended by ``"creep"`` (an endless ``sin^2`` train creeping to the
quasi-static state, docs/model.md) is the model's end state and is accepted; ``ended_by`` says so.

Unreachable targets (``reachable`` false, the best found reported): no amplitude up to ``p_max``
reaches the target (short finite trains), the target falls in a jump of ``rho_end(p_m)`` (the last
few 1e-9 of ``rho_max`` just below the threshold), or, with ``below_threshold``, it needs
``p_m >= p_m0(T)``; the best found is then the densest run below the threshold.
"""
import dataclasses
import math
from dataclasses import dataclass
from itertools import pairwise

import numpy as np
from scipy.optimize import brentq

from . import kernel, units
from .cliutil import InputError, RunFailed
from .solver import ENDED_BY, Prepared
from .threshold import NoThreshold
from .threshold import p_m0 as _threshold

#: Relative tolerance of the threshold ``p_m0(T)`` reported with each design (and of the margin).
P_M0_RTOL = 1e-7
#: Relative noise allowed in ``rho_end`` before two evaluations count as out of order (measured: the
#: end density is smooth to ~1e-10 in ``p_m`` on the default scene; alpha-AM at T = 75 us, 1.82 GPa
#: shows steps of 3e-9 between amplitudes 1e-9 apart).
MONOTONE_RTOL = 1e-8
#: Density tolerance of the inner amplitude searches of the period search: the least amplitude is
#: flat at the optimum, so it must be known to ~period_rtol^2 to place the optimum to period_rtol.
INNER_RTOL = 1e-9

JSON_KEYS = ("p_m", "period", "rho_end", "p_m0", "margin", "reachable", "evaluations")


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
    ``message`` in words.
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

    def summary(self):
        """The CLI's JSON dict (SI): exactly :data:`JSON_KEYS`."""
        return {k: getattr(self, k) for k in JSON_KEYS}


# ---------------------------------------------------------------------------------------------
# quantities at the CLI edge
def parse_density(text):
    """``"3200"`` (kg/m^3), ``"3.2g/cm3"``, ``"3.2 g/cm^3"``, ``"3200kg/m3"`` -> kg/m^3."""
    return units.parse(text, "density", "density", error=InputError)


def parse_period(text):
    """``"29e-6"`` (s), ``"29us"``, ``"0.029ms"`` -> s."""
    return units.parse(text, "time", "period", error=InputError)


# ---------------------------------------------------------------------------------------------
class CountedRuns:
    """A :class:`lumped.solver.Prepared` that counts its runs, refuses time-capped ones and
    remembers each period's threshold (the threshold search calls :meth:`run` too)."""

    def __init__(self, scene, prepared=None):
        self.prepared = prepared if prepared is not None else Prepared(scene)
        if prepared is not None and prepared.scene != scene:
            raise InputError("prepared was built for another scene")
        self.scene = scene
        self.count = 0
        self._p_m0 = {}
        P = self.prepared
        self.p_start = float(kernel.path_resistance(scene.geometry.powder_radius, P.par, P.xs, P.C))

    def run(self, p_m, T):
        self.count += 1
        out = self.prepared.run(p_m, T)
        if out[0] == kernel.END_CAP:
            cap = self.prepared.time_cap(p_m, T)
            raise DesignError(f"the lumped run at p_m = {p_m / 1e9:.6g} GPa, T = {T * 1e6:.6g} us was "
                              f"stopped by the time cap ({cap * 1e6:.6g} us) before its end "
                              "state; not taken as an answer")
        return out

    def end(self, p_m, T):
        """``(rho_end, ended_by)`` of the run at ``(p_m, T)``."""
        code, _, R_end = self.run(p_m, T)[:3]
        return self.scene.powder.rho_max * (1.0 - self.prepared.theta_end(code, R_end)), ENDED_BY[code]

    def threshold(self, T, p_max, guess=None):
        """``p_m0(T)`` to :data:`P_M0_RTOL`, or ``None`` if no amplitude up to ``p_max`` reaches zero."""
        if T not in self._p_m0:
            try:
                self._p_m0[T] = _threshold(self.scene, T=T, rtol=P_M0_RTOL, prepared=self, p_max=p_max,
                                           guess=guess or min(self.scene.pulse.amplitude, p_max))
            except NoThreshold:
                self._p_m0[T] = None
        return self._p_m0[T]


def _check_target(scene, rho, rtol):
    pw = scene.powder
    if not (isinstance(rho, (int, float)) and math.isfinite(rho)):
        raise InputError(f"target density must be a finite number in kg/m^3 (got {rho!r})")
    if not 1e-12 <= rtol < 1e-2:
        raise InputError(f"rtol must lie in [1e-12, 0.01) (got {rtol!r})")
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


def _monotone(evals):
    """Is ``rho_end`` non-decreasing in ``p_m`` over ``[(p_m, rho_end, ended_by), ...]``?"""
    pts = sorted(evals)
    return all(b[1] >= a[1] * (1.0 - MONOTONE_RTOL) for a, b in pairwise(pts))


def _amplitude(runs, rho, T, rtol, below_threshold, p_max, stop_rtol=None, guess=None, threshold=True):
    """The amplitude search at period ``T`` (see :func:`amplitude_for`). The search stops within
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
            if lo < 1e-12 * hi:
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
    monotone = _monotone(evals)
    if threshold and p0 is None:
        p0 = runs.threshold(T, p_max, guess=p)
    margin = None if p0 is None else p0 / p - 1.0
    where = "step pulse" if step else f"T = {T * 1e6:.6g} us"
    target = f"target {rho / 1e3:.10g} g/cm^3"
    if reachable:
        msg = f"{target} reached at p_m = {p / 1e9:.6g} GPa, {where}"
        if how == "creep":
            msg += " (in the limit of the endless train: ended by creep)"
        if how == "zero_porosity":
            msg += " (at zero porosity, with an elastic impact: the target is within rtol of rho_max)"
    elif r < rho and hi >= p_max:
        msg = (f"{target} not reachable at {where} by any amplitude up to {p_max / 1e9:.6g} GPa; "
               f"densest: {r / 1e3:.7g} g/cm^3")
    elif r < rho and below_threshold:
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
                        monotone=monotone, message=msg)


def amplitude_for(scene, rho, *, period=None, rtol=1e-6, below_threshold=False, prepared=None, p_max=1e12):
    """The amplitude (Pa) whose end density is ``rho`` (kg/m^3) at ``period`` (s; default the scene's).

    Bracketed root search of ``rho_end(p_m) = rho`` to relative ``rtol`` in density, between the start
    resistance and the threshold ``p_m0(period)`` (or ``p_max`` if none), Brent's method in ``ln p_m``;
    the least amplitude found within ``rtol`` is returned. ``below_threshold``: the search stays below
    ``p_m0`` (no zero porosity, no impact). ``prepared``: a :class:`lumped.solver.Prepared` of ``scene``
    to reuse. Returns a :class:`DesignResult`; a target at or below the loose density, at or above
    ``rho_max``, raises ``InputError`` (a ``ValueError``); a time-capped run raises :class:`DesignError`.
    """
    _check_target(scene, rho, rtol)
    if period is not None and scene.pulse.shape == "step":
        raise InputError("a step pulse has no period: leave the period out (the step is p_m/2)")
    T = scene.pulse.period if period is None else float(period)
    if not (math.isfinite(T) and T > 0):
        raise InputError(f"period must be a positive finite number of seconds (got {period!r})")
    runs = CountedRuns(scene, prepared)
    return _amplitude(runs, float(rho), T, rtol, below_threshold, p_max)


def optimal_pulse(scene, rho, *, period_range=(1e-6, 1e-3), period_rtol=1e-3, rtol=1e-6,
                  below_threshold=False, n_scan=25, prepared=None, p_max=1e12):
    """The pulse ``(T, p_m)`` of least amplitude whose end density is ``rho`` (kg/m^3).

    ``p_m(T)`` (from :func:`amplitude_for`'s search, to :data:`INNER_RTOL` in density) is scanned at
    ``n_scan`` log-spaced periods over ``period_range`` (s); the best cell ``[T_(k-1), T_(k+1)]`` is
    narrowed by golden section in ``ln T`` until it is at most ``period_rtol`` wide, so the optimum is
    found to a relative ``period_rtol`` in ``T`` (``period_bracket`` holds it). An optimum at an end of
    the range is reported with ``at_bound``. If the target is reached at no scanned period, the result
    is the densest scanned run (below the threshold if ``below_threshold``), ``reachable`` false.
    """
    _check_target(scene, rho, rtol)
    if scene.pulse.shape != "sin2":
        raise InputError("the period search needs a periodic pulse (shape 'sin2'); a step has no period")
    T_lo, T_hi = (float(x) for x in period_range)
    if not (math.isfinite(T_lo) and math.isfinite(T_hi) and 0 < T_lo < T_hi):
        raise InputError(f"period_range must be two periods 0 < T_min < T_max (got {period_range!r})")
    if not 0 < period_rtol < 0.5:
        raise InputError(f"period_rtol must lie in (0, 0.5) (got {period_rtol!r})")
    if int(n_scan) < 3:
        raise InputError(f"n_scan must be at least 3 (got {n_scan!r})")
    rho = float(rho)
    runs = CountedRuns(scene, prepared)
    inner = min(rtol, INNER_RTOL)
    cache, skipped = {}, {}

    def need(u, guess=None):
        """The least amplitude at ``T = exp(u)`` (``inf`` if unreachable or skipped there)."""
        if u not in cache and u not in skipped:
            try:
                cache[u] = _amplitude(runs, rho, math.exp(u), rtol, below_threshold, p_max, stop_rtol=inner,
                                      guess=guess, threshold=False)
            except DesignError as err:  # a time-capped run: this period is skipped, with the reason
                skipped[u] = str(err)
        if u in skipped:
            return math.inf
        return cache[u].p_m if cache[u].reachable else math.inf

    u = np.linspace(math.log(T_lo), math.log(T_hi), int(n_scan))
    f = []
    for x in u:  # each period's search starts from the previous answer
        f.append(need(x, guess=cache[u[len(f) - 1]].p_m if f and u[len(f) - 1] in cache else None))
    if not cache:
        raise DesignError(f"every period of the scan was skipped; first: {next(iter(skipped.values()))}")
    if not np.isfinite(f).any():
        best = max(cache.values(), key=lambda r: r.rho_end)
        msg = (f"target {rho / 1e3:.10g} g/cm^3 reached at no period in {T_lo * 1e6:g} - {T_hi * 1e6:g} us"
               + (" below the threshold" if below_threshold else "")
               + f"; densest: {best.rho_end / 1e3:.10g} g/cm^3 at T = {best.period * 1e6:.6g} us, "
               f"p_m = {best.p_m / 1e9:.6g} GPa")
        return _with_threshold(runs, best, p_max, message=msg,
                               monotone=all(r.monotone for r in cache.values()))
    k = int(np.argmin(f))
    a, b = u[max(k - 1, 0)], u[min(k + 1, len(u) - 1)]
    guess = f[k]
    # golden section in ln T on [a, b] (p_m(T) assumed unimodal there)
    g = (math.sqrt(5.0) - 1.0) / 2.0
    tol = math.log1p(period_rtol)
    x1, x2 = b - g * (b - a), a + g * (b - a)
    f1, f2 = need(x1, guess), need(x2, guess)
    while b - a > tol:
        if f1 <= f2:
            b, x2, f2 = x2, x1, f1
            x1 = b - g * (b - a)
            f1 = need(x1, guess)
        else:
            a, x1, f1 = x1, x2, f2
            x2 = a + g * (b - a)
            f2 = need(x2, guess)
    u_best = min((x for x in cache if a <= x <= b), key=lambda x: (need(x), x))
    at_bound = bool(u_best - u[0] <= tol or u[-1] - u_best <= tol)
    best = cache[u_best]  # within INNER_RTOL (tighter than rtol) of the target, where reachable so
    T = math.exp(u_best)
    msg = best.message + f"; least amplitude over T, optimum within {T * period_rtol * 1e6:.3g} us"
    if at_bound:
        msg += f" (at an end of the range {T_lo * 1e6:g} - {T_hi * 1e6:g} us: the optimum may lie outside)"
    monotone = all(r.monotone for r in cache.values())
    if not monotone and best.monotone:
        bad = sorted(x for x in cache if not cache[x].monotone)
        msg += (f"; rho_end(p_m) was not monotone over the search at {len(bad)} scanned period(s), first at "
                f"{math.exp(bad[0]) * 1e6:.4g} us")
    if skipped:
        msg += (f"; {len(skipped)} period(s) skipped (time cap), first at "
                f"{math.exp(min(skipped)) * 1e6:.4g} us")
    return _with_threshold(runs, best, p_max, message=msg, period_bracket=(math.exp(a), math.exp(b)),
                           at_bound=at_bound, monotone=monotone)


def _with_threshold(runs, result, p_max, **changes):
    """``result`` with ``p_m0`` and ``margin`` at its period, the total evaluations and ``changes``."""
    p0 = runs.threshold(result.period, p_max, guess=result.p_m)
    margin = None if p0 is None else p0 / result.p_m - 1.0
    return dataclasses.replace(result, p_m0=p0, margin=margin, evaluations=runs.count, **changes)
