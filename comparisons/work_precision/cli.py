"""``python -m comparisons work-precision --out DIR``: the command line of the work-precision study
(:func:`comparisons.work_precision.study.work_precision`; ``--quick``: the default scene only, on
coarser series)."""

from base.checks import did_you_mean
from base.cli import add_common
from base.progress import show_progress
from base.strict_json import dumps

from .. import report as rep
from ..errors import BadInput
from .report import summary, write
from .study import OWN, SCENES, work_precision


def add_parser(sub):
    p = sub.add_parser("work-precision",
                       help="error against run time: lumped over rtol, FE over mesh and step")
    p.add_argument("--out", default="out/work_precision",
                   help="output directory (default out/work_precision)")
    p.add_argument("--scenes", default="short,default,long",
                   help="scenes (short: T = 5 us, default, long: T = 500 us; default %(default)s)")
    p.add_argument("--scene", default=None, metavar="FILE",
                   help="a scene file of its own (any pulse: a damped train, a table or a current trace) "
                        "in place of the built-in scenes, on the default scene's levels")
    p.add_argument("--quick", action="store_true",
                   help="a small version (default scene, coarse meshes): seconds")
    add_common(p, set_=False)  # --json, --quiet
    p.set_defaults(func=main)
    return p


def main(args):
    from fem.settings import load_scene

    from ..crosscheck.study import DEFAULT_SCENE

    if args.scene is not None:
        return main_own(args)
    names = [x.strip() for x in args.scenes.split(",")]
    for n in names:
        if n not in SCENES:
            raise BadInput(f"--scenes: unknown scene '{n}'{did_you_mean(n, SCENES)}; scenes: "
                           f"{', '.join(SCENES)}")
    if args.quick and names != ["default"]:
        if args.scenes != "short,default,long":
            raise BadInput("--quick runs the default scene only")
        names = ["default"]
    directory = rep.out_dir(args.out, "comparisons work-precision")
    base = load_scene(DEFAULT_SCENE)
    # a failed FE run is exit 1 with its one line: comparisons.cli.run_command
    out, stiff = work_precision(base, names, quick=args.quick, progress=show_progress(args))
    prov = rep.provenance("work-precision",
                          {"file": str(DEFAULT_SCENE), "scenes": {n: SCENES[n] for n in names}},
                          quick=args.quick)
    return finish(args, directory, prov, names, out, stiff)


def main_own(args):
    """``--scene FILE``: the series of that scene (its pulse of any shape) alone."""
    from fem.settings import load_scene

    if args.scenes != "short,default,long":
        raise BadInput("--scene and --scenes exclude each other (--scene runs its own scene alone)")
    base = load_scene(args.scene)  # a bad scene or trace: exit 2 with its one line, nothing written
    directory = rep.out_dir(args.out, "comparisons work-precision")
    out, stiff = work_precision(base, [OWN], quick=args.quick, progress=show_progress(args))
    prov = rep.provenance("work-precision", {"file": str(args.scene), "sha256": base.hash()},
                          quick=args.quick)
    return finish(args, directory, prov, [OWN], out, stiff)


def finish(args, directory, prov, names, out, stiff):
    write(directory, prov, out, stiff)
    s = summary(out, stiff)
    if args.json:
        print(dumps(s, nulls="nan"))
    else:
        for n in names:
            d = s[n]
            c = d["crossover"]
            print(f"{n}: FE reference {d['fem_reference']:.3f} +- "
                  f"{d['fem_reference'] * d['fem_reference_err']:.3f} kg/m^3"
                  + ("" if c is None else f"; implicit/explicit cost at equal error {c['ratio']:.3g}"))
        print(f"written: {directory}/report.md, work_precision.csv, work_precision.png")
    return 0
