"""``python -m comparisons stability --out DIR``: the stability study's command line
(:mod:`comparisons.stability.study`)."""
from pathlib import Path

from base.checks import did_you_mean
from base.cli import add_common
from base.progress import show_progress
from base.strict_json import dumps

from .. import report as rep
from ..errors import BadInput
from ..sweeps.cli import add_runner_options
from ..sweeps.store import store_arg
from .report import outcome, write
from .runs import TIME_LIMIT, TIME_LIMIT_S
from .study import CASES, POWDERS, build_cases, model_target, rows_of


def add_parser(sub):
    p = sub.add_parser("stability", help="stiff and extreme cases by both models, each under a time limit")
    p.add_argument("--out", default="out/stability", help="output directory (default out/stability)")
    p.add_argument("--store", default=None, type=store_arg,
                   help="SQLite store (default OUT/store.sqlite; resumable)")
    p.add_argument("--time-limit", type=TIME_LIMIT.arg, default=TIME_LIMIT_S,
                   help=f"wall-clock seconds per model and case (default {TIME_LIMIT_S:g})")
    p.add_argument("--powders", default=",".join(POWDERS), help="powders (default %(default)s)")
    p.add_argument("--cases", default=None,
                   help="only these cases (names separated by commas; see the report)")
    add_runner_options(p)
    add_common(p, set_=False, quiet=False)  # --json
    p.set_defaults(func=main)
    return p


def main(args):
    from lumped.powders import POWDERS as KNOWN

    from ..sweeps.caselist import CaseList
    from ..sweeps.runner import run_sweep
    from ..sweeps.store import Store

    powders = tuple(x.strip() for x in args.powders.split(","))
    for p in powders:
        if p not in KNOWN:
            raise BadInput(f"--powders: unknown powder '{p}'{did_you_mean(p, KNOWN)}; built-in: "
                           f"{', '.join(KNOWN)}")
    names = None
    if args.cases:
        names = [x.strip() for x in args.cases.split(",")]
        known = [c[0] for c in CASES]
        for n in names:
            if n not in known:
                raise BadInput(f"--cases: unknown case '{n}'{did_you_mean(n, known)}; cases: "
                               f"{', '.join(known)}")
    directory = rep.out_dir(args.out, "comparisons stability")
    store_path = Path(args.store) if args.store else directory / "store.sqlite"
    cases, meta = build_cases(powders, names, directory)
    target = model_target(args.time_limit)
    # a scheduler that cannot be reached (exit 2), a sweep aborted (1): comparisons.cli.run_command
    with Store(store_path) as st:
        sweep = run_sweep(CaseList("stability", tuple(cases)), st, target, workers=args.workers,
                          scheduler=args.scheduler, progress=show_progress(args),
                          allow_mixed_versions=args.allow_mixed_versions)
        stored = {(r["case_key"], r["scene_hash"]): r for r in st.rows(target)}
    rows = rows_of(cases, meta, [stored.get((c.key, c.scene_hash)) for c in cases])
    prov = rep.provenance("stability", "comparisons.stability.CASES over scenes/default.toml",
                          time_limit_s=args.time_limit, powders=powders, store=str(store_path))
    write(directory, prov, rows, args.time_limit, sweep)
    if args.json:
        print(dumps(rows, default=str, nulls="nan"))
    else:
        for x in rows:
            print(f"{x['case']:20s} {x['powder']:9s} lumped: {outcome(x, 'lumped')[:60]:60s} FE: "
                  f"{outcome(x, 'fem')[:70]}")
        print(f"written: {directory}/report.md, stability.csv")
    return 0
