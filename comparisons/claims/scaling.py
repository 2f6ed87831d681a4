"""The scale laws' claims: thin layers (eq. (13), Fig. 4) and thick shells (eq. (14), Fig. 5)
(docs/model.md, "Scale laws").

Both are limits, so both are judged as limits, on successive pairs of curves towards the limit:
the curves, their periods rescaled by the law, should lie closer than rescaled without the law's
exponent (none, or a linear one: the law's collapses them) and closer for the pair nearest the
limit than for the pair before it (a distance plus its tolerance below the other less its
tolerance); for the thin layer, whose claim names it,
the optimal period's local exponent against the layer thickness ``h0 = R0 - r_m`` should be 1/2
within 2 sigma for the pair nearest the limit.
"""
import math

from .measures import distance, peak, power_fit
from .rods import figure
from .verdict import Part

US = 1e-6
R0 = 10e-3
#: The scale laws' exponent.
EXPONENT = 0.5


#: The exponents the law's rescaling is held against: none, and linear.
RIVALS = (0.0, 1.0)
RIVAL_TEXT = " or ".join(f"{m:g}" for m in RIVALS)


def _pair(a, b, scale_param):
    """Local exponent (or None), the distance of the curves rescaled by the law and the smaller of
    the distances rescaled by :data:`RIVALS`, of two (label, param, Curve, Peak)."""
    (la, pa, ca, ka), (lb, pb, cb, kb) = a, b
    n = None
    if ka is not None and kb is not None:
        n = power_fit([scale_param(pa), scale_param(pb)], [ka.x, kb.x], [ka.u, kb.u])

    def at(m):
        return distance(ca.scaled(scale_param(pa) ** m), cb.scaled(scale_param(pb) ** m))

    rivals = [d for d in (at(m) for m in RIVALS) if d is not None]
    return f"{la} & {lb}", n, at(EXPONENT), min(rivals, key=lambda d: d.max_diff) if rivals else None


def pair_scaling(curves, scale_param, name, exponent_part):
    """``(parts, evidence)`` of a scale law on ``curves`` (``[(label, param, Curve), ...]``, farthest
    from the limit first). Per successive pair: the local exponent of ``T*`` against
    ``scale_param(param)`` and the distance of the two curves with ``T`` divided by
    ``scale_param(param) ** EXPONENT`` (and by the exponents of :data:`RIVALS`). The parts, for the
    pair nearest the limit: the curves rescaled by the law lie closer than rescaled by either rival
    (the law's exponent collapses them, not none or a linear one); closer than the pair before
    (they approach the limit); and, if ``exponent_part``, its exponent is :data:`EXPONENT` within
    2 sigma."""
    ev = {}
    peaks = [(lab, p, c, peak(c)) for lab, p, c in curves]
    for lab, _, _, k in peaks:
        if k is not None:
            ev[f"T_star_us[{lab}]"], ev[f"T_star_u_us[{lab}]"] = k.x / US, k.u / US
            ev[f"rho_star[{lab}]"] = k.y
    pairs = [_pair(a, b, scale_param) for a, b in zip(peaks, peaks[1:], strict=False)]
    for key, n, d, raw in pairs:
        if n is not None:
            ev[f"exponent[{key}]"], ev[f"exponent_sigma[{key}]"] = n.n, n.sigma
        if d is not None:
            ev[f"distance_kg_m3[{key}]"], ev[f"distance_tol_kg_m3[{key}]"] = d.max_diff, d.tol
        if raw is not None:
            ev[f"rival_distance_kg_m3[{key}]"] = raw.max_diff
    ev["exponent_consistent_pairs"] = ", ".join(
        k for k, n, _, _ in pairs if n is not None and abs(n.n - EXPONENT) <= 2 * n.sigma) or "none"
    key, n, d, raw = pairs[-1]
    prev = pairs[-2] if len(pairs) > 1 else None
    law = f"T/{name}^1/2"
    if d is None or raw is None:
        parts = [Part(f"collapse in {law} ({key})", None, "too few overlapping points")]
    else:
        parts = [Part(f"collapse in {law} ({key})", bool(d.max_diff + d.tol < raw.max_diff - raw.tol),
                      f"distance {d.max_diff:.2f} +- {d.tol:.2g} kg/m^3 rescaled, at least "
                      f"{raw.max_diff:.2f} +- {raw.tol:.2g} with exponent {RIVAL_TEXT}")]
    if d is None or prev is None or prev[2] is None:
        parts.append(Part(f"closer towards the limit ({key})", None, "too few overlapping points"))
    else:
        p = prev[2]
        parts.append(Part(f"closer towards the limit ({key})", bool(d.max_diff + d.tol < p.max_diff - p.tol),
                          f"{d.max_diff:.2f} +- {d.tol:.2g} against {p.max_diff:.2f} +- {p.tol:.2g} kg/m^3 "
                          f"for {prev[0]}"))
    if exponent_part:
        lab = f"T* ~ {name}^1/2 ({key})"
        parts.append(Part(lab, None, "no maximum on one of the curves") if n is None else
                     Part(lab, bool(abs(n.n - EXPONENT) <= 2 * n.sigma),
                          f"exponent {n.n:.3f} +- {n.sigma:.3f}"))
    return parts, ev


def thin_layer_scaling(cs):
    """fig4-thin-layer-scaling: Fig. 4's rods as layers ``h0/R0 = 1 - r_m/R0``, thickest first
    (eq. (13): the time scale ``~ sqrt(h0)``)."""
    curves = [(f"h0/R0={1 - pc.param:.3g}", (1 - pc.param) * R0, c) for pc, c in figure(cs, 4)]
    return pair_scaling(curves, lambda h0: h0, "h0", exponent_part=True)


def thick_shell_similarity(cs):
    """fig5-thick-shell-similarity: Fig. 5's shells, thinnest first (no shell left out: its
    ``ln R_c0/R0`` is 0); eq. (14): the time scale ``~ sqrt(ln R_c0/R0)``. The claim is the
    collapse: the optimal period's exponent is evidence, not a part (eq. (14) is approached like
    ``1/ln(R_c/R)``, docs/results.md, so at ``R_c0/R0 = 30`` it is not yet 1/2 to its error)."""
    curves = [(f"R_c0/R0={pc.param:g}", pc.param, c) for pc, c in figure(cs, 5) if pc.param > 1.0]
    return pair_scaling(curves, math.log, "ln(R_c0/R0)", exponent_part=False)
