"""``python -m comparisons crosscheck [SCENE] --out DIR [--json] [--quick]``: the command line of the
cross-check (:func:`comparisons.crosscheck.study.crosscheck`)."""

from base.cli import add_common
from base.progress import show_progress
from base.strict_json import dumps

from .. import report as rep
from .report import verdict, warnings, write
from .study import DEFAULT_SCENE, ELEMENTS, LEVELS, crosscheck


def add_parser(sub):
    p = sub.add_parser("crosscheck",
                       help="both models on one scene: FE refined x3, extrapolated, the verdict split by "
                            "cause")
    p.add_argument("scene", nargs="?", default=str(DEFAULT_SCENE),
                   help="scene file (default scenes/default.toml)")
    p.add_argument("--out", default="out/crosscheck", help="output directory (default out/crosscheck)")
    p.add_argument("--levels", type=LEVELS.arg, default=3,
                   help="FE mesh levels, refined by 2 (>= 2, default 3)")
    p.add_argument("--elements", type=ELEMENTS.arg, default=None,
                   help="powder elements of the finest FE mesh (default: the scene's)")
    p.add_argument("--quick", action="store_true",
                   help="leave out the stiff-limit runs (the split then lacks its uniformity and elastic "
                        "parts)")
    add_common(p)  # --set, --json, --quiet
    p.set_defaults(func=main)
    return p


def main(args):
    from fem.settings import load_scene
    from lumped.scene import parse_overrides

    from ..errors import BadInput

    if args.levels < 2:
        raise BadInput(f"--levels must be >= 2 (got {args.levels})")
    if args.elements is not None and args.elements < 2 ** (args.levels - 1) * 2:
        raise BadInput(f"--elements must be >= {2 ** args.levels} for {args.levels} levels (got "
                       f"{args.elements})")
    scene = load_scene(args.scene, parse_overrides(args.set))
    from fem.refine import check_levels
    from lumped.scene import with_overrides

    top = scene if args.elements is None else with_overrides(scene, {"fem.elements_powder": args.elements})
    check_levels(top, args.levels, finest=True, command="crosscheck")  # before anything is written
    rep.check_out_dir(args.out, "comparisons crosscheck")
    from .runs import TrainRefused, plans_of

    try:  # every level estimated (and refused above the FE's limits) before --out is made
        plans_of(scene, args.levels, None, args.elements)
    except TrainRefused:
        pass  # an endless train the FE cannot run: the split runs a finite one, planned as it goes
    directory = rep.out_dir(args.out, "comparisons crosscheck")
    progress = show_progress(args)
    # a failed FE run is exit 1 with its one line: comparisons.cli.run_command
    cc = crosscheck(scene, levels=args.levels, finest=args.elements, progress=progress, quick=args.quick)
    prov = rep.provenance("crosscheck", {"file": str(args.scene), "overrides": args.set,
                                         "scene": cc.scene.to_dict()},
                          levels=args.levels, quick=args.quick)
    write(cc, directory, prov)
    if args.json:
        print(dumps(cc.summary(), nulls="nan"))
    else:
        print(cc.scene.title)
        for note in cc.notes:
            print("  " + note)
        print("  " + verdict(cc))
        for w in warnings(cc):
            print("  WARNING: " + w)
        print(f"  written: {directory}/report.md, crosscheck.csv, crosscheck_causes.png, "
              "crosscheck_history.png, "
              "crosscheck_theta.png")
    return 0
