"""What the FE-verified design writes (``report.md``, ``design.csv`` and the plot of
:mod:`comparisons.design.plots` in ``--out``) and prints (:func:`lines`).

The search is :func:`comparisons.design.study.fe_design`, the command line
:mod:`comparisons.design.cli`. Exit codes (:mod:`base.cli`): 0 a pulse
whose FE density is within ``--tol`` of the target, 1 a search that fails (named: unreachable by
the FE, a mesh error not below the tolerance, ``--max-runs`` used; the report and ``--json`` are
still written), 2 bad input (the density or period, a target at or below the loose density or at
or above ``rho_max``), 130 interrupted (the FE runs finished are kept in the store).
"""
from pathlib import Path

from .. import report as rep
from .plots import plot
from .study import PERIOD_FACTORS

CSV_COLUMNS = ("role", "p_m", "period", "elements_powder", "elements_shell", "rho_end", "mesh_offset",
               "rho_corrected", "ended_by", "reached_zero", "theta_min", "theta_max", "max_tension", "steps",
               "runtime_s", "from_store")


def _gcc(rho):
    return f"{rho / 1e3:.6g} g/cm^3"


def _pulse(p_m, period, scale=None):
    """The pulse in words; a trace's ``scale`` (the factor on it as measured) beside its peak ``p_m``."""
    return (f"p_m = {p_m / 1e9:.6g} GPa" + ("" if scale is None else f" (trace peak; scale {scale:.6g})")
            + ("" if period is None else f", T = {period * 1e6:.5g} us"))


def mesh_text(d):
    """How the FE's error was estimated, in words."""
    err = d.mesh_error
    ex = err.extrapolation
    order = 0.0 if ex.order is None else ex.order
    how = {"richardson": f"Richardson extrapolation, observed order {order:.2f}",
           "assumed_order": f"extrapolation at order {order:g}",
           "non_monotone": "no clean order, the levels' differences do not shrink: the finest value, its "
                           "error the largest difference between levels",
           "single": "one mesh"}[ex.kind]
    return (f"the FE at the lumped pulse on {', '.join(str(m.elements_powder) for m in err.meshes)} powder "
            f"elements ({how}): converged rho_end {ex.value:.2f} +- {ex.error:.2g} kg/m^3; the search runs "
            f"on {err.meshes[0].label()} less its offset ({err.offset(0):+.3g} kg/m^3), the answer is "
            f"checked on {err.meshes[d.check_mesh].label()}, the scene's own (offset "
            f"{err.offset(d.check_mesh):+.3g} kg/m^3)")


def lines(d, scene):
    """The plain-text answer (human units)."""
    out = [scene.title, f"  target         {_gcc(d.rho_target)} (tolerance {d.tol:g}, relative)"]
    lum = d.lumped
    fe_at_l = "" if d.rho_fem_at_p_m_lumped is None else (
        f"; its FE density {_gcc(d.rho_fem_at_p_m_lumped)} "
        f"({100 * (d.rho_fem_at_p_m_lumped / d.rho_target - 1):+.3g} %)")
    out.append(f"  lumped pulse   {_pulse(lum.p_m, lum.period, lum.scale)}{fe_at_l}")
    if d.p_m_fem is not None:
        fe = _pulse(d.p_m_fem, d.period, d.scale_fem)
        out.append(f"  {'FE pulse' if d.ok else 'FE best found':14s} {fe} "
                   f"({100 * (d.p_m_fem / lum.p_m - 1):+.3g} % on the lumped): FE density "
                   f"{d.rho_fem / 1e3:.6g} +- {d.rho_fem_err / 1e3:.2g} g/cm^3; lumped there "
                   f"{_gcc(d.rho_lumped_at_p_m_fem)}")
        f = d.final.summary
        out.append(f"  FE porosity    {f['theta_min']:.4f} .. {f['theta_max']:.4f} at that pulse; max "
                   f"tension after compaction {f['max_tension'] / 1e9:.3g} GPa (crack risk), ended by "
                   f"{f['ended_by']}")
        out.append(f"  FE runs        {d.fem_evaluations} ({d.runs.ran} run now, {d.runs.taken} from the "
                   f"store; "
                   f"{d.runs.steps} steps)")
        out.append(f"  mesh error     {mesh_text(d)}")
    ps = d.period_search
    if ps is not None:
        out.append(f"  period (FE)    at that amplitude the FE is densest at T = "
                   f"{ps.period_fem * 1e6:.4g} us "
                   f"({100 * (ps.period_fem / d.period - 1):+.3g} % from the lumped optimum"
                   + (", at an end of the periods scanned" if ps.at_end else "")
                   + f"): {_gcc(ps.rho_at_period_fem)}")
    if not d.ok:
        out.append(f"  note           {d.message}")
    return out


def csv_rows(d):
    err = d.mesh_error
    rows = []
    for pt in ([] if d.runs is None else d.runs.points):
        k = err.meshes.index(pt.mesh)
        s = pt.summary
        rows.append({"role": pt.role, "p_m": pt.p_m, "period": pt.period,
                     "elements_powder": pt.mesh.elements_powder, "elements_shell": pt.mesh.elements_shell,
                     "rho_end": s["rho_end"], "mesh_offset": err.offset(k),
                     "rho_corrected": s["rho_end"] - err.offset(k), "ended_by": s["ended_by"],
                     "reached_zero": s["reached_zero"], "theta_min": s["theta_min"],
                     "theta_max": s["theta_max"],
                     "max_tension": s["max_tension"], "steps": s["steps"], "runtime_s": s["runtime_s"],
                     "from_store": pt.stored})
    return rows


def write(d, scene, directory, prov):
    rep.write_csv(Path(directory) / "design.csv", csv_rows(d), prov, CSV_COLUMNS)
    r = rep.Report("FE-verified design: the pulse whose FE end density meets the target", prov)
    r.para(f"Scene: {scene.title}; designed for the scene's pulse train as given, ended as `fem run` ends it "
           f"(unloaded density). Target {_gcc(d.rho_target)}, tolerance {d.tol:g} (relative)"
           + (", below the FE's zero-porosity threshold" if d.below_threshold else "") + ".")
    r.heading("Answer")
    r.para(("" if d.ok else "**Not found.** ") + d.message + ".")
    if d.p_m_fem is not None:
        f = d.final.summary
        rows = [["target", "-", "-", f"{d.rho_target / 1e3:.6g}", "-"],
                ["lumped pulse", f"{d.lumped.p_m / 1e9:.6g}", f"{d.lumped.rho_end / 1e3:.6g}",
                 f"{d.rho_fem_at_p_m_lumped / 1e3:.6g}", "-"],
                ["FE-corrected pulse", f"{d.p_m_fem / 1e9:.6g}", f"{d.rho_lumped_at_p_m_fem / 1e3:.6g}",
                 f"{d.rho_fem / 1e3:.6g} +- {d.rho_fem_err / 1e3:.2g}",
                 f"{f['theta_min']:.4f} .. {f['theta_max']:.4f}"]]
        if d.scale_fem is not None:  # a trace: the factor on it as measured of each pulse
            rows[1].append(f"{d.scale_lumped:.6g}")
            rows[2].append(f"{d.scale_fem:.6g}")
            rows[0].append("-")
        r.table(["", "p_m (GPa)", "lumped rho_end (g/cm^3)", "FE rho_end (g/cm^3)", "FE porosity"]
                + (["trace scale"] if d.scale_fem is not None else []), rows)
        r.para(f"Period {'(step pulse)' if d.period is None else f'{d.period * 1e6:.5g} us'}. Max tension in "
               f"the powder after compaction at the FE-corrected pulse: {f['max_tension'] / 1e9:.3g} GPa "
               f"(a crack risk: the FE's powder yields in tension instead of cracking, docs/fem.md). The "
               f"FE run there ended by "
               f"{f['ended_by']} at t = {f['t_end'] * 1e6:.4g} us. FE runs: "
               f"{d.fem_evaluations} ({d.runs.ran} run now, {d.runs.taken} from the store), "
               f"{d.runs.steps} steps.")
        r.heading("FE error")
        r.para(mesh_text(d)[0].upper() + mesh_text(d)[1:] + ". The error bar of the FE density is the "
               "extrapolation's error plus the drift of the coarse mesh's offset between the lumped pulse "
               "and "
               "the check (both meshes at one amplitude).")
        if d.period_search is not None:
            ps = d.period_search
            r.heading("Period")
            r.para(f"The lumped optimum (least amplitude over the period) is T = {d.period * 1e6:.5g} us. "
                   f"The FE at "
                   f"p_m = {ps.p_m / 1e9:.6g} GPa over T = "
                   + ", ".join(f"{t * 1e6:.4g}" for t in ps.periods)
                   + f" us is densest at T = {ps.period_fem * 1e6:.4g} us "
                   f"({100 * (ps.period_fem / d.period - 1):+.3g} %"
                   + (", at an end of the periods scanned: the FE's optimum may lie beyond" if ps.at_end
                      else "")
                   + f"), {_gcc(ps.rho_at_period_fem)} against {_gcc(ps.rho[PERIOD_FACTORS.index(1.0)])} "
                   "at the lumped optimum.")
        plot(d, scene, directory)
        r.figure("design_rho_pm.png", "rho_end(p_m) of both models around the answer (FE mesh-corrected)")
    r.write(directory)
