"""``python -m comparisons claims --out DIR [--json] [--quick]``: the claims, with the FE on the
sweep runner (``DIR/store.sqlite``, resumable; ``--workers``, ``--scheduler``). Running the same
command again reuses the stored FE points and writes the verdicts, CSVs, figures and report anew.
"""
import json
import time
from dataclasses import replace
from pathlib import Path

from base.progress import show_progress

from .. import report as rep
from ..sweeps.store import store_arg
from . import study

#: ``--elements``, ``--decrement``: :func:`comparisons.claims.study.claims`'s ranges.
ELEMENTS = replace(study.ELEMENTS, name="--elements")
DECREMENT = replace(study.DECREMENT, name="--decrement")


def add_parser(sub):
    from ..sweeps.cli import add_runner_options

    p = sub.add_parser("claims", help="the paper's conclusions checked by the lumped model and the FE "
                                      "(endless train and one pulse), with verdicts")
    p.add_argument("--out", default="out/claims", help="output directory (default out/claims)")
    p.add_argument("--quick", action="store_true",
                   help="a small grid and coarse meshes (a smoke test of the pipeline, not a result)")
    p.add_argument("--elements", type=ELEMENTS.arg, default=None,
                   help="powder elements of the finer FE mesh across a layer of R0 (default 40; quick 8)")
    p.add_argument("--decrement", type=DECREMENT.arg, default=1.0,
                   help="every curve under a damped train of this decrement (to rest; its one pulse its "
                        "first hump) in place of the paper's endless train (default 1: the endless train)")
    p.add_argument("--store", default=None, type=store_arg, help="the sweep store (default DIR/store.sqlite)")
    p.add_argument("--json", action="store_true", help="print the verdicts as JSON")
    add_runner_options(p, "FE points")
    p.set_defaults(func=main)
    return p


def main(args):
    from .cases import GRIDS
    from .plots import plot_all
    from .report import write
    from .table import CSV_COLUMNS, convergence, csv_rows

    grid = "quick" if args.quick else "full"
    directory = rep.out_dir(args.out, "comparisons claims")
    store = Path(args.store) if args.store else directory / "store.sqlite"
    progress = show_progress(args)
    t0 = time.perf_counter()
    # a scheduler that cannot be reached (exit 2), a sweep aborted (1): comparisons.cli.run_command
    audit = study.claims(grid, store, args.elements, args.decrement, args.workers, progress, args.scheduler,
                         args.allow_mixed_versions)
    computed, verdicts = audit.computed, audit.verdicts
    info = {"grid": grid, "elements": args.elements or GRIDS[grid]["elements"],
            "elements_powder_min": GRIDS[grid]["elements_powder_min"], "decrement": args.decrement}
    prov = rep.provenance("claims", f"comparisons.claims (grid '{grid}')", store=str(store), **info)
    rep.write_csv(directory / "claims.csv", csv_rows(verdicts), prov, CSV_COLUMNS)
    rep.write_csv(directory / "points.csv", computed.rows, prov)
    conv = convergence(computed.rows)
    figures = plot_all(computed.data, directory)
    write(directory, prov, computed, verdicts, conv, figures, info, time.perf_counter() - t0, args.workers)
    out = audit.to_json()
    if args.json:
        print(json.dumps(out))
    else:
        w = max(len(o["id"]) for o in out)
        print(f"{'claim':{w}s}  lumped        fem           fem_one_pulse lumped_one_pulse")
        for o in out:
            print(f"{o['id']:{w}s}  " + " ".join(f"{o[m]:13s}" for m in ("lumped", "fem", "fem_one_pulse",
                                                                          "lumped_one_pulse")))
        print(f"written: {directory}/report.md, claims.csv, points.csv, {', '.join(figures)}")
    return 0
