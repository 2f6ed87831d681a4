"""``python -m comparisons sweep SPEC --store FILE.sqlite`` and ``sweep-export FILE.sqlite --csv OUT.csv``.

Exit codes: 0 done (failed cases are recorded, not fatal), 1 aborted (workers kept dying),
2 bad input (spec, model, store, scheduler; a spec above --max-cases; a store of another model
version without --allow-mixed-versions; an export over a store), 130 interrupted (finished cases
are stored).
"""
import importlib
import json
import os
import sys
from pathlib import Path

from tqdm import tqdm

from lumped import cliutil
from lumped.scene import SceneError, parse_overrides

from . import models, runner, spec as spec_mod, store as store_mod
from .cli_util import add_runner_options

MAX_WORKERS_PER_CPU = 8  # more local workers than this per CPU only thrash


_Parser = cliutil.ArgumentParser  # one line and exit 2, like every other bad input


def build_parser():
    p = _Parser(prog="python -m comparisons", description="Parameter sweeps of the compaction models.")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    s = sub.add_parser("sweep", help="run a sweep spec, storing every finished case (resumable)")
    s.add_argument("spec", help="sweep spec (TOML): base scene and axes")
    s.add_argument("--store", required=True, help="SQLite file of results (created if missing)")
    s.add_argument("--model", default=None,
                   help="lumped (default, or the spec's 'model'), fem, or an importable module:function")
    s.add_argument("--retry-failed", action="store_true", help="run again the cases stored as failed")
    s.add_argument("--set", dest="overrides", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="override a key of the base scene (repeatable)")
    s.add_argument("--dry-run", action="store_true", help="only count the cases and what is stored")
    s.add_argument("--max-cases", type=cliutil.positive_int, default=spec_mod.MAX_CASES,
                   help=f"refuse a spec of more cases than this (default {spec_mod.MAX_CASES:,})")
    add_runner_options(s)
    e = sub.add_parser("sweep-export", help="write a store's cases as CSV")
    e.add_argument("store", help="SQLite file written by 'sweep'")
    e.add_argument("--csv", required=True,
                   help="output CSV file (never the store itself; an SQLite file only with --force)")
    e.add_argument("--force", action="store_true", help="replace --csv even if it is an SQLite file")
    e.add_argument("--model", default=None, help="only the cases of this model")
    e.add_argument("--units", choices=("si", "human"), default="si",
                   help="si (default, as stored) or human: mm, us, GPa, g/cm^3 where the column's unit "
                        "is known")
    e.add_argument("--spec", default=None, help="only the cases of this spec (in its order)")
    e.add_argument("--set", dest="overrides", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="with --spec: the --set overrides the sweep was run with")
    e.add_argument("--max-cases", type=cliutil.positive_int, default=spec_mod.MAX_CASES,
                   help=f"with --spec: refuse a spec of more cases (default {spec_mod.MAX_CASES:,})")
    for name in SCRIPTS:  # the comparison scripts: each module adds its own subcommand
        importlib.import_module(f".{name}", __package__).add_parser(sub)
    return p


SCRIPTS = ("crosscheck", "uniformity", "work_precision", "stability", "sweep_plot", "design_report")


def _fail(msg, code=2):
    return cliutil.error(msg, code)


def _sweep(args):
    if args.workers is not None and args.workers < 1:
        return _fail(f"--workers must be >= 1 (got {args.workers})")
    if args.workers is not None and args.workers > MAX_WORKERS_PER_CPU * (os.cpu_count() or 1):
        return _fail(f"--workers {args.workers} is more than {MAX_WORKERS_PER_CPU} per CPU "
                     f"({MAX_WORKERS_PER_CPU * (os.cpu_count() or 1)} here); each worker is a process "
                     f"holding the model (~200 MB)")
    if args.workers is not None and args.scheduler:
        print("note: --workers is ignored with --scheduler (the cluster has its workers)", file=sys.stderr)
    try:
        overrides = parse_overrides(args.overrides)
        spec = spec_mod.load_spec(args.spec, overrides, args.max_cases)
        spec.check_size(args.max_cases)
        model = args.model or spec.model or "lumped"
        models.check_available(model)
    except (spec_mod.SpecError, SceneError, models.ModelError) as err:
        return _fail(err)
    first = next(iter(spec.iter_cases()))
    if first.error is not None and all(c.error is not None for c in spec.iter_cases()):
        # a mistake in the base scene, not a sweep
        return _fail(f"spec '{spec.path}': every case is an invalid scene"
                     + (f" (first: {json.dumps(first.axes)})" if first.axes else "") + f": {first.error}")
    if args.dry_run:
        return _dry_run(args, spec, model)
    try:
        with store_mod.Store(args.store) as st:
            try:
                report = runner.run_sweep(spec, st, model, workers=args.workers, scheduler=args.scheduler,
                                          retry_failed=args.retry_failed, progress=not args.quiet,
                                          allow_mixed_versions=args.allow_mixed_versions,
                                          max_cases=args.max_cases)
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


def _dry_run(args, spec, model):
    """Count the cases and what the store holds of them (without creating the store), streaming
    the cases; refuses what the run would refuse."""
    stored, claimed = {}, {}
    if Path(args.store).exists():
        try:
            with store_mod.Store(args.store, create=False) as st:
                st.check_version(model, models.model_version(model), args.allow_mixed_versions)
                stored, claimed = st.statuses(model), st.claimed(model)
        except store_mod.StoreError as err:
            return _fail(err)
    n_ok = n_failed = n_invalid = n_busy = 0
    for c in tqdm(spec.iter_cases(), total=spec.n_cases, unit="case", desc="counting", file=sys.stderr,
                  disable=args.quiet or spec.n_cases < 10_000, dynamic_ncols=True):
        status = stored.get((c.key, c.scene_hash))
        n_ok += status == "ok"
        n_failed += status == "failed"
        n_invalid += c.error is not None
        n_busy += status is None and (c.key, c.scene_hash) in claimed
    n = spec.n_cases
    print(f"{n} cases ({spec.shape}; {n_invalid} invalid scenes), model {model}: {n_ok} stored ok, "
          f"{n_failed} stored failed, {n - n_ok - (0 if args.retry_failed else n_failed)} to run"
          + (f" ({n_busy} of them now running in another sweep)" if n_busy else ""))
    return 0


def _export(args):
    try:
        cases = None
        if args.spec:
            spec = spec_mod.load_spec(args.spec, parse_overrides(args.overrides), args.max_cases)
            spec.check_size(args.max_cases)
            cases = spec.iter_cases()
        elif args.overrides:
            return _fail("--set needs --spec")
        store_mod.check_export_target(args.csv, args.store, args.force)
        with store_mod.Store(args.store, create=False) as st:
            n = store_mod.export_csv(st, args.csv, model=args.model, cases=cases, units=args.units,
                                     force=args.force)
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
