"""Command line: ``python -m lumped run | threshold | figure N | figures``.

Scripts depend on the JSON keys (SI units): ``run --json`` gives ``rho_end`` (kg/m^3),
``theta_end``, ``reached_zero``, ``impact_speed`` (m/s), ``t_end`` (s), ``t_compacted`` (s),
``stops``, ``ended_by``; ``threshold --json`` gives ``p_m0`` (Pa). Without ``--json`` a short
summary in g/cm^3, us, GPa.
Exit codes (:mod:`lumped.cliutil`, shared with ``fem`` and ``comparisons``): 0 done, 1 a run or
search that failed (``threshold``: no amplitude reaches zero porosity), 2 bad input, 130 Ctrl-C.
"""
import json

from . import cliutil
from .scene import load_scene, parse_overrides


def _scene(args):
    return load_scene(args.scene, parse_overrides(args.set or []))


def cmd_run(args):
    from .solver import solve

    scene = _scene(args)
    r = solve(scene)
    if args.json:
        print(json.dumps(r.summary()))
        return
    print(scene.title)
    print(f"  end density   {r.rho_end / 1e3:.4f} g/cm^3  (porosity {r.theta_end:.4f}, "
          f"from {scene.powder.rho0 / 1e3:.4f} g/cm^3, full {scene.powder.rho_max / 1e3:.4f} g/cm^3)")
    if r.ended_by == "creep":
        print(f"  ended by      creep: the quasi-static state p_el + p_c,el = p_m, limit of the endless train "
              f"(last computed stop {r.stops} at t = {r.t_end * 1e6:.3f} us)")
    else:
        print(f"  ended by      {r.ended_by} after {r.stops} stop(s), at t = {r.t_end * 1e6:.3f} us")
    if r.reached_zero:
        print(f"  zero porosity reached: elastic impact at {r.impact_speed:.2f} m/s (can crack the compact)")


def cmd_threshold(args):
    from .threshold import p_m0

    scene = _scene(args)
    p = p_m0(scene, rtol=args.rtol)
    if args.json:
        print(json.dumps({"p_m0": p}))
        return
    where = "step limit (T -> 0)" if scene.pulse.shape == "step" else f"T = {scene.pulse.period * 1e6:g} us"
    print(f"{scene.title}\n  threshold amplitude p_m0 = {p / 1e9:.4f} GPa at {where}")


def cmd_figure(args):
    from .figures import FIGURES, make_figure

    numbers = sorted(FIGURES) if args.command == "figures" else [args.number]
    for n in numbers:
        if n not in FIGURES:
            raise cliutil.InputError(f"figure must be one of {', '.join(map(str, sorted(FIGURES)))} (got {n})")
    cliutil.output_dir(args.out)
    for n in numbers:
        csv, png = make_figure(n, args.out, progress=not args.quiet)
        print(f"figure {n}: {csv} {png}")


def main(argv=None):
    ap = cliutil.ArgumentParser(prog="python -m lumped", description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="command", required=True, parser_class=cliutil.ArgumentParser)
    for name, fn, helptext in (("run", cmd_run, "run a scene to its end state"),
                               ("threshold", cmd_threshold, "threshold amplitude p_m0 at the scene's period")):
        p = sub.add_parser(name, help=helptext)
        p.add_argument("scene", help="scene file (TOML)")
        cliutil.add_common(p, quiet=False)
        p.set_defaults(fn=fn)
    from .threshold import RTOL_MIN

    sub.choices["threshold"].add_argument("--rtol", type=cliutil.float_in(RTOL_MIN, 1.0, hi_open=True),
                                          default=1e-4, help=f"relative tolerance, in [{RTOL_MIN:g}, 1)")
    p = sub.add_parser("figure", help="data (CSV) and plot (PNG) of one of the paper's figures")
    p.add_argument("number", type=int)
    p = sub.add_parser("figures", help="all of the paper's figures")
    for name in ("figure", "figures"):
        sub.choices[name].add_argument("--out", required=True, help="output directory")
        cliutil.add_common(sub.choices[name], set_=False, json=False)
        sub.choices[name].set_defaults(fn=cmd_figure)
    args = ap.parse_args(argv)
    return cliutil.run_command(args.fn, args)
