"""``report.md`` of the claims, written from the numbers of the run (nothing here is a result)."""
import math

from .. import report as rep
from .catalog import CLAIMS, MODELS
from .table import verdict_table

WHAT = {"lumped": "the lumped model under the paper's endless train",
        "fem": "the FE under the endless train (to its own end)",
        "fem_one_pulse": "the FE on one pulse", "lumped_one_pulse": "the lumped model on one pulse"}


def percent(x):
    return "-" if x is None or not math.isfinite(x) else f"{100 * x:.2g} %"


def _cap(s):
    return s[0].upper() + s[1:]


def _minutes(s):
    return f"{s / 60:.1f} min" if s >= 60 else f"{s:.0f} s"


def agreement(verdicts):
    """Sentences: per model the count of each verdict, and the claims where the FE's verdicts
    differ from the lumped model's."""
    out = []
    for m in MODELS:
        counts = {}
        for claim in CLAIMS:
            v = verdicts[claim.id][m].verdict
            counts[v] = counts.get(v, 0) + 1
        counted = ", ".join(f"{n} {k.replace('_', ' ')}" for k, n in sorted(counts.items()))
        out.append(f"{_cap(WHAT[m])}: {counted}.")
    for m in ("fem", "fem_one_pulse"):
        diff = [c.id for c in CLAIMS if verdicts[c.id][m].verdict != verdicts[c.id]["lumped"].verdict]
        out.append(f"Where {WHAT[m]} judges otherwise than the lumped model: "
                   + (", ".join(f"`{d}`" for d in diff) if diff else "nowhere") + ".")
    return " ".join(out)


def numerics_text(computed, conv, grid_info):
    """The meshes, the FE's mesh change over the points, its ends and refusals, the lumped creep."""
    lines = [f"Each FE point comes from two meshes: the finer with {grid_info['elements']} powder elements "
             "across a layer of R0 (in proportion to a thinner layer, at least "
             f"{grid_info['elements_powder_min']}), the coarser with half as many; the value is the finer "
             "mesh's, its error the change between the two (the first-order estimate of the finer mesh's "
             "error), and every tolerance below is built from these errors."]
    for m, c in conv.items():
        ends = ", ".join(f"{n} {k}" for k, n in sorted(c["ends"].items(), key=lambda kv: -kv[1]))
        lines.append(f"{_cap(WHAT[m])}: {c['with_value']} of {c['points']} points with a "
                     f"value; relative mesh change median {percent(c['median_rel_change'])}, largest "
                     f"{percent(c['max_rel_change'])} ({c['max_at'] or '-'}); ends: {ends}.")
    creep = [r for r in computed.rows if r["model"] == "lumped" and r["flag"] == "creep"]
    if creep:
        lines.append(f"The lumped model ends by creep at {len(creep)} of "
                     f"{sum(r['model'] == 'lumped' for r in computed.rows)} points: its value there is the "
                     "quasi-static limit of infinitely many periods (as the paper computes it), which a "
                     "field model cannot follow; the FE runs the endless train to its own end (rest, or "
                     "recompacting with a rate). Compared like for like, on a finite train, are the "
                     "one-pulse columns (lumped_one_pulse against fem_one_pulse): no creep limit applies.")
    lines.append("The lumped model's error is the change of its value between the integration tolerances "
                 "1e-10 and 1e-8. An extremum's location carries the sampling uncertainty of its vertex (the "
                 "3-point against the 5-point parabola) plus the change of the location between the two "
                 "computations.")
    return " ".join(lines)


def cost_text(conv, sweeps, wall_s, workers):
    runs = sum(c["runs"] for c in conv.values())
    steps = sum(c["steps"] for c in conv.values())
    model_s = sum(c["fem_runtime_s"] for c in conv.values())
    ran = sum(s.ran for s in sweeps) if sweeps else 0
    swall = sum(s.wall_s for s in sweeps) if sweeps else 0.0
    return (f"{runs} FE runs ({steps:.3g} steps, {_minutes(model_s)} in the FE) behind the points. This "
            f"invocation ran {ran} sweep cases in {_minutes(swall)} wall time on {workers or 'all'} "
            "worker(s), "
            f"{_minutes(wall_s)} in all (shared machine: wall times are indicative); cases already in the "
            "store were not run again.")


def write(directory, prov, computed, verdicts, conv, figures, grid_info, wall_s, workers):
    r = rep.Report("The paper's conclusions, checked by the lumped model and the FE", prov)
    npts = sorted({len(c.values) for c in computed.curves})
    r.para(f"Each claim of the paper (docs/model.md, \"Figures of the paper\"; R0 = 10 mm, the paper's "
           f"settings) is checked along the paper's curves ({npts[0]}-{npts[-1]} points a curve, grid "
           f"'{grid_info['grid']}') by {', '.join(WHAT[m] for m in MODELS)}. A verdict is decided by plain "
           "measures of the curves (an extremum's location and value, monotonicity, an exponent, the "
           "distance of rescaled curves), each within tolerances from the measured numerical errors: `holds` "
           "(every part), `holds_partly` (the parts named), `fails` (none). What the claims' words mean "
           "(small, sharply, slight, near): docs/comparisons.md, `claims`."
           + ("" if grid_info.get("decrement", 1.0) == 1.0 else
              f" Here every curve is under a damped train of decrement {grid_info['decrement']:g} in place "
              "of the endless train (the columns 'endless train' are that train, run to rest; 'one pulse' "
              "is its first hump)."))
    r.heading("Verdicts")
    r.table(*verdict_table(verdicts))
    r.para(agreement(verdicts))
    r.heading("The claims, part by part")
    for claim in CLAIMS:
        r.heading(f"`{claim.id}`", 3)
        r.para(f"Claim: {claim.statement}. Tolerances: {claim.tolerance}.")
        r.parts += [f"- {m}: {verdicts[claim.id][m].text()}" for m in MODELS] + [""]
    r.heading("Numerical error, ends of the runs")
    r.para(numerics_text(computed, conv, grid_info))
    r.heading("Cost")
    r.para(cost_text(conv, computed.sweeps, wall_s, workers))
    r.heading("Figures")
    for f in figures:
        name = f[:-4].replace("claims_fig", "Fig. ")
        r.figure(f, f"{name}: lumped (lines) and FE (circles), endless train and one pulse")
    return r.write(directory)
