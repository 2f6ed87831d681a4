"""What the cross-check writes (:mod:`comparisons.crosscheck.study`): the verdict, ``crosscheck.csv``
(one row per run and per cause) and ``report.md`` with the plots (:mod:`comparisons.crosscheck.plots`)."""
from pathlib import Path

from .. import report as rep
from ..fem_view import FEM_COLUMNS
from . import causes
from .plots import ladders, plot, plot_causes


def lumped_row(lum, run, runtime_s=None):
    return {"run": run, "model": "lumped", "rho_end": lum.rho_end, "theta_min": lum.theta_end,
            "theta_max": lum.theta_end, "theta_std": 0.0, "t_compacted": lum.t_compacted, "t_end": lum.t_end,
            "ended_by": lum.ended_by, "steps": int(len(lum.t)), "runtime_s": runtime_s,
            "reached_zero": lum.reached_zero, "impact_speed": lum.impact_speed}


def csv_rows(cc):
    """One row per run: for each of the split's runs (``run``: train, one pulse, stiff limit) the
    lumped model (where it has its own run), the FE per mesh and its extrapolation; then one row per
    cause (``model`` the cause, ``rel_diff`` and ``rel_err`` its part)."""
    sp = cc.split
    rows = [lumped_row(sp.lumped, "train", cc.lumped_runtime_s)]
    if sp.lumped_one is not sp.lumped:
        rows.append(lumped_row(sp.lumped_one, "one pulse"))
    for lad in ladders(sp):
        scale = lad.scene.fem.elastic_scale
        for r in lad.rows:
            rows.append({"run": lad.label, "model": "fem", "elastic_scale": scale, **r})
        ex = lad.extrapolation
        rows.append({"run": lad.label, "model": "fem_extrapolated", "elastic_scale": scale,
                     "rho_end": ex.value,
                     "rho_err": ex.error, "order": ex.order, "extrapolation": ex.kind})
    for c, (v, e) in sp.parts().items():
        rows.append({"run": "cause", "model": c, "rel_diff": v, "rel_err": e})
    rows.append({"run": "cause", "model": "total", "rel_diff": sp.rel_diff, "rel_err": sp.rel_err})
    return rows


CSV_COLUMNS = (("run", "model") + FEM_COLUMNS
               + ("elastic_scale", "impact_speed", "rho_err", "order", "extrapolation", "rel_diff",
                  "rel_err"))


def verdict(cc):
    s = cc.summary()
    rd, re = 100 * cc.rel_diff, 100 * cc.rel_err
    agree = abs(cc.rel_diff) <= 2 * cc.rel_err
    fin = cc.fem_rows[-1]
    how = {"richardson": f"Richardson-extrapolated, observed order {cc.extrapolation.order or 0:.2f}",
           "assumed_order": f"extrapolated at order {cc.extrapolation.order or 0:g} from two meshes",
           "non_monotone": "finest mesh: the levels do not converge monotonically, so no extrapolation; "
                           "error: the largest change between levels",
           "single": "one mesh, no error estimate"}[cc.extrapolation.kind]
    out = (f"FE rho_end {s['fem_rho_end']:.1f} +- {s['fem_rho_err']:.2g} kg/m^3 ({how}) against lumped "
           f"{s['lumped_rho_end']:.1f} kg/m^3: relative difference {rd:+.3f} % +- {re:.3f} % ")
    out += ("(the two agree within the FE's numerical uncertainty). " if agree else
            "(a difference beyond the FE's numerical uncertainty). ")
    spread = fin["theta_max"] - fin["theta_min"]
    out += (f"Porosity: uniform {cc.lumped.theta_end:.4f} in the lumped model; the FE field runs from "
            f"{fin['theta_min']:.4f} to {fin['theta_max']:.4f} (mass-weighted std {fin['theta_std']:.4f}): "
            f"the FE's compaction is "
            + ("far from uniform" if spread > 0.05 else "close to uniform" if spread < 0.01
               else "not uniform")
            + (f", while its mean density is within {abs(rd):.2g} % of the lumped one." if abs(rd) < 1
               else "."))
    return out + " " + causes.verdict(cc.split)


def split_table(cc):
    """(header, rows) of the split for the report."""
    sp = cc.split
    what = {"uniformity": "stiff-limit FE against lumped, one pulse",
            "elastic": "elastic FE against lumped, one pulse, less the uniformity part",
            "recompaction": "the scene's train less one pulse"}
    rows = []
    for c, (v, e) in sp.parts().items():
        rows.append([c, what[c], "not run" if v is None else f"{100 * v:+.3f} %",
                     "-" if e is None else f"{100 * e:.3f} %"])
    rows.append(["total", "FE against lumped, the scene's train", f"{100 * sp.rel_diff:+.3f} %",
                 f"{100 * sp.rel_err:.3f} %"])
    return ["cause", "what is compared", "part of rel. difference", "error (meshes)"], rows


def warnings(cc):
    """The FE levels' warnings (:func:`fem.result.result_warnings`), each naming its mesh."""
    out = []
    for rw in cc.fem_rows:
        for w in filter(None, rw["warnings"].split("; ")):
            out.append(f"FE {rw['elements_powder']}+{rw['elements_shell']} elements: {w}")
    return out


def write(cc, directory, prov=None):
    """``report.md``, ``crosscheck.csv`` and the plots of ``cc`` into ``directory`` (made if new;
    under the output rule of every study, :func:`comparisons.report.out_dir`); ``prov``: the
    provenance of the CSV and the report (default: the scene as run and the levels)."""
    directory = rep.out_dir(directory, "comparisons crosscheck")
    if prov is None:
        prov = rep.provenance("crosscheck", {"scene": cc.scene.to_dict()}, levels=len(cc.fem_rows))
    sp = cc.split
    rep.write_csv(Path(directory) / "crosscheck.csv", csv_rows(cc), prov, CSV_COLUMNS)
    plot(cc, directory)
    plot_causes(cc, directory)
    r = rep.Report("Cross-check: lumped uniform-compaction model against the radial FE", prov)
    r.para(f"Scene: {cc.scene.title}. The lumped model once; the FE at {len(cc.fem_rows)} meshes refined by "
           "2, its rho_end (the unloaded density M / sum(m_e / (rho_max (1 - theta_e))), docs/fem.md, the "
           "quantity the lumped model predicts) extrapolated by Richardson with the observed order. To "
           "split the difference by cause, both models also on one pulse and the FE in the stiff limit "
           "(elastic moduli scaled up) on one pulse. Run times (the table's column) are each run's own "
           "wall time of compiled code, warm: the kernels are loaded (or compiled) before the first timed "
           "run, by a warm-up run of each FE integrator on a tiny mesh and one step of the lumped model, "
           "so that no run time includes numba's loading or compilation.")
    for note in cc.notes:
        r.para(note)
    r.heading("Verdict")
    r.para(verdict(cc))
    for w in warnings(cc):
        r.para(f"**Warning**: {w}")
    r.heading("Split by cause")
    r.table(*split_table(cc))
    if sp.stiff_limit is not None:
        r.para(f"{sp.stiff_limit.describe()}; its meshes: "
               + ", ".join(str(x["elements_powder"]) for x in sp.stiff.rows) + " powder elements.")
    r.figure("crosscheck_causes.png", "The runs of the split (unloaded density of each run's finest mesh) "
                                      "and the parts of the difference")
    r.heading("Table")
    hdr = ["run", "model", "elements", "rho_end (g/cm^3)", "theta min", "theta max", "theta std",
           "t_compacted (us)", "ended by", "t_end (us)", "steps", "run time (s, warm)", "max tension (GPa)",
           "gap rod / shell (um)", "energy resid.", "integrator"]
    rows = []

    def um(v):
        return "-" if v is None else f"{v * 1e6:.2f}"

    for lum, run, rt in ((sp.lumped, "train", f"{cc.lumped_runtime_s:.3f}"),
                         (sp.lumped_one, "one pulse", "-")):
        if run == "one pulse" and lum is sp.lumped:
            continue
        rows.append([run, "lumped", "-", f"{lum.rho_end / 1e3:.5f}", lum.theta_end, lum.theta_end, 0.0,
                     f"{lum.t_compacted * 1e6:.2f}", lum.ended_by, f"{lum.t_end * 1e6:.1f}", len(lum.t), rt,
                     "-", "-", "-", "DOP853"])
    for lad in ladders(sp):
        run = lad.label + (f" x{lad.scene.fem.elastic_scale:g}" if lad is sp.stiff else "")
        for rw in lad.rows:
            rows.append([run, "FE", f"{rw['elements_powder']}+{rw['elements_shell']}",
                         f"{rw['rho_end'] / 1e3:.5f}", rw["theta_min"], rw["theta_max"], rw["theta_std"],
                         f"{rw['t_compacted'] * 1e6:.2f}", rw["ended_by"], f"{rw['t_end'] * 1e6:.1f}",
                         rw["steps"], f"{rw['runtime_s']:.2f}", f"{rw['max_tension'] / 1e9:.3f}",
                         f"{um(rw['gap_rod'])} / {um(rw['gap_shell'])}", f"{rw['energy_residual']:.1e}",
                         rw["integrator"]])
        ex = lad.extrapolation
        order = "-" if ex.order is None else f"{ex.order:.2f}"
        rows.append([run, "FE extrapolated", f"order {order}",
                     f"{ex.value / 1e3:.5f} +- {ex.error / 1e3:.5f}"]
                    + ["-"] * (len(hdr) - 4))
    r.table(hdr, rows)
    r.para("Loaded FE densities of the train (M / V under the final load, elastic strain included): "
           + ", ".join(f"{rw['rho_loaded'] / 1e3:.5f}" for rw in cc.fem_rows) + " g/cm^3.")
    r.figure("crosscheck_history.png", "Interface radius R(t) and mean powder density of both models")
    r.figure("crosscheck_theta.png",
             "Final FE porosity theta(r) at each mesh against the lumped (uniform) value")
    r.write(directory)
