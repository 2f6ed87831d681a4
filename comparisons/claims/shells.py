"""The shell's claims (Fig. 6) and the threshold's minimum (Fig. 1).

Fig. 6's contrast: at the optimal period ``T*`` (curves 1, 1') a shell lowers ``rho_end``
"sharply", at a longer one (2, 2') it has a "slight" maximum. Both words are judged against the
other curve of the same powder: sharp = the fall over the whole range of ``Delta0`` exceeds the
long-period curve's change over it; slight = the maximum stands above the higher end of its curve
by less than the ``T*`` curve falls. "Near 0.2 R0" is the interval of the published digit
(:func:`comparisons.claims.verdict.published_interval`); "near 29 us" the tolerance of
:data:`NEAR_PUBLISHED_T`.
"""
import numpy as np

from .measures import peak, rises
from .rods import ended, figure
from .verdict import Part, overlaps, published_interval

US = 1e-6
R0 = 10e-3
#: How near the published period of ``p_m0``'s minimum the model's must lie: the tolerance the lumped
#: model's reproduction of the published extrema is held to (docs/results.md, section 1).
NEAR_PUBLISHED_T = 1.5 * US
#: The minimum of ``p_m0(T)`` as published (docs/model.md): ``~29 us`` (AM), ``~21 us`` (alpha-AM).
THRESHOLD_MINIMUM = {"AM": (29 * US - NEAR_PUBLISHED_T, 29 * US + NEAR_PUBLISHED_T),
                     "alpha-AM": (21 * US - NEAR_PUBLISHED_T, 21 * US + NEAR_PUBLISHED_T)}
#: Fig. 6's slight maximum "near Delta0 = 0.2 R0".
SLIGHT_MAX = published_interval(0.2 * R0, 0.1 * R0)


def _by_powder(cs, n):
    out = {}
    for pc, c in figure(cs, n):
        out.setdefault(pc.powder, []).append((pc, c))
    return out


def _change(c):
    """``(y_first - y_last, its error)``."""
    v = c.valid()
    return float(v.y[0] - v.y[-1]), float(v.err[0] + v.err[-1])


def thin_shell_best(cs):
    """fig6-thin-shell-best, per powder: (a) no point of its two curves exceeds ``rho_end`` of the
    ``T*`` curve at ``Delta0 = 0`` beyond the errors; (b) the ``T*`` curve never rises beyond the
    errors and falls over the range by more than the long-period curve changes (both less their
    errors)."""
    parts, ev = [], {}
    for powder, ((pc1, c1), (pc2, c2)) in _by_powder(cs, 6).items():
        v1, v2 = c1.valid(), c2.valid()
        lab = f"{powder} T = {pc1.param / US:g} us"
        if v1.x.size < 2 or v1.x[0] != R0 or v2.x.size < 2:
            parts += [Part(f"{lab}: densest at Delta0 = 0", None, "no value at Delta0 = 0"),
                      Part(f"{lab}: falls sharply", None, "too few points")]
            continue
        y0, e0 = v1.y[0], v1.err[0]
        ys, es = np.r_[v1.y[1:], v2.y], np.r_[v1.err[1:], v2.err]
        k = int(np.argmax(ys - es))
        best = bool(ys[k] - es[k] <= y0 + e0)
        fall, fall_e = _change(c1)
        other, other_e = _change(c2)
        up = rises(v1.x, v1.y, v1.err)
        where = ", ".join(f"{(a - R0) * 1e3:g}->{(b - R0) * 1e3:g} mm" for a, b, _ in up)
        sharp = bool(not up and fall - fall_e > abs(other) + other_e)
        ev.update({f"rho_at_0[{powder}]": y0, f"best_other[{powder}]": float(ys[k]),
                   f"fall_kg_m3[{powder}]": fall, f"long_period_change_kg_m3[{powder}]": -other})
        xs = np.r_[v1.x[1:], v2.x]
        parts.append(Part(f"{lab}: densest at Delta0 = 0", best,
                          f"{y0:.1f} kg/m^3 at 0 against at most {ys[k]:.1f} (at Delta0 = "
                          f"{(xs[k] - R0) * 1e3:g} mm)"))
        parts.append(Part(f"{lab}: falls sharply", sharp,
                          (f"rises {where}; " if up else "") + f"falls {fall:.1f} kg/m^3 over the range, the "
                          f"T = {pc2.param / US:g} us curve changes {-other:+.1f}"))
    return parts, ev


def slight_max(cs):
    """fig6-slight-max, per powder, on the long-period curve: (a) an interior maximum; (b) its
    ``Delta0`` within its uncertainty of the published ``0.2 R0`` (0.15 .. 0.25 R0); (c) slight:
    its height above the higher end is less than the fall of the ``T*`` curve."""
    parts, ev = [], {}
    for powder, ((_, c1), (pc2, c2)) in _by_powder(cs, 6).items():
        lab = f"{powder} T = {pc2.param / US:g} us"
        p = peak(c2)
        if p is None:
            parts.append(Part(lab, None, "too few points"))
            continue
        d, u = (p.x - R0), p.u
        near = overlaps(d, u, (SLIGHT_MAX[0], SLIGHT_MAX[1]))
        height = min(p.rise_left, p.rise_right)
        fall, _ = _change(c1)
        slight = height < fall
        ev.update({f"Delta0_star_R0[{powder}]": d / R0, f"Delta0_star_u_R0[{powder}]": u / R0,
                   f"height_kg_m3[{powder}]": height, f"interior[{powder}]": p.interior})
        parts.append(Part(lab, bool(p.interior and near and slight),
                          f"max {p.y:.1f} kg/m^3{ended(c2, p)} at Delta0 = {d / R0:.3g} +- {u / R0:.2g} R0 "
                          f"({'interior' if p.interior else 'at an end'}), {height:.1f} kg/m^3 above the "
                          f"higher end, the T* curve falls {fall:.1f}"))
    return parts, ev


def threshold_minimum(cs):
    """fig1-threshold-minimum, per powder: ``p_m0(T)`` has an interior minimum whose period, within
    its uncertainty, meets the published one's interval."""
    parts, ev = [], {}
    for pc, c in figure(cs, 1):
        p = peak(c, "min")
        lab = pc.powder
        if p is None:
            parts.append(Part(lab, None, "too few points"))
            continue
        want = THRESHOLD_MINIMUM[pc.powder]
        near = overlaps(p.x, p.u, want)
        ev.update({f"T_min_us[{lab}]": p.x / US, f"T_min_u_us[{lab}]": p.u / US,
                   f"p_m0_min_GPa[{lab}]": p.y / 1e9, f"interior[{lab}]": p.interior})
        parts.append(Part(lab, bool(p.interior and near),
                          f"min {p.y / 1e9:.3f} GPa at T = {p.x / US:.1f} +- {p.u / US:.1f} us "
                          f"({'interior' if p.interior else 'at an end of the grid'}; published "
                          f"{want[0] / US:g}..{want[1] / US:g} us)"))
    return parts, ev
