"""The atlas refined where it does not resolve itself (issue 28: refine where the interpolation is
unsure, not on a fixed grid): ``atlas --refine``.

Each panel of the atlas (:data:`comparisons.atlas.study.PANELS`) is a plane of the period and one
panel variable, its points a product grid; a cell is the rectangle between two neighbouring
periods and two neighbouring values of the variable. A cell is unresolved where a point at one of
its corners is not predicted by its own neighbours within :data:`lumped.validity.RESOLVED`
(leave-one-out on the atlas, :func:`lumped.validity.leave_one_out`: what the validity calls not
resolved); its centre becomes a point of the atlas (the geometric mean of the two periods, the
mean of the two values), named on the panel as ``refined <panel>``. The refined points join the
table, the criterion, the interval's calibration and the envelopes like every other point; the
maps, drawn on each panel's grid, leave them out.
"""
import math

from lumped.validity import RESOLVED, build, usable

from . import study as at

#: The prefix of a refined point's panel name.
PREFIX = "refined "


def _key(powder, T_us, r_m_R0, R_c0_R0, fraction):
    return (powder, round(float(T_us), 6), round(float(r_m_R0), 9), round(float(R_c0_R0), 9),
            round(float(fraction), 9))


def loo_by_point(prov, rows, crit):
    """``{(powder, T us, r_m/R0, R_c0/R0, p_m/p_m0*): |leave-one-out estimate - measured|}`` of the
    total at each usable point of ``rows`` (atlas rows, SI), as :func:`lumped.validity.build` finds it."""
    atlas = build(prov, rows, crit)
    out = {}
    for p in atlas.powders:
        for r, miss in zip(usable(rows, p), atlas.loo[p], strict=True):
            out[_key(p, float(r["T"]) * 1e6, r["r_m_R0"], r["R_c0_R0"], r["fraction"])] = float(miss)
    return out


def cell_centres(powders, loo, threshold=RESOLVED):
    """The atlas's refined points: ``[(powder, T us, r_m/R0, R_c0/R0, p_m/p_m0*, (name,))]``, the
    centre of every cell with a corner whose leave-one-out miss ``loo`` (:func:`loo_by_point`)
    exceeds ``threshold``; a cell with a corner the atlas lacks (a failed point) is left as it is."""
    axes = {"r_m_R0": at.RODS, "R_c0_R0": at.SHELLS, "fraction": at.FRACTIONS}
    out = []
    for p in powders:
        for name, ykey, fixed in at.PANELS:
            Ts, ys = at.panel_periods(name), axes[ykey]

            def miss(T, y, p=p, fixed=fixed, ykey=ykey):
                pt = {**fixed, ykey: y}
                return loo.get(_key(p, T, pt["r_m_R0"], pt["R_c0_R0"], pt["fraction"]))

            for T0, T1 in zip(Ts, Ts[1:], strict=False):
                for y0, y1 in zip(ys, ys[1:], strict=False):
                    corners = [miss(T, y) for T in (T0, T1) for y in (y0, y1)]
                    if any(m is None for m in corners) or max(corners) <= threshold:
                        continue
                    pt = {**fixed, ykey: 0.5 * (y0 + y1)}
                    T = float(f"{math.sqrt(T0 * T1):.6g}")
                    out.append((p, T, float(pt["r_m_R0"]), float(pt["R_c0_R0"]), float(pt["fraction"]),
                                (PREFIX + name,)))
    return out
