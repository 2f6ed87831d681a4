"""The search of the FE-verified design (:mod:`comparisons.design.study`) on one mesh: a secant iteration in
``p_m`` on the mesh-corrected FE density, safeguarded by the bracket of the runs so far.

The first step takes a given slope (the lumped model's ``d rho_end / d p_m``), the next ones the
secant through the last two runs; a step that leaves the bracket (or has no positive slope) is
replaced by bisection in ``ln p_m``, a one-sided one by at most a factor 2 (up) or 1/2 (down).
With ``below_threshold`` a run at zero porosity counts as too dense and is never the answer.
"""
import math
from dataclasses import dataclass

#: A bracket narrower than this (relative, in ``p_m``) is closed: the target is not between its ends
#: (the FE's threshold, or a jump of ``rho_end(p_m)``: the end rule's periods).
BRACKET_RTOL = 1e-4


@dataclass(frozen=True)
class Step:
    """One FE evaluation of the search: amplitude, mesh-corrected density, zero porosity reached,
    mesh index, the :class:`comparisons.design.runs.Point`."""

    p_m: float
    rho: float
    zero: bool
    mesh: int
    point: object


def closest(d, k):
    """The search's run on mesh ``k`` closest to the target (zero porosity last if ``below_threshold``),
    the last of equals."""
    hk = [h for h in d.history if h.mesh == k][::-1]
    return min(hk, key=lambda h: (h.zero and d.below_threshold, abs(h.rho / d.rho_target - 1.0)))


def stage_slope(d, k):
    """The secant slope of the last two runs on mesh ``k`` below zero porosity (None if fewer)."""
    good = [h for h in d.history if h.mesh == k and not h.zero]
    if len(good) < 2 or good[-1].p_m == good[-2].p_m:
        return None
    s = (good[-1].rho - good[-2].rho) / (good[-1].p_m - good[-2].p_m)
    return s if s > 0 else None


def secant(d, evaluate, k, slope, stop, max_runs, offset=0.0):
    """Search ``rho(p_m) = d.rho_target`` on mesh ``k`` from the history's points on it: secant
    steps (the first with ``slope``), bisection in ``ln p_m`` where a step leaves the bracket of
    the runs so far (a run at zero porosity counts as too dense when ``d.below_threshold``).
    Returns None once the last run is within ``stop`` (relative) of the target, else why not:
    ``"runs"`` (``max_runs`` used), ``"threshold"`` (the target, plus the mesh's ``offset``, lies in
    the zero-porosity band, or the bracket closed on the FE's zero-porosity threshold), ``"jump"``
    (closed on a jump of ``rho_end(p_m)``)."""
    from fem.result import ZERO_POROSITY_TOL

    target = d.rho_target
    band = d.rho_max * (1.0 - ZERO_POROSITY_TOL)  # this mesh's runs end at zero porosity there
    if target + offset >= band * (1.0 if d.below_threshold else 1.0 + stop):
        return "threshold"

    def g(h):
        return h.rho / target - 1.0

    def too_dense(h):
        return (h.zero and d.below_threshold) or g(h) > 0

    while True:
        hk = [h for h in d.history if h.mesh == k]
        last = hk[-1]
        if abs(g(last)) <= stop and not (last.zero and d.below_threshold):
            return None
        if d.runs.evaluations >= max_runs:
            return "runs"
        lo = max((h.p_m for h in hk if not too_dense(h)), default=None)
        hi = min((h.p_m for h in hk if too_dense(h)), default=None)
        if lo is not None and hi is not None and hi <= lo * (1.0 + BRACKET_RTOL):
            return "threshold" if any(h.zero and h.p_m == hi for h in hk) and d.below_threshold else "jump"
        good = [h for h in hk if not (h.zero and d.below_threshold)]
        s = slope
        if len(good) >= 2 and good[-1].p_m != good[-2].p_m:
            s = (good[-1].rho - good[-2].rho) / (good[-1].p_m - good[-2].p_m)
        base = good[-1] if good else last
        p = base.p_m - (base.rho - target) / s if s and s > 0 and math.isfinite(s) else None
        if lo is not None and hi is not None and hi > lo:
            if p is None or not lo < p < hi:
                p = math.sqrt(lo * hi)
        elif hi is not None:  # all too dense (or out of order): below the least of them
            p = 0.9 * hi if p is None or p >= hi else max(p, 0.5 * hi)
        elif lo is not None:
            p = 1.1 * lo if p is None or p <= lo else min(p, 2.0 * lo)
        evaluate(p, k)
