"""The work-precision study's analysis and output (:mod:`comparisons.work_precision` computes the
series): the FE reference (Richardson extrapolation of the series with the smaller estimated error),
observed orders, the cheapest run to a tolerance and the explicit/implicit crossover (the table);
the plot, the CSV, the JSON summary and ``report.md``.
"""
import math
from itertools import pairwise
from pathlib import Path

import numpy as np

from . import report as rep

TOLERANCES = (1e-2, 1e-3, 1e-4)
#: The lumped model's reference tolerance (its error: the change from 10 x this)
RTOL_REF = 1e-13


def reference(*series):
    """(value, error, which): Richardson of the three finest levels of the series with the
    smallest estimated error."""
    from fem.refine import richardson

    best = None
    for rows in series:
        if len(rows) < 3:
            continue
        ex = richardson([r["rho_end"] for r in rows])
        cand = (ex.value, ex.error, f"{rows[0]['model']} ({ex.kind}, order {ex.order:.2f})"
                if ex.order is not None else f"{rows[0]['model']} ({ex.kind})")
        if best is None or ex.error < best[1]:
            best = cand
    return best


def orders(rows):
    """Observed orders between successive levels: log(e_k / e_{k+1}) / log(ratio)."""
    out = [None]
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


def plot(out, stiff, directory):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(out) + (1 if stiff else 0)
    fig, axs = plt.subplots(1, n, figsize=(5.2 * n, 4.6), squeeze=False)
    for ax, (name, d) in zip(axs[0], out.items(), strict=False):
        for key, style, lab in (("lumped", "ko-", "lumped (rtol)"),
                                ("explicit", "C0s-", "FE explicit (mesh)"),
                                ("implicit", "C1^-", "FE implicit (step and mesh)")):
            rows = d[key]
            floor = d["lumped_ref_err"] if key == "lumped" else d["fem_ref_err"]
            ax.loglog([r["runtime_s"] for r in rows], [max(r["error"], 0.5 * floor, 1e-16) for r in rows],
                      style, label=lab, ms=4)
        for tol in TOLERANCES:
            ax.axhline(tol, color="0.7", lw=0.6, ls=":")
        # below the FE reference's error
        ax.axhspan(1e-16, max(d["fem_ref_err"], 1e-16), color="C0", alpha=0.08, lw=0)
        ax.set_xlabel("run time (s)")
        ax.set_ylabel("relative error of rho_end")
        ax.set_title(f"{name}: {d['scene'].title}", fontsize=7)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7, loc="lower left")
        ax.text(0.98, 0.98, f"FE reference: Richardson of the finest 3\n{d['fem_ref_from']},\nest. error "
                            f"{d['fem_ref_err']:.1e} (shaded; smaller errors drawn at half of it);\nlumped "
                            f"reference: rtol {RTOL_REF:g}, est. error {d['lumped_ref_err']:.1e}",
                transform=ax.transAxes, ha="right", va="top", fontsize=6)
    if stiff:
        ax = axs[0][-1]
        for i, (sc, d) in enumerate(stiff.items()):
            rows = d["rows"]
            ax.loglog([r["runtime_s"] for r in rows], [max(r["error"], 1e-16) for r in rows], f"C{i + 2}o-",
                      label=f"explicit, elastic_scale {sc:g} (ref. est. err {d['ref_err']:.1e})", ms=4)
        d0 = out.get("default")
        if d0:
            rows = d0["explicit"]
            ax.loglog([r["runtime_s"] for r in rows], [max(r["error"], 1e-16) for r in rows], "C0s--",
                      label="explicit, elastic_scale 1", ms=4)
        ax.set_xlabel("run time (s)")
        ax.set_ylabel("relative error of rho_end (own reference)")
        ax.set_title("stiff limit, default scene", fontsize=8)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=6, loc="lower left")
    fig.tight_layout()
    fig.savefig(Path(directory) / "work_precision.png", dpi=110)
    plt.close(fig)


def csv_rows(out, stiff):
    rows = []
    for name, d in out.items():
        for key in ("lumped", "explicit", "implicit"):
            ords = orders(d[key])
            for r, o in zip(d[key], ords, strict=True):
                rows.append({"scene": name, **r, "order": o,
                             "reference": d["lumped_ref"] if key == "lumped" else d["fem_ref"],
                             "reference_err": d["lumped_ref_err"] if key == "lumped" else d["fem_ref_err"]})
    for d in stiff.values():
        for r, o in zip(d["rows"], orders(d["rows"]), strict=True):
            rows.append({"scene": "default", **r, "order": o, "reference": d["ref"],
                         "reference_err": d["ref_err"]})
    return rows


def summary(out, stiff):
    s = {}
    for name, d in out.items():
        e = {}
        for key in ("lumped", "explicit", "implicit"):
            e[key] = {}
            for tol in TOLERANCES:
                c = cheapest(d[key], tol)
                e[key][f"{tol:g}"] = None if c is None else {"runtime_s": c["runtime_s"], "knob": c["knob"],
                                                              "value": c["value"], "error": c["error"]}
        s[name] = {"cheapest": e, "fem_reference": d["fem_ref"], "fem_reference_err": d["fem_ref_err"],
                   "lumped_reference": d["lumped_ref"], "crossover": d["crossover"], "auto": d["auto"],
                   "winners": d["winners"],
                   "T_over_transit": d["T_over_transit"],
                   "fem_vs_lumped": (d["fem_ref"] - d["lumped_ref"]) / d["lumped_ref"]}
    s["stiff"] = {f"{k:g}": {"reference": d["ref"], "reference_err": d["ref_err"]} for k, d in stiff.items()}
    return s


def write(directory, prov, out, stiff):
    rows = csv_rows(out, stiff)
    rep.write_csv(Path(directory) / "work_precision.csv", rows, prov,
                  ["scene", "model", "knob", "value", "elements_powder", "dt", "rho_end", "error", "order",
                   "runtime_s", "steps", "ended_by", "integrator", "reference", "reference_err"])
    plot(out, stiff, directory)
    r = rep.Report("Work-precision: error of rho_end against run time", prov)
    r.para("The lumped solver over rtol; the FE explicit over the mesh (x2 per level); the FE implicit over "
           "the time step (/2 per level, the mesh refined alongside). Errors against references established "
           "by convergence: the FE's, the Richardson extrapolation of the three finest levels of whichever "
           "sequence (explicit or implicit) has the smaller estimated error, the same for both integrators; "
           f"the lumped solver's, its run at rtol {RTOL_REF:g} (its error: the change from rtol "
           f"{10 * RTOL_REF:g}). Run time: the FE's own, the lumped solver's best of three (warm).")
    r.figure("work_precision.png", "Relative error of rho_end against run time")
    r.heading("Runs and observed orders")
    hdr = ["scene", "model", "knob", "rho_end (kg/m^3)", "error", "order", "run time (s)", "steps",
           "ended by"]
    body = []
    for x in rows:
        v = x["value"]
        knob = (f"rtol {v:.0e}" if x["knob"] == "rtol" else f"{v} el." if x["knob"] == "elements"
                else f"{x['elements_powder']} el., dt {v * 1e9:.3g} ns")
        body.append([x["scene"], x["model"], knob, f"{x['rho_end']:.4f}", f"{x['error']:.2e}",
                     "-" if x["order"] is None else f"{x['order']:.2f}", f"{x['runtime_s']:.4g}", x["steps"],
                     x["ended_by"]])
    r.table(hdr, body)
    r.heading("References")
    r.table(["scene", "FE reference (kg/m^3)", "its est. error", "from", "lumped reference", "its est. error",
             "FE vs lumped"],
            [[n, f"{d['fem_ref']:.3f}", f"{d['fem_ref_err']:.1e}", d["fem_ref_from"],
              f"{d['lumped_ref']:.6f}", f"{d['lumped_ref_err']:.1e}",
              f"{100 * (d['fem_ref'] - d['lumped_ref']) / d['lumped_ref']:+.3f} %"]
             for n, d in out.items()]
            + [[f"default, elastic_scale {k:g}", f"{d['ref']:.3f}", f"{d['ref_err']:.1e}", d["from"], "-",
                "-",
                f"{100 * (d['ref'] - out['default']['lumped_ref']) / out['default']['lumped_ref']:+.3f} %"
                if "default" in out else "-"] for k, d in stiff.items()])
    r.heading("The cheapest way to 1 %, 0.1 %, 0.01 %")
    body = []
    for n, d in out.items():
        for key in ("lumped", "explicit", "implicit"):
            cells = []
            for tol in TOLERANCES:
                c = cheapest(d[key], tol)
                cells.append(f"not reached (best {min(x['error'] for x in d[key]):.1e})" if c is None else
                             f"{c['runtime_s']:.3g} s ("
                             + (f"rtol {c['value']:.0e}" if c["knob"] == "rtol"
                                else str(c["elements_powder"]) + " el."
                                + (", dt %.3g ns" % (c["dt"] * 1e9) if c["knob"] == "dt" else ""))
                             + ")")
            body.append([n, key, *cells])
    r.table(["scene", "model", "1 %", "0.1 %", "0.01 %"], body)
    r.heading("Crossover of the two FE integrators")
    lines = []
    for n, d in out.items():
        c = d["crossover"]
        w = "; ".join(f"to {float(t):.2%}: " + ("neither" if v is None else
                                                  f"{v[0]} ({v[1]:.3g} s"
                                                  + ("" if v[2] is None else f" vs {v[2]:.3g} s")
                                                  + ")") for t, v in d["winners"].items())
        txt = (f"{n} (T / elastic transit time = {d['T_over_transit']:.3g}): " +
               ("ranges of error do not overlap" if c is None else
                f"at an error of {c['error']:.1e} the implicit costs {c['ratio']:.3g}x the explicit "
                f"({'implicit' if c['ratio'] < 1 else 'explicit'} cheaper)") + f"; cheaper {w}"
               + (f"; fem.integrator = auto picks {d['auto']}" if d["auto"] else "; no auto rule in this FE"))
        lines.append(txt)
    r.para("\n\n".join(lines))
    r.write(directory)
