"""The work-precision study's output (:mod:`comparisons.work_precision.study` computes the series,
:mod:`comparisons.work_precision.measures` measures them): the CSV, the JSON summary and
``report.md`` with the plot (:mod:`comparisons.work_precision.plots`).
"""
from pathlib import Path

from .. import report as rep
from .measures import RTOL_REF, TOLERANCES, cheapest, orders
from .plots import plot
from .study import REST_TOL, REST_TOL_POWER


def csv_rows(out, stiff):
    rows = []
    for name, d in out.items():
        for key in ("lumped", "explicit", "implicit", "reference_runs"):
            ords = orders(d[key])
            for r, o in zip(d[key], ords, strict=True):
                rows.append({"scene": name, **r, "order": o,
                             "reference": d["lumped_ref"] if key == "lumped" else d["fem_ref"],
                             "reference_err": d["lumped_ref_err"] if key == "lumped" else d["fem_ref_err"]})
    for d in stiff.values():
        runs = d["rows"] + d["reference_runs"]
        for r, o in zip(runs, orders(runs), strict=True):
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
                   "fem_reference_from": d["fem_ref_from"],
                   "lumped_reference": d["lumped_ref"], "crossover": d["crossover"], "auto": d["auto"],
                   "winners": d["winners"],
                   "T_over_transit": d["T_over_transit"],
                   "fem_vs_lumped": (d["fem_ref"] - d["lumped_ref"]) / d["lumped_ref"]}
    s["stiff"] = {f"{k:g}": {"reference": d["ref"], "reference_err": d["ref_err"],
                             "reference_from": d["from"]} for k, d in stiff.items()}
    return s


def write(directory, prov, out, stiff):
    rows = csv_rows(out, stiff)
    rep.write_csv(Path(directory) / "work_precision.csv", rows, prov,
                  ["scene", "model", "knob", "value", "elements_powder", "dt", "rest_tol", "rho_end", "error",
                   "order", "runtime_s", "steps", "ended_by", "integrator", "reference", "reference_err"])
    plot(out, stiff, directory)
    r = rep.Report("Work-precision: error of rho_end against run time", prov)
    r.para("The lumped solver over rtol; the FE explicit over the mesh (x2 per level); the FE implicit over "
           "the time step (/2 per level, the mesh refined alongside). The FE's end rule is tightened with "
           f"the mesh: fem.rest_tol {REST_TOL:g} on a series' coarsest mesh, divided by "
           f"{2 ** REST_TOL_POWER:g} per halving of the elements (the rest_tol column), so that the gain "
           "later pulses would still add after the rule ends a run is not a floor under the mesh's error. "
           "Errors against references established by convergence beyond the runs plotted: the FE's, the "
           "Richardson extrapolation of the finest plotted explicit mesh and the finer ones of the rows "
           "fem-reference (not plotted; with one of them, that one, its change as the error), the same for "
           "both integrators; "
           f"the lumped solver's, its run at rtol {RTOL_REF:g} (its error: the change from rtol "
           f"{10 * RTOL_REF:g}). Run time: the FE's own, of compiled code warm (a warm-up run of each "
           "integrator first), the lumped solver's best of three (warm).")
    r.figure("work_precision.png", "Relative error of rho_end against run time")
    r.heading("Runs and observed orders")
    hdr = ["scene", "model", "knob", "rest_tol", "rho_end (kg/m^3)", "error", "order", "run time (s)",
           "steps", "ended by"]
    body = []
    for x in rows:
        v = x["value"]
        knob = (f"rtol {v:.0e}" if x["knob"] == "rtol" else f"{v} el." if x["knob"] == "elements"
                else f"{x['elements_powder']} el., dt {v * 1e9:.3g} ns")
        tol = "-" if x.get("rest_tol") is None else f"{x['rest_tol']:.2g}"
        body.append([x["scene"], x["model"], knob, tol, f"{x['rho_end']:.4f}", f"{x['error']:.2e}",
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
            if not d[key]:  # a series not run
                continue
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
