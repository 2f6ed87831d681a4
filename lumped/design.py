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

import numpy as np

from base import units
from base.checks import Number
from base.errors import InputError

from .amplitude import (
    JSON_KEYS,
    MONOTONE_RTOL,
    P_M0_RTOL,
    P_MAX,
    CountedRuns,
    DesignError,
    DesignResult,
    amplitude_for,
    check_period,
    check_target,
    search_amplitude,
)
from .cost import run_weight
from .scene import Scene
from .sections import AMPLITUDE_MAX
from .solver import Prepared

__all__ = ["JSON_KEYS", "MONOTONE_RTOL", "P_M0_RTOL", "INNER_RTOL", "CountedRuns", "DesignError",
           "DesignResult", "amplitude_for", "optimal_pulse", "parse_density", "parse_period"]

#: Density tolerance of the inner amplitude searches of the period search: the least amplitude is
#: flat at the optimum, so it must be known to ~period_rtol^2 to place the optimum to period_rtol.
INNER_RTOL = 1e-9
#: Periods of :func:`optimal_pulse`'s scan, and its default relative tolerance of the optimal period.
N_SCAN = 25
PERIOD_RTOL = 1e-3
#: The options of the period search, read by the one number reader wherever they are given
#: (:func:`optimal_pulse`, ``lumped design --period-rtol``). The least amplitude is flat at the optimum:
#: placing it to ``period_rtol`` needs the amplitudes to ``period_rtol^2``, and they are known to
#: :data:`INNER_RTOL` = 1e-9, so a ``period_rtol`` below 1e-5 resolves nothing more (``1e-300``
#: looped without end: golden-section steps below the round-off of ``ln T``).
PERIOD_RTOL_OPTION = Number("period_rtol", 1e-5, 0.5, hi_open=True,
                            why="the least amplitude is flat at the optimum and known to 1e-9 in density: "
                                "below 1e-5 the period is not resolved any better")
N_SCAN_OPTION = Number("n_scan", 3, 1000, integer=True)
#: Default limit of a design's (or a chart's) estimated lumped runs, each counted by its cost in
#: typical runs (:func:`lumped.cost.run_weight`); ``--max-runs``.
MAX_RUNS = 200_000
MAX_RUNS_OPTION = Number("max_runs", 1.0, inf_ok=True)


def search_runs(tol):
    """Lumped runs of one amplitude (or threshold) search to relative tolerance ``tol``, an upper
    estimate: a bracketing (a few doublings) and a bisection (``log2(1/tol)``); a search that starts
    from its neighbour's answer takes fewer."""
    return 10.0 + math.log2(1.0 / tol)


def optimum_runs(scene, period_range, rtol, period_rtol=PERIOD_RTOL, n_scan=N_SCAN):
    """An upper estimate of :func:`optimal_pulse`'s lumped runs, each counted by its cost
    (:func:`lumped.cost.run_weight`; ``scene`` None: each run as one): a scan of ``n_scan`` periods
    and the golden-section steps down to ``period_rtol``, each an amplitude search to
    ``min(rtol, INNER_RTOL)``."""
    lo, hi = period_range
    cell = 2.0 * math.log(hi / lo) / (n_scan - 1)  # the scan's best cell, in ln T
    golden = math.ceil(math.log(max(cell / period_rtol, 1.0)) / math.log(2.0 / (math.sqrt(5.0) - 1.0)))
    each = search_runs(min(rtol, INNER_RTOL))
    if scene is None:
        return (n_scan + golden) * each
    scan = np.geomspace(lo, hi, n_scan)
    return each * (sum(run_weight(scene, T) for T in scan) + golden * max(run_weight(scene, lo),
                                                                          run_weight(scene, hi)))


def check_runs(n, max_runs, what, drivers):
    """Refuse (:class:`InputError`) ``what`` estimated at ``n`` lumped runs above ``max_runs``,
    naming the estimate and what sets it (``drivers``); returns ``n``."""
    if n > max_runs:
        raise InputError(f"{what} is estimated at {n:.3g} lumped runs ({drivers}; a run at a period far "
                         f"from the motion's inertial time counts as several, by its steps: lumped.cost), "
                         f"more than --max-runs {max_runs:g}; narrow it or raise --max-runs")
    return n


# ---------------------------------------------------------------------------------------------
# quantities at the CLI edge
def parse_density(text: str) -> float:
    """``"3200"`` (kg/m^3), ``"3.2g/cm3"``, ``"3.2 g/cm^3"``, ``"3200kg/m3"`` -> kg/m^3."""
    return units.parse(text, "density", "density", error=InputError)


def parse_period(text: str) -> float:
    """``"29e-6"`` (s), ``"29us"``, ``"0.029ms"`` -> s."""
    return units.parse(text, "time", "period", error=InputError)


def optimal_pulse(scene: Scene, rho: float, *, period_range: tuple[float, float] = (1e-6, 1e-3),
                  period_rtol: float = PERIOD_RTOL, rtol: float = 1e-6, below_threshold: bool = False,
                  n_scan: int = N_SCAN, prepared: Prepared | None = None,
                  p_max: float = AMPLITUDE_MAX, max_runs: float = MAX_RUNS) -> DesignResult:
    """The pulse ``(T, p_m)`` of least amplitude whose end density is ``rho`` (kg/m^3).

    ``p_m(T)`` (from :func:`amplitude_for`'s search, to :data:`INNER_RTOL` in density) is scanned at
    ``n_scan`` log-spaced periods over ``period_range`` (s); the best cell ``[T_(k-1), T_(k+1)]`` is
    narrowed by golden section in ``ln T`` until it is at most ``period_rtol`` wide, so the optimum is
    found to a relative ``period_rtol`` in ``T`` (``period_bracket`` holds it). An optimum at an end of
    the range is reported with ``at_bound``. If the target is reached at no scanned period, the result
    is the densest scanned run (below the threshold if ``below_threshold``), ``reachable`` false.
    A search estimated above ``max_runs`` lumped runs (:func:`optimum_runs`, each counted by its cost)
    is refused before it starts.

    Parameters
    ----------
    scene : Scene
        The scene (a ``sin2`` pulse; its amplitude and period are not used).
    rho : float
        The target end density (kg/m^3).
    period_range : tuple of float
        The periods searched (s).
    period_rtol : float
        Relative width in ``T`` of the final bracket.
    rtol : float
        Relative tolerance in density.
    below_threshold : bool
        Only amplitudes below the threshold ``p_m0(T)``.
    n_scan : int
        Periods of the first scan.
    prepared : Prepared, optional
        A :class:`lumped.solver.Prepared` of ``scene`` to reuse.
    p_max : float
        The largest amplitude tried (Pa).
    max_runs : float
        The most lumped runs the search may cost.

    Returns
    -------
    DesignResult
        ``p_m``, ``period``, ``rho_end``, ``period_bracket``, ``at_bound``, ``reachable`` ...

    Examples
    --------
    >>> import lumped
    >>> scene = lumped.load_scene("scenes/default.toml")
    >>> o = lumped.optimal_pulse(scene, 3000.0, rtol=1e-4, period_rtol=1e-2)
    >>> print(f"T {o.period * 1e6:.1f} us, p_m {o.p_m / 1e9:.3f} GPa, at_bound {o.at_bound}")
    T 41.3 us, p_m 0.499 GPa, at_bound False
    """
    rho = check_target(scene, rho, rtol)
    if scene.pulse.shape != "sin2":
        raise InputError("the period search needs a periodic pulse (shape 'sin2'); a step has no period, a "
                         "trace has its own (give a period to stretch it to)")
    T_lo, T_hi = check_period_range(scene, period_range)
    period_rtol, n_scan = PERIOD_RTOL_OPTION(period_rtol), N_SCAN_OPTION(n_scan)
    p_max, max_runs = P_MAX(p_max), MAX_RUNS_OPTION(max_runs)
    check_runs(optimum_runs(scene, (T_lo, T_hi), rtol, period_rtol, n_scan), max_runs,
               "the period search",
               f"{n_scan} scanned periods in {T_lo * 1e6:g} - {T_hi * 1e6:g} us and the golden-section steps "
               f"to --period-rtol {period_rtol:g}, each an amplitude search to {min(rtol, INNER_RTOL):g}")
    runs = CountedRuns(scene, prepared)
    inner = min(rtol, INNER_RTOL)
    cache, skipped = {}, {}

    def need(u, guess=None):
        """The least amplitude at ``T = exp(u)`` (``inf`` if unreachable or skipped there)."""
        if u not in cache and u not in skipped:
            try:
                cache[u] = search_amplitude(runs, rho, math.exp(u), rtol, below_threshold, p_max,
                                            stop_rtol=inner, guess=guess, threshold=False)
            except DesignError as err:  # a time-capped run: this period is skipped, with the reason
                skipped[u] = str(err)
        if u in skipped:
            return math.inf
        return cache[u].p_m if cache[u].reachable else math.inf

    u = np.linspace(math.log(T_lo), math.log(T_hi), int(n_scan))
    f: list[float] = []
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


def check_period_range(scene, period_range, what="period_range"):
    """``(T_min, T_max)``: two periods ``T_min < T_max``, each checked as the scene's
    ``pulse.period`` is (:func:`lumped.amplitude.check_period`)."""
    try:
        T_lo, T_hi = period_range
    except (TypeError, ValueError):
        raise InputError(f"{what} must be two periods (T_min, T_max) (got {period_range!r})") from None
    T_lo, T_hi = check_period(scene, T_lo, f"{what} T_min"), check_period(scene, T_hi, f"{what} T_max")
    if not T_lo < T_hi:
        raise InputError(f"{what} must be two periods T_min < T_max (got {period_range!r})")
    return T_lo, T_hi


def _with_threshold(runs, result, p_max, **changes):
    """``result`` with ``p_m0`` and ``margin`` at its period, the total evaluations and ``changes``."""
    p0 = runs.threshold(result.period, p_max, guess=result.p_m)
    margin = None if p0 is None else p0 / result.p_m - 1.0
    return dataclasses.replace(result, p_m0=p0, margin=margin, evaluations=runs.count, **changes)
