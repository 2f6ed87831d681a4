"""``python -m comparisons sweep SPEC --store FILE.sqlite`` and ``sweep-export FILE.sqlite --csv OUT.csv``.

Exit codes: 0 done (failed cases are recorded, not fatal), 1 aborted (workers kept dying),
2 bad input (spec, model, store, scheduler), 130 interrupted (finished cases are stored).
"""
import importlib
import json
import sys
from pathlib import Path

from lumped import cliutil
from lumped.scene import SceneError, parse_overrides

from . import models, runner, spec as spec_mod, store as store_mod


_Parser = cliutil.ArgumentParser  # one line and exit 2, like every other bad input


def build_parser():
    p = _Parser(prog="python -m comparisons", description="Parameter sweeps of the compaction models.")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    s = sub.add_parser("sweep", help="run a sweep spec, storing every finished case (resumable)")
    s.add_argument("spec", help="sweep spec (TOML): base scene and axes")
    s.add_argument("--store", required=True, help="SQLite file of results (created if missing)")
    s.add_argument("--model", default=None,
                   help="lumped (default, or the spec's 'model'), fem, or an importable module:function")
    s.add_argument("--workers", type=int, default=None, help="local worker processes (default: CPU count)")
    s.add_argument("--scheduler", default=None,
                   help="run on a dask.distributed cluster: scheduler address (tcp://host:8786) or scheduler file")
    s.add_argument("--retry-failed", action="store_true", help="run again the cases stored as failed")
    s.add_argument("--set", dest="overrides", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="override a key of the base scene (repeatable)")
    s.add_argument("--dry-run", action="store_true", help="only count the cases and what is stored")
    s.add_argument("--no-progress", action="store_true", help="no progress bar")
    e = sub.add_parser("sweep-export", help="write a store's cases as CSV")
    e.add_argument("store", help="SQLite file written by 'sweep'")
    e.add_argument("--csv", required=True, help="output CSV file")
    e.add_argument("--model", default=None, help="only the cases of this model")
    e.add_argument("--units", choices=("si", "human"), default="si",
                   help="si (default, as stored) or human: mm, us, GPa, g/cm^3 where the column's unit is known")
    e.add_argument("--spec", default=None, help="only the cases of this spec (in its order)")
    e.add_argument("--set", dest="overrides", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="with --spec: the --set overrides the sweep was run with")
    for name in SCRIPTS:  # the comparison scripts: each module adds its own subcommand
        importlib.import_module(f".{name}", __package__).add_parser(sub)
    return p


SCRIPTS = ("crosscheck", "uniformity", "work_precision", "stability", "sweep_plot")


def _fail(msg, code=2):
    return cliutil.error(msg, code)


def _sweep(args):
    if args.workers is not None and args.workers < 1:
        return _fail(f"--workers must be >= 1 (got {args.workers})")
    if args.workers is not None and args.scheduler:
        print("note: --workers is ignored with --scheduler (the cluster has its workers)", file=sys.stderr)
    try:
        overrides = parse_overrides(args.overrides)
        spec = spec_mod.load_spec(args.spec, overrides)
        model = args.model or spec.model or "lumped"
        models.check_available(model)
    except (spec_mod.SpecError, SceneError, models.ModelError) as err:
        return _fail(err)
    cases = spec.cases()
    if all(c.error is not None for c in cases):  # a mistake in the base scene, not a sweep
        c = cases[0]
        return _fail(f"spec '{spec.path}': every case is an invalid scene"
                     + (f" (first: {json.dumps(c.axes)})" if c.axes else "") + f": {c.error}")
    if args.dry_run:
        return _dry_run(args, spec, model, cases)
    try:
        with store_mod.Store(args.store) as st:
            try:
                report = runner.run_sweep(spec, st, model, workers=args.workers, scheduler=args.scheduler,
                                          retry_failed=args.retry_failed, progress=not args.no_progress,
                                          cases=cases)
            except KeyboardInterrupt as err:
                report = getattr(err, "report", None)
                done = f" ({report.stored_before + report.ran} of {report.n_cases} stored)" if report else ""
                print(f"interrupted{done}; run the same command again to resume", file=sys.stderr)
                return 130
            except runner.SweepAborted as err:
                return _fail(err, 1)
    except (runner.SchedulerError, store_mod.StoreError) as err:
        return _fail(err)
    for line in report.lines():
        print(line)
    print(f"store: {args.store}")
    return 0


def _dry_run(args, spec, model, cases):
    """Count the cases and what the store holds of them (without creating the store)."""
    stored = {}
    if Path(args.store).exists():
        try:
            with store_mod.Store(args.store, create=False) as st:
                stored = st.statuses(model)
        except store_mod.StoreError as err:
            return _fail(err)
    n_ok = sum(stored.get((c.key, c.scene_hash)) == "ok" for c in cases)
    n_failed = sum(stored.get((c.key, c.scene_hash)) == "failed" for c in cases)
    n_invalid = sum(c.error is not None for c in cases)
    shape = " x ".join(str(len(a.values)) for a in spec.axes) or "1"
    print(f"{len(cases)} cases ({shape}; {n_invalid} invalid scenes), model {model}: {n_ok} stored ok, "
          f"{n_failed} stored failed, {len(cases) - n_ok - (0 if args.retry_failed else n_failed)} to run")
    return 0


def _export(args):
    try:
        cases = None
        if args.spec:
            cases = spec_mod.load_spec(args.spec, parse_overrides(args.overrides)).cases()
        elif args.overrides:
            return _fail("--set needs --spec")
        with store_mod.Store(args.store, create=False) as st:
            n = store_mod.export_csv(st, args.csv, model=args.model, cases=cases, units=args.units)
    except (spec_mod.SpecError, SceneError, store_mod.StoreError) as err:
        return _fail(err)
    except OSError as err:
        return _fail(f"cannot write '{args.csv}': {err}")
    print(f"{n} cases written to {args.csv}")
    return 0


def main(argv=None):
    args = build_parser().parse_args(argv)
    if getattr(args, "func", None) is not None:  # a comparison script
        from .cli_util import run_command

        return run_command(args.func, args)
    return cliutil.run_command(_sweep if args.command == "sweep" else _export, args,
                               input_errors=(spec_mod.SpecError, models.ModelError, store_mod.StoreError,
                                             runner.SchedulerError),
                               run_errors=(runner.SweepAborted,),
                               interrupted="interrupted; run the same command again to resume")
