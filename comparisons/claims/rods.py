"""The rod's claims (Figs. 3 and 4): what a rod does to ``rho_end``.

Each function takes one model's curves ``{(figure, index): (PaperCurve, Curve)}`` and returns
``(parts, evidence)`` (:mod:`comparisons.claims.verdict`).
"""
import numpy as np

from .measures import peak, power_fit, rises
from .verdict import Part

R0 = 10e-3
US = 1e-6
#: The small-rod range of Fig. 3's claim: ``r_m/R0`` up to this (the grid's first points).
SMALL_ROD = 0.15
#: The exponent that decides between a linear term (exponent 1) and none (a quadratic leading term,
#: exponent 2, lowered by its logarithm: ``r_m^2 ln r_m``, docs/results.md): their midpoint.
LINEAR_OR_NOT = 1.5


def figure(cs, n):
    """The (PaperCurve, Curve) pairs of figure ``n``, by the curve's parameter."""
    return sorted((v for k, v in cs.items() if k[0] == n), key=lambda pc: pc[0].param)


def ended(c, p):
    """`` (how the point ended)`` for a flagged extreme point (recompacting, creep), else ``""``."""
    f = c.valid().flags[p.index]
    return f" ({f})" if f else ""


def _peak_err(c, p):
    return float(c.valid().err[p.index])


def no_rod_best(cs):
    """fig4-no-rod-best: the no-rod curve has the highest maximum; each rod lowers it (beyond the
    two maxima's errors) and moves it to a shorter period (the periods that could be either
    maximum within the errors do not overlap)."""
    curves = figure(cs, 4)
    (_, c0), rods = curves[0], curves[1:]
    p0 = peak(c0)
    ev = {}
    if p0 is not None:
        ev.update({"T_star_us[0]": p0.x / US, "T_star_u_us[0]": p0.u / US, "rho_star[0]": p0.y})
    parts = []
    for pc, c in rods:
        p = peak(c)
        lab = f"r_m/R0 = {pc.param:g}"
        if p is None or p0 is None:
            parts.append(Part(lab, None, "too few points"))
            continue
        e0, e = _peak_err(c0, p0), _peak_err(c, p)
        lower = p.y + e < p0.y - e0
        shorter = p.x_hi < p0.x_lo
        ev.update({f"T_star_us[{pc.param:g}]": p.x / US, f"T_star_u_us[{pc.param:g}]": p.u / US,
                   f"rho_star[{pc.param:g}]": p.y})
        parts.append(Part(lab, bool(lower and shorter),
                          f"max {p.y:.1f}{ended(c, p)} vs {p0.y:.1f}{ended(c0, p0)} kg/m^3 +- {e + e0:.2g} "
                          f"at T* {p.x / US:.3g} "
                          f"(could be {p.x_lo / US:.3g}..{p.x_hi / US:.3g}) vs {p0.x / US:.3g} us "
                          f"({p0.x_lo / US:.3g}..{p0.x_hi / US:.3g})"))
    return parts, ev


def falls_with_rod(cs):
    """fig4-falls-with-rod: at each grid period ``T >= T*`` (the no-rod maximum's vertex),
    ``rho_end`` over the rods never rises beyond the two points' errors and falls overall from
    the no-rod value to the thinnest layer's beyond their errors."""
    curves = figure(cs, 4)
    p0 = peak(curves[0][1])
    if p0 is None:
        return [Part("T >= T*", None, "no maximum without a rod")], {}
    rods = np.array([pc.param for pc, _ in curves])
    ev = {"T_star_us": p0.x / US}
    parts, worst = [], (0.0, None)
    for T in curves[0][1].x:
        if T < p0.x:
            continue
        ys, es = [], []
        for _, c in curves:
            k = int(np.argmin(np.abs(c.x - T)))
            ok = abs(c.x[k] - T) <= 1e-9 * T and np.isfinite(c.y[k])
            ys.append(c.y[k] if ok else np.nan)
            es.append(c.err[k] if ok else np.nan)
        ys, es = np.array(ys), np.array(es)
        have = np.isfinite(ys)
        at = ("T", T / US, "us")
        if have.sum() < 2:
            parts.append(Part(f"T = {T / US:.3g} us", None, "fewer than two rods with a value", at))
            continue
        up = rises(rods[have], ys[have], es[have])
        y, e = ys[have], es[have]
        falls = y[0] - y[-1] > e[0] + e[-1]
        for a, b, r in up:
            if r > worst[0]:
                worst = (r, f"T = {T / US:.3g} us, r_m/R0 {a:g} -> {b:g}")
        why = (f"rises {', '.join(f'{a:g}->{b:g} by {r:.2g}' for a, b, r in up)} kg/m^3" if up else
               f"falls {y[0]:.1f} -> {y[-1]:.1f} kg/m^3" if falls else "no fall beyond the errors")
        parts.append(Part(f"T = {T / US:.3g} us", bool(not up and falls), why, at))
    ev["largest_rise_kg_m3"] = worst[0]
    ev["largest_rise_at"] = worst[1] or "-"
    ev["periods_checked"] = len(parts)
    return parts, ev


def weak_small_rod(cs):
    """fig3-weak-small-rod: on each curve of Fig. 3, ``d(r_m) = rho_end(r_m) - rho_end(0)`` for
    ``0 < r_m/R0 <= SMALL_ROD`` has no linear term: the exponent of ``|d| ~ r_m^n`` fitted to the
    points where ``d`` exceeds the errors is nearer 2 than 1 (``n - 2 sigma > LINEAR_OR_NOT``;
    ``n + 2 sigma < LINEAR_OR_NOT``: a linear term; between: undecided); or no point departs from
    ``rho_end(0)`` beyond the errors (no dependence at all)."""
    parts, ev = [], {}
    for pc, c in figure(cs, 3):
        v = c.valid()
        lab = f"{pc.powder} T = {pc.param / US:g} us"
        if v.x.size < 3 or v.x[0] != 0.0:
            parts.append(Part(lab, None, "no value at r_m = 0 or too few points"))
            continue
        small = (v.x > 0) & (v.x <= SMALL_ROD * R0 * (1 + 1e-9))
        d = v.y[small] - v.y[0]
        e = v.err[small] + v.err[0]
        sig = np.abs(d) > e
        key = f"{pc.powder}@{pc.param / US:g}us"
        ev[f"max_abs_change[{key}]"] = float(np.max(np.abs(d))) if d.size else float("nan")
        if sig.sum() < 2:
            parts.append(Part(lab, True, f"no change beyond the errors up to r_m/R0 = {SMALL_ROD:g}"))
            continue
        alt = None if v.y_alt is None else np.abs(v.y_alt[small] - v.y_alt[0])[sig]
        fit = power_fit(v.x[small][sig], np.abs(d[sig]), e[sig], alt)
        ev[f"exponent[{key}]"] = fit.n
        ev[f"exponent_sigma[{key}]"] = fit.sigma
        holds = (True if fit.n - 2 * fit.sigma > LINEAR_OR_NOT else
                 False if fit.n + 2 * fit.sigma < LINEAR_OR_NOT else None)
        parts.append(Part(lab, holds, f"|d| ~ r_m^{fit.n:.2f} +- {fit.sigma:.2f} over {fit.points} points"))
    return parts, ev


def short_period_max(cs):
    """fig3-short-period-max: on each powder's short-period curve of Fig. 3 (1, 1'), ``rho_end(r_m)``
    has an interior maximum (above both ends beyond the errors), and falls from it to
    ``r_m/R0 -> 1`` faster than it rose from ``r_m = 0`` (mean slopes, the fall's reduced and the
    rise's increased by their errors)."""
    parts, ev = [], {}
    by_powder = {}
    for pc, c in figure(cs, 3):
        by_powder.setdefault(pc.powder, []).append((pc, c))
    for powder, pcs in by_powder.items():
        pc, c = pcs[0]  # the shortest period
        lab = f"{powder} T = {pc.param / US:g} us"
        p = peak(c)
        if p is None:
            parts.append(Part(lab, None, "too few points"))
            continue
        v = c.valid()
        dx_rise, dx_fall = p.x - v.x[0], v.x[-1] - p.x
        rise = (p.rise_left + p.tol_left) / dx_rise if dx_rise > 0 else float("inf")
        fall = (p.rise_right - p.tol_right) / dx_fall if dx_fall > 0 else 0.0
        key = f"{powder}@{pc.param / US:g}us"
        ev.update({f"x_star[{key}]": p.x / R0, f"x_star_u[{key}]": p.u / R0, f"rho_star[{key}]": p.y,
                   f"rise_slope[{key}]": rise * R0, f"fall_slope[{key}]": fall * R0})
        parts.append(Part(lab, bool(p.interior and fall > rise),
                          f"max {p.y:.1f} kg/m^3{ended(c, p)} at r_m/R0 = {p.x / R0:.3g} +- {p.u / R0:.2g} "
                          f"({'interior' if p.interior else 'not interior'}); rises {p.rise_left:.1f}, "
                          f"falls {p.rise_right:.1f} kg/m^3; slopes (per R0) {rise * R0:.3g} up, "
                          f"{fall * R0:.3g} down"))
    return parts, ev
