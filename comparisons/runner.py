"""Run a sweep: skip what the store has, execute the rest on local processes or a Dask cluster,
write every finished case to the store at once.

Interrupting (Ctrl-C, SIGTERM) stops the workers and leaves every finished case stored; running
the same sweep again resumes. Workers that die: see :mod:`comparisons.backends`.
"""
import collections
import os
import signal
import sys
import threading
import time
from dataclasses import dataclass, field

from tqdm import tqdm

from . import models
from .backends import SchedulerError, SweepAborted, connect, on_dask, on_processes  # noqa: F401


@dataclass
class SweepReport:
    n_cases: int
    stored_before: int = 0  # skipped: already stored (ok, or failed without --retry-failed)
    ran: int = 0  # executed now (including invalid scenes recorded now)
    failed: int = 0  # failed among those run now
    errors: collections.Counter = field(default_factory=collections.Counter)
    interrupted: bool = False
    wall_s: float = 0.0  # wall time of this run
    model_s: float = 0.0  # sum of the cases' run times in their workers

    def lines(self):
        out = [f"{self.n_cases} cases: {self.stored_before} already stored, {self.ran} run now"
               + (f", {self.failed} of them failed" if self.failed else "")
               + (f" ({_human_time(self.wall_s)} wall, {_human_time(self.model_s)} in the model)"
                  if self.ran else "")]
        for msg, n in self.errors.most_common(5):
            out.append(f"  failed x{n}: {msg}")
        if len(self.errors) > 5:
            out.append(f"  ... and {len(self.errors) - 5} other errors")
        return out


def _human_time(s):
    if s < 60:
        return f"{s:.1f} s"
    return f"{s / 60:.1f} min" if s < 3600 else f"{s / 3600:.2f} h"


def _on_sigterm(signum, frame):
    raise KeyboardInterrupt


def run_sweep(spec, store, model="lumped", *, workers=None, scheduler=None, client=None,
              retry_failed=False, progress=True, cases=None):
    """Run the cases of ``spec`` not yet in ``store``; returns a :class:`SweepReport`.

    ``model``: a registered name or ``module:function``. Local processes (``workers``, default the
    CPU count) unless ``scheduler`` (a Dask address or scheduler file) or ``client`` (a connected
    ``distributed.Client``) is given. KeyboardInterrupt propagates after the workers are stopped;
    the report up to then is attached to it as ``.report``.
    """
    target = models.check_available(model)
    cases = spec.cases() if cases is None else cases
    report = SweepReport(len(cases))
    stored = store.statuses(model)
    todo, seen = [], set()
    invalid = []
    for case in cases:
        ident = (case.key, case.scene_hash)
        if ident in seen:  # the same axis values twice in a list: one case
            report.n_cases -= 1
            continue
        seen.add(ident)
        status = stored.get(ident)
        if status == "ok" or (status == "failed" and not retry_failed):
            report.stored_before += 1
        elif case.error is not None:
            invalid.append(case)
        else:
            todo.append(case)
    own_client = False
    if todo and client is None and scheduler is not None:
        client, own_client = connect(scheduler), True
    backend = (f"dask:{scheduler or client.scheduler.address}" if client is not None or scheduler
               else f"processes:{workers or os.cpu_count()}")
    run_id = store.start_run(spec.path, model, backend, report.n_cases)
    bar = tqdm(total=report.n_cases, initial=report.stored_before, unit="case", desc=f"{model} sweep",
               disable=not progress, file=sys.stderr, dynamic_ncols=True)

    t_start = time.perf_counter()

    def done(case, outcome):
        store.record(model, case, outcome, run_id)
        report.ran += 1
        report.model_s += outcome["runtime_s"] or 0.0
        report.wall_s = time.perf_counter() - t_start
        if outcome["status"] != "ok":
            report.failed += 1
            report.errors[outcome["error"]] += 1
            bar.set_postfix(failed=report.failed, refresh=False)
        bar.update(1)

    old_term = signal.signal(signal.SIGTERM, _on_sigterm) if threading.current_thread() is threading.main_thread() else None
    try:
        for case in invalid:
            done(case, {"status": "failed", "results": None, "error": f"SceneError: {case.error}",
                        "traceback": None, "runtime_s": 0.0})
        if todo:
            gen = on_dask(todo, target, client) if client is not None else on_processes(todo, target, workers)
            try:
                for case, outcome in gen:
                    done(case, outcome)
            finally:
                gen.close()
    except KeyboardInterrupt as err:
        report.interrupted = True
        store.finish_run(run_id, "interrupted")
        err.report = report
        raise
    except SweepAborted as err:
        store.finish_run(run_id, f"error: {err}")
        err.report = report
        raise
    else:
        store.finish_run(run_id, "complete")
    finally:
        bar.close()
        if old_term is not None:
            signal.signal(signal.SIGTERM, old_term)
        if own_client:
            client.close()
    return report

