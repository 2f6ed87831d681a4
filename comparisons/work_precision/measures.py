"""The work-precision study's measures of its series: the FE reference (Richardson extrapolation
of the series with the smaller estimated error), observed orders, the cheapest run to a tolerance
and the explicit/implicit crossover."""
import math
from itertools import pairwise

import numpy as np

TOLERANCES = (1e-2, 1e-3, 1e-4)


#: The lumped model's reference tolerance (its error: the change from 10 x this)
RTOL_REF = 1e-13


def reference(*series):
    """(value, error, which): Richardson of the three finest levels of the series with the
    smallest estimated error (a series of two: its finest, with their difference as the error)."""
    from fem.refine import richardson

    best = None
    for rows in series:
        if len(rows) < 2:
            continue
        if len(rows) == 2:  # no order to extrapolate with: the finer, the change as its error
            fine, change = rows[-1]["rho_end"], abs(rows[-1]["rho_end"] - rows[-2]["rho_end"])
            cand = (fine, change, f"{rows[-1]['model']} (finest of two)")
            if best is None or change < best[1]:
                best = cand
            continue
        ex = richardson([r["rho_end"] for r in rows])
        cand = (ex.value, ex.error, f"{rows[0]['model']} ({ex.kind}, order {ex.order:.2f})"
                if ex.order is not None else f"{rows[0]['model']} ({ex.kind})")
        if best is None or ex.error < best[1]:
            best = cand
    return best


def orders(rows):
    """Observed orders between successive levels: log(e_k / e_{k+1}) / log(ratio)."""
    out = [None] if rows else []
    for a, b in pairwise(rows):
        if a["error"] > 0 and b["error"] > 0:
            ratio = (b["elements_powder"] / a["elements_powder"]) if a.get("elements_powder") else 10.0
            if a["knob"] == "rtol":
                ratio = a["value"] / b["value"]
            elif a["knob"] == "dt":  # the step, not the mesh refined alongside it, sets the order
                ratio = a["dt"] / b["dt"]
            out.append(math.log(a["error"] / b["error"]) / math.log(ratio))
        else:
            out.append(None)
    return out


def cheapest(rows, tol):
    ok = [r for r in rows if r["error"] <= tol]
    return min(ok, key=lambda r: r["runtime_s"]) if ok else None


def crossover(expl, impl):
    """Cost ratio implicit / explicit at equal error (log-log interpolation of run time against
    error at the errors both reach); None where their ranges do not overlap."""
    def curve(rows):
        e = np.array([r["error"] for r in rows])
        t = np.array([r["runtime_s"] for r in rows])
        ok = e > 0
        return np.log(e[ok]), np.log(t[ok])

    if len(expl) < 2 or len(impl) < 2:
        return None
    le, te = curve(expl)
    li, ti = curve(impl)
    lo, hi = max(le.min(), li.min()), min(le.max(), li.max())
    if lo > hi:
        return None
    e = 0.5 * (lo + hi)
    ie, ii = np.argsort(le), np.argsort(li)
    return {"error": float(math.exp(e)),
            "ratio": float(math.exp(np.interp(e, li[ii], ti[ii]) - np.interp(e, le[ie], te[ie])))}


def winners(expl, impl):
    """{tolerance: (integrator, its run time, the other's run time or None)} of the cheaper FE
    integrator to reach each of :data:`TOLERANCES` (None where neither does)."""
    out = {}
    for tol in TOLERANCES:
        ce, ci = cheapest(expl, tol), cheapest(impl, tol)
        if ce is None and ci is None:
            out[f"{tol:g}"] = None
        elif ci is None or (ce is not None and ce["runtime_s"] <= ci["runtime_s"]):
            out[f"{tol:g}"] = ("explicit", ce["runtime_s"], None if ci is None else ci["runtime_s"])
        else:
            out[f"{tol:g}"] = ("implicit", ci["runtime_s"], None if ce is None else ce["runtime_s"])
    return out
