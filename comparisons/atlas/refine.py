"""The atlas refined where it does not resolve itself (issue 28: refine where the interpolation is
unsure, not on a fixed grid): ``atlas --refine``.

Each panel of the atlas (:data:`comparisons.atlas.study.PANELS`) is a plane of the period and one
panel variable, its points a product grid; a cell is the rectangle between two neighbouring
periods and two neighbouring values of the variable. A cell is unresolved where a point at one of
its corners is not predicted by its own neighbours within :data:`lumped.validity.RESOLVED`
(leave-one-out on the atlas, :func:`lumped.validity.leave_one_out`: what the validity calls not
resolved); its centre becomes a point of the atlas (the geometric mean of the two periods, the
mean of the two values), named on the panel as ``refined <panel>``; each further round (``--refine
ROUNDS``) splits a refined cell into its four quadrants and treats them so in turn (:func:`cell_centres`).
The refined points join the
table, the criterion, the interval's calibration and the envelopes like every other point; the
maps, drawn on each panel's grid, leave them out.
"""
import math

from lumped.atlas_data import decrement_of
from lumped.validity import RESOLVED, build, usable

from . import study as at

#: The prefix of a refined point's panel name.
PREFIX = "refined "


def point_key(powder, T_us, r_m_R0, R_c0_R0, fraction, decrement=1.0):
    """A point's identity in :func:`loo_by_point` (its coordinates rounded past the rounding errors
    of their arithmetic; the period in us; the train's decrement, 1 for the endless train the
    panels' cells are made of)."""
    return (powder, round(float(T_us), 6), round(float(r_m_R0), 9), round(float(R_c0_R0), 9),
            round(float(fraction), 9), round(float(decrement), 9))


def loo_by_point(prov, rows, crit):
    """``{(powder, T us, r_m/R0, R_c0/R0, p_m/p_m0*, decrement): |leave-one-out estimate - measured|}``
    of the total at each usable point of ``rows`` (atlas rows, SI), as :func:`lumped.validity.build`
    finds it (``atlas --refine`` gives it the endless train's rows for the endless train's cells, and
    every row, endless and damped, for the damped layers' cells, ``--refine-damped``: a damped scene's
    estimate draws on both)."""
    atlas = build(prov, rows, crit)
    out = {}
    for p in atlas.powders:
        for r, miss in zip(usable(rows, p), atlas.loo[p], strict=True):
            out[point_key(p, float(r["T"]) * 1e6, r["r_m_R0"], r["R_c0_R0"], r["fraction"],
                          decrement_of(r))] = float(miss)
    return out


def centre(T0, T1, y0, y1):
    """A cell's centre: the geometric mean of its periods (rounded to 6 digits, so that the rounds
    find it again), the mean of its values."""
    return float(f"{math.sqrt(T0 * T1):.6g}"), 0.5 * (y0 + y1)


def cell_centres(powders, loo, threshold=RESOLVED, decrement=1.0):
    """The atlas's next refined points: ``[(powder, T us, r_m/R0, R_c0/R0, p_m/p_m0*, (name,))]``
    (and the ``decrement`` last, for a damped layer's: ``decrement`` below 1, the panels of the
    atlas's grid at that decrement, :func:`comparisons.atlas.study.damped_points`, named ``refined
    damped <panel>``).

    A cell of a panel's grid (between neighbouring periods and values) whose centre the atlas lacks
    gets its centre where a corner's leave-one-out miss ``loo`` (:func:`loo_by_point`) exceeds
    ``threshold``. A cell whose centre the atlas holds (refined before) is split into its four
    quadrants, each between a corner and the centre, and each quadrant is treated so in turn, its
    known points the corner and the centre: so every round refines one level deeper where the
    atlas still does not resolve itself. A cell with a point the atlas lacks (a failed point) is
    left as it is."""
    axes = {"r_m_R0": at.RODS, "R_c0_R0": at.SHELLS, "fraction": at.FRACTIONS}
    damped = decrement != 1.0
    out = []
    for p in powders:
        for name, ykey, fixed in at.PANELS:
            Ts, ys = at.panel_periods(name, decrement), axes[ykey]

            def key(T, y, p=p, fixed=fixed, ykey=ykey):
                pt = {**fixed, ykey: y}
                return point_key(p, T, pt["r_m_R0"], pt["R_c0_R0"], pt["fraction"], decrement)

            def walk(T0, T1, y0, y1, known, p=p, fixed=fixed, ykey=ykey, name=name):
                Tc, yc = centre(T0, T1, y0, y1)
                if key(Tc, yc) in loo:  # refined before: one level deeper, in each quadrant
                    for Tk, yk in ((T0, y0), (T0, y1), (T1, y0), (T1, y1)):
                        walk(min(Tk, Tc), max(Tk, Tc), min(yk, yc), max(yk, yc), [(Tk, yk), (Tc, yc)])
                    return
                misses = [loo.get(key(T, y)) for T, y in known]
                if any(m is None for m in misses) or max(misses) <= threshold:
                    return
                pt = {**fixed, ykey: yc}
                point = (p, Tc, float(pt["r_m_R0"]), float(pt["R_c0_R0"]), float(pt["fraction"]),
                         (PREFIX + (at.DAMPED if damped else "") + name,))
                out.append((*point, float(decrement)) if damped else point)

            for T0, T1 in zip(Ts, Ts[1:], strict=False):
                for y0, y1 in zip(ys, ys[1:], strict=False):
                    walk(T0, T1, y0, y1, [(T, y) for T in (T0, T1) for y in (y0, y1)])
    return out
