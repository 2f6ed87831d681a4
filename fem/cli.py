"""Command line: ``python -m fem run SCENE [--set k=v ...] [--out DIR] [--json]``,
``python -m fem refine SCENE [--levels N]`` (see :mod:`fem.refine`) and ``python -m fem render``
(see :mod:`fem.render`). ``run`` is estimated first (steps, memory: :mod:`fem.cost`) and
refused above ``--max-steps`` / ``--max-memory``; ``--out DIR`` is replaced as one unit
(``--force`` to replace a result it holds; :class:`fem.output.ResultDir`).

``run --json`` prints the run's JSON keys (SI units; scripts depend on them, see
:data:`fem.result.JSON_KEYS` and :class:`fem.result.FemResult`): ``rho_end`` (kg/m^3, the powder's
unloaded density, the lumped model's counterpart), ``rho_loaded`` (under the final load),
``theta_min``, ``theta_max``, ``theta_std`` (mass-weighted), ``theta_end``, ``reached_zero``,
``t_end`` (s), ``t_compacted`` (s), ``ended_by`` (``"rest"``, ``"recompacting"``,
``"zero_porosity"``, ``"time_cap"``), ``energy_residual`` (fraction of the work of ``p_c``),
``max_tension`` (Pa), ``dilation``, ``gap_rod``, ``gap_shell`` (m), ``steps``, ``runtime_s``,
``integrator``, ``recompaction_rate`` (gain of the unloaded density per period over the last
window, null without one), ``rho_limit`` (kg/m^3, the extrapolated limit of geometrically decaying
gains, else null), ``elastic_strain`` (largest elastic volume strain of the powder), ``warnings``
(list of one-line messages: what the numbers are not to be trusted for, e.g. a strain beyond the
elastic law's range; :func:`fem.result.result_warnings`). Without
``--json``: a short summary in g/cm^3, us, GPa, mm. A run interrupted (Ctrl-C) or failed with
``--out`` leaves the frames written and ``summary.json`` with ``ended_by`` ``"interrupted"`` or
``"error"``.
Exit codes (:mod:`base.cli`, shared with ``lumped`` and ``comparisons``): 0 done, 1 a run
that went wrong (one ``error:`` line naming time and element), 2 bad input (one ``error:`` line
naming the key or argument), 130 interrupted.
"""
import sys

from base.cli import ArgumentParser, add_common, error, run_command
from base.progress import show_progress
from base.strict_json import dumps
from lumped.scene import parse_overrides

from .settings import load_scene


def cmd_run(args):
    from .mesh import POWDER
    from .scene_run import run
    from .solver import FemRunError

    scene = load_scene(args.scene, parse_overrides(args.set or []))
    try:
        r = run(scene, out=args.out, progress=show_progress(args), force=args.force,
                max_steps=args.max_steps, max_memory=args.max_memory * 1e9,
                max_work=args.max_work, max_output=args.max_output * 1e6)
    except FemRunError as err:
        error(err, 1)
        if args.out:
            print(f"  frames written so far are in {err.out}", file=sys.stderr)
        return 1
    except KeyboardInterrupt as err:
        where = f"; the frames written so far are in {err.out} (ended_by: interrupted)" if args.out else ""
        print(f"interrupted{where}", file=sys.stderr)
        return 130
    if args.json:
        print(dumps(r.summary()))
        return 0
    pw = scene.powder
    rp = r.region == POWDER
    print(scene.title)
    print(f"  FE ({r.integrator}, {int(rp.sum())} powder + {int((~rp).sum())} shell elements)")
    print(f"  end density   {r.rho_end / 1e3:.4f} g/cm^3 unloaded, {r.rho_loaded / 1e3:.4f} under load  "
          f"(from {pw.rho0 / 1e3:.4f}, full {pw.rho_max / 1e3:.4f} g/cm^3)")
    print(f"  porosity      {r.theta_min:.4f} .. {r.theta_max:.4f}  (mass-weighted std {r.theta_std:.4f})")
    print(f"  interface     R = {r.x[int(rp.sum())] * 1e3:.4f} mm, outer R_c = {r.x[-1] * 1e3:.4f} mm")
    print(f"  ended by      {r.ended_by} at t = {r.t_end * 1e6:.3f} us after {r.steps} steps "
          f"({r.runtime_s:.2f} s); compacted at {r.t_compacted * 1e6:.3f} us")
    if r.ended_by == "recompacting":
        limit = (f"; the gains decay geometrically towards {r.rho_limit / 1e3:.4f} g/cm^3 (extrapolated)"
                 if r.rho_limit is not None else "; the gains do not decay geometrically: no limit")
        print(f"  recompaction  {100 * r.recompaction_rate:+.3g} % per period under the endless train{limit}")
    print(f"  max tension   {r.max_tension / 1e9:.4f} GPa (radial or hoop, powder, after compaction); "
          f"dilation {r.dilation:.3g}")
    print(f"  gaps          rod {r.gap_rod * 1e6:.3g} um, shell {r.gap_shell * 1e6:.3g} um")
    print(f"  energy        work {r.energy['work'] / 1e3:.4g} kJ/m, residual {100 * r.energy_residual:.2g} %")
    for w in r.warnings:
        print(f"  WARNING       {w}")
    if args.out:
        print(f"  written       {args.out}/result.xdmf, {args.out}/summary.json")
    return 0


def cmd_refine(args):
    from .refine import refinement_study

    scene = load_scene(args.scene, parse_overrides(args.set or []))
    out = refinement_study(scene, levels=args.levels, progress=show_progress(args),
                           max_steps=args.max_steps, max_memory=args.max_memory * 1e9,
                           max_work=args.max_work)
    if args.json:
        print(dumps(out, nulls="nan"))
        return 0
    print(scene.title)
    for row in out["levels"]:
        print(f"  {row['elements_powder']:5d} + {row['elements_shell']:4d} elements: rho_end "
              f"{row['rho_end'] / 1e3:.5f} g/cm^3 ({row['ended_by']} at {row['t_end'] * 1e6:.1f} us)")
    if len(out["levels"]) < 3:
        print(f"  {len(out['levels'])} level(s): an observed order needs three (--levels 3)")
    elif out["order"] is not None:
        extra = (f", extrapolated rho_end {out['rho_extrapolated'] / 1e3:.5f} +- "
                 f"{out['rho_error'] / 1e3:.5f} g/cm^3" if out["rho_extrapolated"] is not None else "")
        print(f"  observed order {out['order']:.2f}{extra}")
    else:
        print("  no monotone convergence over the last three levels: no order")
    return 0


def add_limits(p, what):
    """``--max-steps``, ``--max-memory``: refuse ``what`` estimated above them (:mod:`fem.cost`)."""
    from .cost import MAX_MEMORY, MAX_MEMORY_OPTION, MAX_STEPS, MAX_STEPS_OPTION, MAX_WORK, MAX_WORK_OPTION

    p.add_argument("--max-steps", type=MAX_STEPS_OPTION.arg, default=MAX_STEPS, metavar="N",
                   help=f"refuse {what} estimated above N steps to the time cap (default {MAX_STEPS:.3g})")
    p.add_argument("--max-work", type=MAX_WORK_OPTION.arg, default=MAX_WORK, metavar="N",
                   help=f"refuse {what} estimated above N element-steps of work to its expected end "
                        f"(default {MAX_WORK:.3g}; an implicit step counts as several)")
    p.add_argument("--max-memory", type=MAX_MEMORY_OPTION.arg, default=MAX_MEMORY / 1e9, metavar="GB",
                   help=f"refuse {what} estimated above GB of arrays (default {MAX_MEMORY / 1e9:g})")


def main(argv=None):
    from .render.cli import render_main
    from .solver import FemRunError

    args = build_parser().parse_args(argv)
    if args.fn is render_main:  # render maps its own errors (RenderError, RenderFailed)
        return render_main(args)
    return run_command(args.fn, args, run_errors=(FemRunError,))


def build_parser():
    """The parser of ``python -m fem`` and its subcommands."""
    from .render.cli import add_render_parser

    ap = ArgumentParser(prog="python -m fem", description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="command", required=True, parser_class=ArgumentParser)
    p = sub.add_parser("run", help="run the FE model of a scene to its end")
    p.add_argument("scene", help="scene file (TOML)")
    add_common(p, out="directory for result.xdmf (+ .h5) and summary.json")
    p.add_argument("--force", action="store_true",
                   help="replace the result --out holds (once the new run is complete)")
    add_limits(p, "a run")
    from .cost import MAX_OUTPUT, MAX_OUTPUT_OPTION

    p.add_argument("--max-output", type=MAX_OUTPUT_OPTION.arg, default=MAX_OUTPUT / 1e6, metavar="MB",
                   help=f"with --out: refuse a run estimated to write more than MB of frames (default "
                        f"{MAX_OUTPUT / 1e6:g})")
    p.set_defaults(fn=cmd_run)
    p = sub.add_parser("refine",
                       help="rho_end under mesh (and implicit step) refinement: order, extrapolation")
    p.add_argument("scene", help="scene file (TOML)")
    add_common(p)
    from .refine import LEVELS

    p.add_argument("--levels", type=LEVELS.arg, default=3,
                   help="refinement levels, x2 each (default 3)")
    add_limits(p, "the study if a level is")
    p.set_defaults(fn=cmd_refine)
    add_render_parser(sub)
    return ap
