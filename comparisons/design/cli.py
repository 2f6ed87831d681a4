"""``python -m comparisons design SCENE --density RHO``: the FE-verified design's command line
(:func:`comparisons.design.study.fe_design`; what it writes: :mod:`comparisons.design.report`)."""
import sys
from pathlib import Path

from base.cli import add_common
from base.progress import show_progress
from base.strict_json import dumps

from .. import report as rep
from ..sweeps.store import store_arg
from .report import lines, write
from .study import MAX_RUNS, MAX_RUNS_OPTION, TOL, check_tol, fe_design, lumped_design


def add_parser(sub):

    from ..sweeps.cli import add_runner_options

    p = sub.add_parser("design",
                       help="the pulse whose FE end density meets a target: lumped design, FE-corrected")
    p.add_argument("scene", help="scene file (TOML): geometry, powder, pulse shape and cycles")
    p.add_argument("--density", required=True, help="target end density: kg/m^3, or with a unit (3g/cm3)")
    p.add_argument("--period", default=None,
                   help="'auto' (the lumped optimum, then an FE line search around it) or a period: s, or "
                        "with a unit (29us); default the scene's")
    p.add_argument("--below-threshold", action="store_true",
                   help="never a pulse at which the FE (or the lumped model) reaches zero porosity")
    p.add_argument("--tol", type=TOL.arg, default=1e-3,
                   help="relative tolerance of the FE density, in [1e-6, 0.05] (default 1e-3)")
    p.add_argument("--max-runs", type=MAX_RUNS_OPTION.arg, default=MAX_RUNS,
                   help=f"most FE runs (>= 3; default {MAX_RUNS})")
    p.add_argument("--out", default="out/design", help="output directory (default out/design)")
    p.add_argument("--store", default=None, type=store_arg,
                   help="SQLite store of the FE runs (default OUT/store.sqlite)")
    add_runner_options(p, what="FE runs")
    add_common(p, quiet=False)  # --set, --json
    p.set_defaults(func=main)
    return p


def main(args):
    from fem.settings import load_scene
    from lumped.design import parse_density, parse_period
    from lumped.scene import parse_overrides
    from lumped.solver import Prepared


    rho = parse_density(args.density)
    period = args.period
    if period is not None and period.strip().lower() != "auto":
        period = parse_period(period)
    elif period is not None:
        period = "auto"
    scene = load_scene(args.scene, parse_overrides(args.set))
    check_tol(args.tol)
    prepared = Prepared(scene)  # the lumped model of the scene, once for the design
    lum = lumped_design(scene, rho, period=period, below_threshold=args.below_threshold,
                        prepared=prepared)  # its refusals before anything is written
    directory = rep.out_dir(args.out, "comparisons design")
    store_path = Path(args.store) if args.store else directory / "store.sqlite"
    progress = show_progress(args)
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
        print(dumps(d.summary(), nulls="nan"))
    else:
        print("\n".join(lines(d, scene)))
        print(f"  written: {directory}/report.md, design.csv" + (", design_rho_pm.png" if d.p_m_fem else ""))
    if not d.ok:
        print(f"error: {d.message}", file=sys.stderr)
        return 1
    return 0
