"""``python -m comparisons design SCENE --density RHO``: the FE-verified design's command line and
what it writes (``report.md``, ``design.csv``, ``design_rho_pm.png`` in ``--out``).

The search is :func:`comparisons.design.fe_design`. Exit codes (:mod:`lumped.cliutil`): 0 a pulse
whose FE density is within ``--tol`` of the target, 1 a search that fails (named: unreachable by
the FE, a mesh error not below the tolerance, ``--max-runs`` used; the report and ``--json`` are
still written), 2 bad input (the density or period, a target at or below the loose density or at
or above ``rho_max``), 130 interrupted (the FE runs finished are kept in the store).
"""
import sys
from pathlib import Path

import numpy as np

from lumped import cliutil

from . import report as rep
from .design import MAX_RUNS, PERIOD_FACTORS, check_tol, fe_design, lumped_design

CSV_COLUMNS = ("role", "p_m", "period", "elements_powder", "elements_shell", "rho_end", "mesh_offset",
               "rho_corrected", "ended_by", "reached_zero", "theta_min", "theta_max", "max_tension", "steps",
               "runtime_s", "from_store")


def _gcc(rho):
    return f"{rho / 1e3:.6g} g/cm^3"


def _pulse(p_m, period):
    return f"p_m = {p_m / 1e9:.6g} GPa" + ("" if period is None else f", T = {period * 1e6:.5g} us")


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
    out.append(f"  lumped pulse   {_pulse(lum.p_m, lum.period)}{fe_at_l}")
    if d.p_m_fem is not None:
        out.append(f"  {'FE pulse' if d.ok else 'FE best found':14s} {_pulse(d.p_m_fem, d.period)} "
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


def plot(d, scene, directory):
    """``design_rho_pm.png``: ``rho_end(p_m)`` of both models around the answer (and, with the period
    search, the FE density against the period)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from lumped.solver import Prepared

    T = d.period if d.period is not None else scene.pulse.period
    ps = [h.p_m for h in d.history]
    p = np.geomspace(0.98 * min(ps), 1.02 * max(ps), 41)
    prep = Prepared(scene)
    rho_l = np.array([prep.summary(prep.at(x, T))["rho_end"] for x in p])
    panels = 2 if d.period_search is not None else 1
    fig, axes = plt.subplots(1, panels, figsize=(6.8 * panels, 4.4), squeeze=False)
    ax = axes[0, 0]
    ax.plot(p / 1e9, rho_l / 1e3, "k-", lw=1.8, label="lumped")
    for k, m in enumerate(d.mesh_error.meshes):
        hk = sorted((h.p_m, h.rho) for h in d.history if h.mesh == k)
        if hk:
            x, y = np.array(hk).T
            ax.plot(x / 1e9, y / 1e3, "o-" if k == 0 else "s", color=f"C{min(k, 3)}", ms=5, lw=0.8,
                    label=f"FE, {m.label()} (mesh-corrected)")
    ax.axhline(d.rho_target / 1e3, color="0.4", ls="--", lw=1, label="target")
    ax.axhspan(d.rho_target * (1 - d.tol) / 1e3, d.rho_target * (1 + d.tol) / 1e3, color="0.85", zorder=0,
               label=f"tolerance {d.tol:g}")
    ax.axvline(d.lumped.p_m / 1e9, color="k", ls=":", lw=1, label="lumped pulse")
    if d.p_m_fem is not None:
        ax.axvline(d.p_m_fem / 1e9, color="C0", ls=":", lw=1, label="FE-corrected pulse")
    ax.set_xlabel("amplitude p_m (GPa)")
    ax.set_ylabel("end density rho_end, unloaded (g/cm^3)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    if d.period_search is not None:
        sr = d.period_search
        a2 = axes[0, 1]
        a2.plot(np.array(sr.periods) * 1e6, np.array(sr.rho) / 1e3, "o-", color="C0",
                label=f"FE at p_m = {sr.p_m / 1e9:.4g} GPa")
        a2.axvline(d.period * 1e6, color="k", ls=":", lw=1, label="lumped optimum")
        a2.axvline(sr.period_fem * 1e6, color="C0", ls="--", lw=1, label="FE densest")
        a2.set_xlabel("period T (us)")
        a2.set_ylabel("FE rho_end, mesh-corrected (g/cm^3)")
        a2.grid(alpha=0.3)
        a2.legend(fontsize=7)
    fig.suptitle(scene.title, fontsize=9)
    fig.tight_layout()
    fig.savefig(Path(directory) / "design_rho_pm.png", dpi=120)
    plt.close(fig)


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
        r.table(["", "p_m (GPa)", "lumped rho_end (g/cm^3)", "FE rho_end (g/cm^3)", "FE porosity"], rows)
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


def add_parser(sub):
    from lumped import cliutil

    from .sweeps.cli import add_runner_options

    p = sub.add_parser("design",
                       help="the pulse whose FE end density meets a target: lumped design, FE-corrected")
    p.add_argument("scene", help="scene file (TOML): geometry, powder, pulse shape and cycles")
    p.add_argument("--density", required=True, help="target end density: kg/m^3, or with a unit (3g/cm3)")
    p.add_argument("--period", default=None,
                   help="'auto' (the lumped optimum, then an FE line search around it) or a period: s, or "
                        "with a unit (29us); default the scene's")
    p.add_argument("--below-threshold", action="store_true",
                   help="never a pulse at which the FE (or the lumped model) reaches zero porosity")
    p.add_argument("--tol", type=cliutil.float_in(1e-6, 0.05), default=1e-3,
                   help="relative tolerance of the FE density, in [1e-6, 0.05] (default 1e-3)")
    p.add_argument("--max-runs", type=cliutil.positive_int, default=MAX_RUNS,
                   help=f"most FE runs (>= 3; default {MAX_RUNS})")
    p.add_argument("--out", default="out/design", help="output directory (default out/design)")
    p.add_argument("--store", default=None, help="SQLite store of the FE runs (default OUT/store.sqlite)")
    add_runner_options(p, what="FE runs")
    cliutil.add_common(p, quiet=False)  # --set, --json
    p.set_defaults(func=main)
    return p


def main(args):
    from fem.settings import load_scene
    from lumped.design import parse_density, parse_period
    from lumped.scene import parse_overrides
    from lumped.solver import Prepared

    from .errors import BadInput

    rho = parse_density(args.density)
    period = args.period
    if period is not None and period.strip().lower() != "auto":
        period = parse_period(period)
    elif period is not None:
        period = "auto"
    if args.max_runs < 3:
        raise BadInput(f"--max-runs must be >= 3 (got {args.max_runs})")
    if args.workers is not None and args.workers < 1:
        raise BadInput(f"--workers must be >= 1 (got {args.workers})")
    scene = load_scene(args.scene, parse_overrides(args.set))
    check_tol(args.tol)
    prepared = Prepared(scene)  # the lumped model of the scene, once for the design
    lum = lumped_design(scene, rho, period=period, below_threshold=args.below_threshold,
                        prepared=prepared)  # its refusals before anything is written
    directory = rep.out_dir(args.out, "comparisons design")
    store_path = Path(args.store) if args.store else directory / "store.sqlite"
    progress = cliutil.show_progress(args)
    if progress:
        from fem.plan import estimate

        print(f"design: at most {args.max_runs} FE runs, one on the scene's mesh at its own pulse: "
              f"{estimate(scene).describe()}", file=sys.stderr)
    d = fe_design(scene, rho, period=period, below_threshold=args.below_threshold, tol=args.tol,
                  store_path=store_path, workers=args.workers, scheduler=args.scheduler,
                  allow_mixed_versions=args.allow_mixed_versions, max_runs=args.max_runs, progress=progress,
                  lumped=lum, prepared=prepared)
    source = {"file": str(args.scene), "overrides": args.set, "scene": scene.to_dict()}
    prov = rep.provenance("design", source,
                          density=rho, period=args.period, tol=args.tol, below_threshold=args.below_threshold,
                          store=str(store_path), result=d.summary())
    write(d, scene, directory, prov)
    if args.json:
        print(cliutil.dumps(d.summary(), nulls="nan"))
    else:
        print("\n".join(lines(d, scene)))
        print(f"  written: {directory}/report.md, design.csv" + (", design_rho_pm.png" if d.p_m_fem else ""))
    if not d.ok:
        print(f"error: {d.message}", file=sys.stderr)
        return 1
    return 0
