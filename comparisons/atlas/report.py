"""The validity atlas's report (:mod:`comparisons.atlas.study`, :mod:`comparisons.atlas.criterion`):
``report.md``, its prose written from the measured numbers, with the plots of
:mod:`comparisons.atlas.plots`."""
import math

import numpy as np

from .. import report as rep
from ..crosscheck.causes import CAUSES, MEANING
from . import study as at
from .criterion import THRESHOLD


def names(gs):
    return gs[0] if len(gs) == 1 else ", ".join(gs[:-1]) + " and " + gs[-1]


# -- prose from the numbers ---------------------------------------------------------------------
def trusted(r):
    return max(abs(float(r[f"rel_diff_{c}"])) for c in CAUSES) <= THRESHOLD


def ranges(values):
    """Sorted values as text (``a``, ``a - b``) of runs of consecutive grid values."""
    return ", ".join(f"{a:g}" if a == b else f"{a:g}-{b:g}" for a, b in values)


def panel_text(rows, powder, name, ykey, yname):
    """Where a panel's points are trusted: for each y value the periods (us) with all three causes
    within 1 %, and the dominant cause of the others."""
    mine = [r for r in rows if r["powder"] == powder and name in r["panels"].split(";")]
    if not mine:
        return None
    Ts = sorted({float(r["T"]) for r in mine})
    parts = []
    for yv in sorted({float(r[ykey]) for r in mine}):
        ok = [Ts.index(float(r["T"])) for r in mine if float(r[ykey]) == yv and trusted(r)]
        runs, start = [], None
        for i in range(len(Ts) + 1):
            if i in ok and start is None:
                start = i
            if i not in ok and start is not None:
                runs.append((Ts[start] * 1e6, Ts[i - 1] * 1e6))
                start = None
        parts.append(f"{yname} {yv:g}: " + (f"T = {ranges(runs)} us" if runs else "none"))
    n_ok = sum(trusted(r) for r in mine)
    dom = {}
    for r in mine:
        if not trusted(r):
            dom[r["dominant_cause"]] = dom.get(r["dominant_cause"], 0) + 1
    why = ", ".join(f"{c} at {n}" for c, n in sorted(dom.items(), key=lambda kv: -kv[1]))
    return (f"**{powder}, {name}**: within 1 % at {n_ok} of {len(mine)} points; " + "; ".join(parts)
            + (f". Elsewhere the dominant cause is {why} point(s)." if why else "."))


def engineer_text(rows, crit):
    """A few sentences: where the lumped number may be trusted to 1 %, and why not elsewhere."""
    n = len(rows)
    ok = [r for r in rows if trusted(r)]
    dom = {c: sum(r["dominant_cause"] == c for r in rows if not trusted(r)) for c in CAUSES}
    worst = {c: max(rows, key=lambda r: abs(float(r[f"rel_diff_{c}"]))) for c in CAUSES}
    out = [f"Of {n} atlas points the lumped end density is within 1 % of the field model's at {len(ok)} "
           f"({100 * len(ok) / max(n, 1):.0f} %)."]
    for c in sorted(CAUSES, key=lambda c: -dom[c]):
        b = crit["causes"][c]
        w = worst[c]
        out.append(f"{c.capitalize()} is the main reason at {dom[c]} of the other points ({MEANING[c]}). "
                   f"Its size is decided by {names(b['groups'])} (the 1 % boundary "
                   f"misclassifies {100 * b['misclassified_test']:.1f} % of the held-out points); at worst "
                   f"{100 * float(w[f'rel_diff_{c}']):+.1f} % ({w['powder']}, "
                   f"T = {float(w['T']) * 1e6:.3g} us, r_m/R0 = {float(w['r_m_R0']):g}, "
                   f"R_c0/R0 = {float(w['R_c0_R0']):g}, p_m/p_m0* = {float(w['fraction']):g}).")
    cb = crit["combined"]
    out.append(f"The combined rule (all three within 1 %) misclassifies "
               f"{100 * cb['misclassified_test']:.1f} % of the {crit['points']['test']} held-out points; it "
               f"would trust {cb['false_trust_test']} of them wrongly.")
    return " ".join(out)


def convergence_text(rows):
    """How converged the atlas is: the change between its two meshes and the stiff limit."""
    def q(key):
        v = np.array([float(r[key]) for r in rows if math.isfinite(float(r[key]))])
        return (float(np.median(v)), float(v.max())) if v.size else (math.nan, math.nan)

    parts = [f"{what} median {100 * q(k)[0]:.2g} %, at most {100 * q(k)[1]:.2g} %"
             for what, k in (("train", "conv_train"), ("one pulse", "conv_one"),
                             ("stiff limit", "conv_stiff"))]
    scales = sorted({float(r["stiff_scale"]) for r in rows})
    unconv = sum(str(r["stiff_converged"]).lower() not in ("true", "1") for r in rows)
    return ("Mesh change between the two meshes (|fine - coarse| / lumped, the size of the first-order "
            "correction: the extrapolated values' error is about this again): " + "; ".join(parts)
            + f". Stiff limit at elastic scales {', '.join(f'{s:g}' for s in scales)}; not shown converged "
            f"at {unconv} point(s).")


def write_report(directory, prov, rows, panel_rows, crit, powders, maps, extra, sweep, args):
    r = rep.Report("Validity atlas of the lumped model: the FE-lumped difference by cause", prov)
    amps = ", ".join(f"{p} {a / 1e9:.3f} GPa" for p, a in prov["p_m0_star"].items())
    r.para(f"Each point: the split of (FE - lumped) / lumped by cause (uniformity: stiff-limit FE against "
           "lumped, one pulse; elastic: the elastic FE on one pulse less that; recompaction: the endless "
           f"train less one pulse), the FE at {args.elements // 2} and {args.elements} powder elements "
           "across a thick layer (the same element size across thinner ones, at least 2 and 4), explicit, "
           f"extrapolated at first order; R0 = 10 mm; p_m0* (the powder's least threshold): {amps}; the "
           f"(T, r_m/R0) and (T, R_c0/R0) panels at p_m = {at.FRACTION:g} p_m0*, one more (T, r_m/R0) panel "
           f"with the shell at {at.LOW:g} p_m0*"
           + ("; the grid again for damped trains at the decrements "
              f"{', '.join(map(str, prov['decrements']))} (panels 'damped ...': in the criterion and the "
              "interpolation, not mapped, "
              + ("refined" if prov.get("refined_damped") else "not refined") + ")"
              if prov.get("decrements") else "") + f". {len(rows)} points, "
           f"{sum(x['status'] != 'ok' for x in rows)} failed; this run: " + "; ".join(sweep.lines()) + ".")
    if not panel_rows:
        r.para("No point finished: nothing to report.")
        r.write(directory)
        return
    r.heading("Where the lumped number may be trusted to 1 %")
    r.para(engineer_text(panel_rows, crit))
    for p in powders:
        for name, ykey, _ in at.PANELS:
            t = panel_text(panel_rows, p, name, ykey, {"r_m_R0": "r_m/R0", "R_c0_R0": "R_c0/R0",
                                                          "fraction": "p_m/p_m0*"}[ykey])
            if t:
                r.para(t)
    r.heading("The criterion")
    rows_c = [[c, ", ".join(b["groups"]), b["beyond_threshold"], f"{100 * b['cv_error']:.1f} %",
               f"{100 * b['misclassified_train']:.1f} %", f"{100 * b['misclassified_test']:.1f} %"]
              for c, b in crit["causes"].items()]
    cb = crit["combined"]
    rows_c.append(["all three within 1 %", "-", "-", "-", f"{100 * cb['misclassified_train']:.1f} %",
                   f"{100 * cb['misclassified_test']:.1f} %"])
    r.table(["cause", "groups that decide it", "points beyond 1 %", "cross-validation", "misclassified (fit)",
             "misclassified (held out)"], rows_c)
    r.para(f"Fitted on {crit['points']['train']} points, validated on {crit['points']['test']} held-out "
           "points (a fixed quarter of the atlas by a hash of the coordinates). Each boundary is a quadric "
           "in the coordinates of its two or three groups (log10; log10(1 + x) for shell_transit and "
           "mass_ratio), criterion.json holds its coefficients; lumped.groups defines the groups.")
    it = crit["interpolation"]
    r.para(f"The lumped model's validity (lumped.validity: the parts interpolated in the six groups) from "
           f"an atlas of the training points alone places {it['in_domain']} of the {it['held_out']} held-out "
           "points in its domain; there its estimate is off the measured part by (median / 90th percentile) "
           + "; ".join(f"{c} {100 * it[c]['median']:.2g} % / {100 * it[c]['p90']:.2g} %" for c in CAUSES)
           + f", and puts {100 * it['misclassified']:.1f} % of them on the wrong side of 1 % (all three "
           f"within it or not; it would trust {it['false_trust']} wrongly): the lumped model's own "
           "statement of its validity is this interpolation, the boundaries above are its explanation.")
    mt = crit.get("metric")
    if mt:
        r.para("The distance it searches and weighs the nearest points by weights the groups' standardized "
               "coordinates: " + ", ".join(f"{g} x{w:g}" for g, w in mt["weights"].items())
               + " (chosen on the training points: the 90th percentile of the leave-one-out miss of the "
               f"total {100 * mt['loo_p90_train']['unweighted']:.2g} % unweighted, "
               f"{100 * mt['loo_p90_train']['weighted']:.2g} % weighted; criterion.json, metric).")
    iv = it.get("interval")
    if iv:
        r.para(f"Its spread (the largest difference between the estimate and the totals of the points it "
               f"interpolates) is made a {100 * iv['level']:.0f} % interval by a factor {iv['factor']:.3g}: "
               f"the split-conformal quantile of |estimate - measured| / spread over the "
               f"{iv['calibration_points']} held-out points in the domain (criterion.json, "
               "interpolation.interval; lumped.validity multiplies its spread by it).")
    r.figure("atlas_collapse.png", "Each cause in its first two groups with the fitted 1 % boundary (top), "
                                   "and against the criterion's score, the combination of its groups the "
                                   "boundary is (bottom)")
    r.heading("How converged the atlas is")
    r.para(convergence_text(panel_rows))
    r.heading("Maps")
    for f in maps:
        r.figure(f, f"{f[:-4]}: the three causes (1 % and 5 % contours), the FE porosity spread, the "
                    "dominant cause")
    for f in extra[1:]:
        r.figure(f, "The paper's curves (lumped) with FE points (extrapolated)")
    r.write(directory)
