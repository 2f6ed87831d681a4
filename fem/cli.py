"""Command line: ``python -m fem run SCENE [--set k=v ...] [--out DIR] [--json]``,
``python -m fem refine SCENE [--levels N]`` (see :mod:`fem.refine`) and ``python -m fem render``
(see :mod:`fem.render`).

``run --json`` prints the run's JSON keys (SI units; scripts depend on them, see
:data:`fem.result.JSON_KEYS` and :class:`fem.result.FemResult`): ``rho_end`` (kg/m^3, the powder's
unloaded density, the lumped model's counterpart), ``rho_loaded`` (under the final load),
``theta_min``, ``theta_max``, ``theta_std`` (mass-weighted), ``theta_end``, ``reached_zero``,
``t_end`` (s), ``t_compacted`` (s), ``ended_by`` (``"rest"``, ``"zero_porosity"``,
``"time_cap"``), ``energy_residual`` (fraction of the work of ``p_c``), ``max_tension`` (Pa),
``dilation``, ``gap_rod``, ``gap_shell`` (m), ``steps``, ``runtime_s``, ``integrator``. Without
``--json``: a short summary in g/cm^3, us, GPa, mm.
Bad input: one message naming the key, exit code 2; a run that goes wrong: its message (time,
element), exit code 1.
"""
import argparse
import json
import sys

from lumped.scene import SceneError, load_scene, parse_overrides


def cmd_run(args):
    from .solver import run
    from .solver import FemRunError

    scene = load_scene(args.scene, parse_overrides(args.set or []))
    progress = not args.json and sys.stderr.isatty()
    try:
        r = run(scene, out=args.out, progress=progress)
    except FemRunError as err:
        print(f"error: {err}", file=sys.stderr)
        if args.out:
            print(f"  frames written so far are in {args.out}", file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps(r.summary()))
        return 0
    pw = scene.powder
    rp = r.region == 0
    print(scene.title)
    print(f"  FE ({r.integrator}, {int(rp.sum())} powder + {int((~rp).sum())} shell elements)")
    print(f"  end density   {r.rho_end / 1e3:.4f} g/cm^3 unloaded, {r.rho_loaded / 1e3:.4f} under load  "
          f"(from {pw.rho0 / 1e3:.4f}, full {pw.rho_max / 1e3:.4f} g/cm^3)")
    print(f"  porosity      {r.theta_min:.4f} .. {r.theta_max:.4f}  (mass-weighted std {r.theta_std:.4f})")
    print(f"  interface     R = {r.x[int(rp.sum())] * 1e3:.4f} mm, outer R_c = {r.x[-1] * 1e3:.4f} mm")
    print(f"  ended by      {r.ended_by} at t = {r.t_end * 1e6:.3f} us after {r.steps} steps "
          f"({r.runtime_s:.2f} s); compacted at {r.t_compacted * 1e6:.3f} us")
    print(f"  max tension   {r.max_tension / 1e9:.4f} GPa (radial or hoop, powder, after compaction); "
          f"dilation {r.dilation:.3g}")
    print(f"  gaps          rod {r.gap_rod * 1e6:.3g} um, shell {r.gap_shell * 1e6:.3g} um")
    print(f"  energy        work {r.energy['work'] / 1e3:.4g} kJ/m, residual {100 * r.energy_residual:.2g} %")
    if args.out:
        print(f"  written       {args.out}/result.xdmf, {args.out}/summary.json")
    return 0


def cmd_refine(args):
    from .refine import refinement_study

    if args.levels < 1:
        raise SceneError(f"--levels must be >= 1 (got {args.levels})")
    scene = load_scene(args.scene, parse_overrides(args.set or []))
    out = refinement_study(scene, levels=args.levels, progress=not args.json and sys.stderr.isatty())
    if args.json:
        print(json.dumps(out))
        return 0
    print(scene.title)
    for row in out["levels"]:
        print(f"  {row['elements_powder']:5d} + {row['elements_shell']:4d} elements: rho_end "
              f"{row['rho_end'] / 1e3:.5f} g/cm^3 ({row['ended_by']} at {row['t_end'] * 1e6:.1f} us)")
    if out["order"] is not None:
        extra = (f", extrapolated rho_end {out['rho_extrapolated'] / 1e3:.5f} g/cm^3"
                 if out["rho_extrapolated"] is not None else "")
        print(f"  observed order {out['order']:.2f}{extra}")
    else:
        print("  no monotone convergence over the last three levels: no order")
    return 0


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m fem", description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="command", required=True)
    p = sub.add_parser("run", help="run the FE model of a scene to its end")
    p.add_argument("scene", help="scene file (TOML)")
    p.add_argument("--set", action="append", metavar="SECTION.KEY=VALUE", help="override a scene key")
    p.add_argument("--out", metavar="DIR", help="write result.xdmf (+ .h5) and summary.json here")
    p.add_argument("--json", action="store_true", help="print the JSON keys (SI units)")
    p.set_defaults(fn=cmd_run)
    p = sub.add_parser("refine", help="rho_end under mesh (and implicit step) refinement: order, extrapolation")
    p.add_argument("scene", help="scene file (TOML)")
    p.add_argument("--set", action="append", metavar="SECTION.KEY=VALUE", help="override a scene key")
    p.add_argument("--levels", type=int, default=3, help="refinement levels, x2 each (default 3)")
    p.add_argument("--json", action="store_true", help="print JSON (SI units)")
    p.set_defaults(fn=cmd_refine)
    try:
        from .render import add_render_parser
    except ImportError:  # rendering needs pyvista; running does not
        add_render_parser = None
    if add_render_parser is not None:
        add_render_parser(sub)
    args = ap.parse_args(argv)
    try:
        if hasattr(args, "fn"):
            return args.fn(args)
        return args.func(args)
    except SceneError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except OSError as err:  # e.g. an --out directory that cannot be written
        print(f"error: {err}", file=sys.stderr)
        return 2
