"""Run a sweep: skip what the store has, execute the rest on local processes or a Dask cluster,
write every finished case to the store at once.

Interrupting (Ctrl-C, SIGTERM) stops the workers and leaves every finished case stored; running
the same sweep again resumes. A local worker process that dies (killed, out of memory, a crash in
compiled code) breaks the process pool: the unfinished cases are resubmitted to a fresh pool; the
case the dead process was running is recorded as failed if its worker dies a second time. On Dask, the scheduler reschedules the tasks of a lost worker itself; a task that keeps
killing workers ends as failed (``KilledWorker``).
"""
import collections
import concurrent.futures as cf
import multiprocessing
import os
import signal
import sys
import time
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field

from tqdm import tqdm

from . import models

MAX_POOL_RESTARTS = 3
CONNECT_TIMEOUT = "10s"


class SweepAborted(RuntimeError):
    """The sweep could not go on (workers keep dying); what finished is stored."""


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


_STARTED = None  # in a worker: queue on which it notes (pid, case index) when it starts a case


def _init_worker(started):
    global _STARTED
    _STARTED = started
    # workers leave Ctrl-C to the driver, which stops them and keeps the store consistent
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _run_tracked(index, target, raw):
    """Worker: note which case this process runs (so a process that dies can be blamed), run it."""
    _STARTED.put((os.getpid(), index))  # a SimpleQueue writes at once: nothing lost if we die next
    return models.run_case(target, raw)


class _StartLog:
    """The driver's side of the queue: the last case each worker process started."""

    def __init__(self, ctx):
        self.queue = ctx.SimpleQueue()
        self.last = {}

    def drain(self):
        while not self.queue.empty():
            pid, index = self.queue.get()
            self.last[pid] = index

    def culprits(self, processes):
        """Case indices that were running in processes that died on their own (not terminated
        by the pool after the first death), with the exit code."""
        self.drain()
        out = {}
        for p in processes:
            p.join(timeout=5)
            if p.exitcode not in (None, 0, -signal.SIGTERM) and p.pid in self.last:
                out[self.last[p.pid]] = p.exitcode
        return out


def _kill_pool(pool):
    processes = list(getattr(pool, "_processes", {}).values())  # no public API before Python 3.14
    for p in processes:
        try:
            p.terminate()
        except Exception:
            pass
    for p in processes:
        p.join(timeout=5)
    pool.shutdown(wait=False, cancel_futures=True)


def _exit_text(code):
    if code < 0:
        try:
            return f"killed by signal {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit code {code}"


def _on_processes(todo, target, workers):
    """Yield (case, outcome) as local worker processes finish them.

    A worker that dies breaks the pool: the case it was running is tried once more, the other
    unfinished cases are resubmitted to a fresh pool; a case whose worker dies twice is recorded as
    failed. Pools that break without a case to blame count towards ``MAX_POOL_RESTARTS``.
    """
    pending = {c.index: c for c in todo}
    deaths = collections.Counter()
    restarts = 0
    ctx = multiprocessing.get_context()
    while pending:
        log = _StartLog(ctx)
        pool = cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_init_worker,
                                      initargs=(log.queue,))
        clean = False
        try:
            futures = {pool.submit(_run_tracked, c.index, target, c.raw): c for c in pending.values()}
            processes = list(getattr(pool, "_processes", {}).values())
            try:
                for fut in cf.as_completed(futures):
                    case = futures[fut]
                    try:
                        outcome = fut.result()
                    except (BrokenProcessPool, KeyboardInterrupt):
                        raise
                    except Exception as err:  # e.g. an outcome that cannot be sent back
                        outcome = {"status": "failed", "results": None, "runtime_s": None,
                                   "error": f"{type(err).__name__}: {err}", "traceback": None}
                    del pending[case.index]
                    log.drain()
                    yield case, outcome
                clean = True
            except BrokenProcessPool:
                processes += [p for p in getattr(pool, "_processes", {}).values() if p not in processes]
                blamed = {i: code for i, code in log.culprits(processes).items() if i in pending}
                for index, code in blamed.items():
                    deaths[index] += 1
                    if deaths[index] >= 2:
                        case = pending.pop(index)
                        yield case, {"status": "failed", "results": None, "runtime_s": None,
                                     "traceback": None,
                                     "error": f"WorkerDied: the worker process running this case died "
                                              f"twice ({_exit_text(code)})"}
                if not blamed:
                    restarts += 1
                    if restarts > MAX_POOL_RESTARTS:
                        raise SweepAborted(
                            f"worker processes died {restarts} times ({len(pending)} cases not run); "
                            f"re-run the same command to resume") from None
                cause = ", ".join(_exit_text(c) for c in blamed.values()) or "cause unknown"
                print(f"a worker process died ({cause}); restarting the pool for {len(pending)} unfinished cases",
                      file=sys.stderr)
        finally:
            if clean:
                pool.shutdown(wait=True)
            else:
                _kill_pool(pool)


def _connect(scheduler):
    from distributed import Client

    kw = {"scheduler_file": scheduler} if os.path.isfile(scheduler) else {"address": scheduler}
    try:
        return Client(timeout=CONNECT_TIMEOUT, **kw)
    except (OSError, TimeoutError, ValueError) as err:
        raise models.ModelError(f"cannot connect to the Dask scheduler '{scheduler}': {err}") from None


def _on_dask(todo, target, client):
    """Yield (case, outcome) as the Dask cluster behind ``client`` finishes them."""
    from distributed import as_completed

    futures, cancelled = {}, 0
    for c in todo:
        fut = client.submit(models.run_case, target, c.raw, pure=False,
                            key=f"sweep-case-{c.index}-{c.scene_hash[:16]}-{os.urandom(4).hex()}")
        futures[fut] = c
    try:
        for fut in as_completed(futures):
            case = futures.pop(fut)
            if fut.status == "cancelled":  # by someone else (the scheduler or another client): not run
                cancelled += 1
                continue
            if fut.status == "error":
                err = fut.exception()
                outcome = {"status": "failed", "results": None, "error": f"{type(err).__name__}: {err}",
                           "traceback": None, "runtime_s": None}
            else:
                outcome = fut.result()
            fut.release()
            yield case, outcome
        if cancelled:
            raise SweepAborted(f"{cancelled} cases were cancelled on the cluster and not run; "
                               f"re-run the same command to resume")
    finally:
        if futures:
            client.cancel(list(futures))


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
        client, own_client = _connect(scheduler), True
    backend = (f"dask:{scheduler or client.scheduler.address}" if client is not None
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

    old_term = signal.signal(signal.SIGTERM, _on_sigterm) if _main_thread() else None
    try:
        for case in invalid:
            done(case, {"status": "failed", "results": None, "error": f"SceneError: {case.error}",
                        "traceback": None, "runtime_s": 0.0})
        if todo:
            gen = _on_dask(todo, target, client) if client is not None else _on_processes(todo, target, workers)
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


def _main_thread():
    import threading

    return threading.current_thread() is threading.main_thread()
