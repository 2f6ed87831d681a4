"""``python -m comparisons crosscheck [SCENE] --out DIR [--json] [--quick] [--max-steps N] [--max-work
N]``: the command line of the cross-check (:func:`comparisons.crosscheck.study.crosscheck`; the limits
of one FE run, :func:`comparisons.crosscheck.runs.limits`)."""
import math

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
    from fem.cost import MAX_STEPS_OPTION, MAX_WORK_OPTION

    from .runs import MAX_STEPS, MAX_WORK

    p.add_argument("--max-steps", type=MAX_STEPS_OPTION.arg, default=MAX_STEPS, metavar="N",
                   help=f"refuse an FE run estimated above N steps to its time cap (default {MAX_STEPS:g}: "
                        "the runs end by their end rule long before the cap)")
    p.add_argument("--max-work", type=MAX_WORK_OPTION.arg, default=MAX_WORK, metavar="N",
                   help=f"refuse an FE run estimated above N element-steps of work to its expected end "
                        f"(default {MAX_WORK:.3g}; an implicit step counts as several)")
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

    from .runs import TrainRefused, ladder_finest, plans_of

    finest = ladder_finest(scene, args.levels, args.elements)[0]  # a thin layer's automatic mesh: raised
    top = scene if finest is None else with_overrides(scene, {"fem.elements_powder": finest})
    check_levels(top, args.levels, finest=True, command="crosscheck")  # before anything is written
    rep.check_out_dir(args.out, "comparisons crosscheck")
    try:  # every level estimated (and refused above the FE's limits) before --out is made
        plans_of(scene, args.levels, None, finest, args.max_steps, args.max_work)
    except TrainRefused:
        pass  # an endless train the FE cannot run: the split runs a finite one, planned as it goes
    directory = rep.out_dir(args.out, "comparisons crosscheck")
    progress = show_progress(args)
    # a failed FE run is exit 1 with its one line: comparisons.cli.run_command
    cc = crosscheck(scene, levels=args.levels, finest=args.elements, progress=progress, quick=args.quick,
                    max_steps=args.max_steps, max_work=args.max_work)
    prov = rep.provenance("crosscheck", {"file": str(args.scene), "overrides": args.set,
                                         "scene": cc.scene.to_dict()},
                          levels=args.levels, quick=args.quick,
                          **{k: (None if v == math.inf else v)  # None: no limit (JSON has no inf)
                             for k, v in (("max_steps", args.max_steps), ("max_work", args.max_work))})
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
