"""The sweep engine's subcommands of ``python -m comparisons``: ``sweep SPEC --store FILE.sqlite``,
``sweep-export FILE.sqlite --csv OUT.csv`` and ``sweep-plot STORE --x KEY --z RESULT --out FILE``
(:mod:`comparisons.sweeps.plot`), and the runner's options that the studies share
(:func:`add_runner_options`).

Exit codes: 0 done (failed cases are recorded, not fatal), 1 aborted (workers kept dying),
2 bad input (spec, model, store, scheduler; a spec above --max-cases; a store of another model
version without --allow-mixed-versions; an export over a store), 130 interrupted (finished cases
are stored).
"""
import json
import os
import sqlite3
import sys
from pathlib import Path

from base import outputs
from base.cli import add_common, error, run_command
from base.errors import InputError
from base.progress import progress_bar, show_progress
from lumped.scene import SceneError, parse_overrides

from ..errors import BadInput
from . import backends, export, plot, registry, runner
from . import spec as spec_mod
from . import store as store_mod

MAX_WORKERS_PER_CPU = 8  # more local workers than this per CPU only thrash
INTERRUPTED = "interrupted; run the same command again to resume"
#: The sweep engine's bad-input and failed-run errors (the studies that run on it add their own).
INPUT_ERRORS = (BadInput, SceneError, spec_mod.SpecError, registry.ModelError, store_mod.StoreError,
                runner.SchedulerError)
RUN_ERRORS = (runner.SweepAborted, sqlite3.DatabaseError)  # a store damaged while in use
COMMANDS = ("sweep", "sweep-export", "sweep-plot")


def add_runner_options(p, what="results"):
    """The sweep runner's options, the same in ``sweep``, ``uniformity`` and ``stability``:
    ``--workers``, ``--scheduler``, ``--allow-mixed-versions``, and ``--quiet``
    (:func:`base.cli.add_common`)."""
    p.add_argument("--workers", type=runner.WORKERS.arg, default=None,
                   help="local worker processes (default: CPU count)")
    p.add_argument("--scheduler", default=None, type=backends.scheduler_arg,
                   help="run on a dask.distributed cluster: scheduler address (tcp://host:8786) or "
                        "scheduler file")
    p.add_argument("--allow-mixed-versions", action="store_true",
                   help=f"add to a store that holds {what} of another version of the model")
    add_common(p, set_=False, json=False, quiet=True)


def add_parsers(sub):
    """Add ``sweep``, ``sweep-export`` and ``sweep-plot`` to the subparsers ``sub``."""
    s = sub.add_parser("sweep", help="run a sweep spec, storing every finished case (resumable)")
    s.add_argument("spec", help="sweep spec (TOML): base scene and axes")
    s.add_argument("--store", required=True, type=store_mod.store_arg,
                    help="SQLite file of results (created if missing)")
    s.add_argument("--model", default=None,
                   help="lumped (default, or the spec's 'model'), fem, or an importable module:function")
    s.add_argument("--retry-failed", action="store_true", help="run again the cases stored as failed")
    s.add_argument("--set", dest="overrides", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="override a key of the base scene (repeatable)")
    s.add_argument("--dry-run", action="store_true", help="only count the cases and what is stored")
    s.add_argument("--max-cases", type=runner.MAX_CASES_OPTION.arg, default=spec_mod.MAX_CASES,
                   help=f"refuse a spec of more cases than this (default {spec_mod.MAX_CASES:,})")
    add_runner_options(s)
    s.set_defaults(func=_sweep)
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
    e.add_argument("--max-cases", type=runner.MAX_CASES_OPTION.arg, default=spec_mod.MAX_CASES,
                   help=f"with --spec: refuse a spec of more cases (default {spec_mod.MAX_CASES:,})")
    add_common(e, set_=False, json=False)  # --quiet, as every subcommand (nothing here draws a bar)
    e.set_defaults(func=_export)
    p = sub.add_parser("sweep-plot", help="line plot or filled map of a stored result over axis keys")
    p.add_argument("store", help="SQLite store written by 'sweep' (or by the comparison scripts)")
    p.add_argument("--x", required=True, help="axis key of the horizontal axis (e.g. pulse.period)")
    p.add_argument("--y", default=None, help="axis key of the vertical axis: a filled map with contours")
    p.add_argument("--color", default=None, help="line plot: one line per value of this key")
    p.add_argument("--z", required=True, help="stored result to plot (e.g. rho_end)")
    p.add_argument("--out", required=True, help="image file (.png, .pdf, .svg)")
    p.add_argument("--model", default=None, help="only the cases of this model")
    p.add_argument("--where", action="append", default=[], metavar="KEY=VALUE",
                   help="only cases with this value of a key (SI, or a name; repeatable)")
    p.add_argument("--contours", type=plot.parse_contours, default=None, metavar="V1,V2,...",
                   help="map: contour lines at these values of --z (SI)")
    add_common(p, set_=False, json=False)  # --quiet
    p.set_defaults(func=_plot)


def _warn(line):
    print(f"warning: {line}", file=sys.stderr)


def _fail(msg, code=2):
    return error(msg, code)


def _sweep(args):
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
        model = next(m for m in (args.model, spec.model, "lumped") if m is not None)  # '': refused
        registry.check_available(model)
    except (spec_mod.SpecError, SceneError, registry.ModelError) as err:
        return _fail(err)
    try:  # a store that keeps nothing, or that is the spec or its scene, is refused before it is made
        store_mod.check_store_path(args.store, "--store")
        outputs.check_not_input(Path(args.store), export.spec_inputs(args.spec), "--store")
    except InputError as err:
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
                                          retry_failed=args.retry_failed,
                                          progress=show_progress(args),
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
                st.check_version(model, registry.model_version(model), args.allow_mixed_versions)
                stored, claimed = st.statuses(model), st.claimed(model)
        except store_mod.StoreError as err:
            return _fail(err)
    n_ok = n_failed = n_invalid = n_busy = 0
    for c in progress_bar(spec.iter_cases(), total=spec.n_cases, unit="case", desc="counting",
                          enabled=show_progress(args) and spec.n_cases >= 10_000):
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
        export.check_export_target(args.csv, args.store, args.force, args.spec)
        with store_mod.Store(args.store, create=False) as st:
            n = export.export_csv(st, args.csv, model=args.model, cases=cases, units=args.units,
                                  force=args.force, warn=_warn)
    except (spec_mod.SpecError, SceneError, store_mod.StoreError) as err:
        return _fail(err)
    except OSError as err:
        return _fail(f"cannot write '{args.csv}': {err}")
    print(f"{n} cases written to {args.csv}")
    return 0


def _plot(args):
    n = plot.sweep_plot(args.store, args.x, args.z, args.out, y=args.y, color=args.color, model=args.model,
                        where=plot.parse_where(args.where), contours=args.contours, warn=_warn)
    print(f"{n} cases plotted to {args.out}")
    return 0


def run(args):
    """Run the sweep command of ``args`` under the CLIs' convention (without loading the FE)."""
    return run_command(args.func, args, input_errors=INPUT_ERRORS, run_errors=RUN_ERRORS,
                       interrupted=INTERRUPTED)
