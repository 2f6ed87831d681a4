"""Where the cases run: local worker processes (concurrent.futures) or a dask.distributed cluster.

Both yield ``(case, outcome)`` as cases finish; the driver (:mod:`comparisons.runner`) stores each.
A local worker process that dies (killed, out of memory, a crash in compiled code) breaks the
process pool: the unfinished cases are resubmitted to a fresh pool, and the case the dead process
was running is recorded as failed if its worker dies a second time. On Dask, the scheduler
reschedules the tasks of a lost worker itself; a task that keeps killing workers ends as failed
(``KilledWorker``).
"""
import collections
import concurrent.futures as cf
import multiprocessing
import os
import signal
import sys
import time
from concurrent.futures.process import BrokenProcessPool

from . import models

MAX_POOL_RESTARTS = 3  # pool breakages with no case to blame before giving up
CONNECT_TIMEOUT = "10s"


class SchedulerError(ValueError):
    """The Dask scheduler cannot be reached."""


class SweepAborted(RuntimeError):
    """The sweep could not go on (workers keep dying); what finished is stored."""


_STARTED = None  # in a worker: queue on which it notes (pid, case index) when it starts a case


def _init_worker(started):
    global _STARTED
    _STARTED = started
    # workers leave Ctrl-C to the driver, which stops them and keeps the store consistent; SIGTERM
    # (the pool's way to stop them) must kill at once, not run the driver's handler forked with us
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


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
            # the pool's own thread may be reaping this process right now: its waitpid wins and
            # ours sees no exit code until that thread has stored it, a moment later
            for _ in range(100):
                if p.exitcode is not None:
                    break
                time.sleep(0.02)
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


def on_processes(todo, target, workers):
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


def connect(scheduler):
    from distributed import Client

    kw = {"scheduler_file": scheduler} if os.path.isfile(scheduler) else {"address": scheduler}
    try:
        return Client(timeout=CONNECT_TIMEOUT, **kw)
    except (OSError, TimeoutError, ValueError) as err:
        raise SchedulerError(f"cannot connect to the Dask scheduler '{scheduler}': {err}") from None


def on_dask(todo, target, client):
    """Yield (case, outcome) as the Dask cluster behind ``client`` finishes them."""
    from distributed import as_completed
    from distributed.scheduler import KilledWorker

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
                # run_case turns every error of a model into an outcome: an exception here is the
                # cluster's. A task that kept killing its workers is the case's failure; anything
                # else (e.g. a worker that cannot import the model) stops the sweep unrecorded.
                err = fut.exception()
                if not isinstance(err, KilledWorker):
                    raise SweepAborted(
                        f"the cluster could not run case {case.key}: {type(err).__name__}: {err}\n"
                        f"(do the scheduler and the workers have this environment, with the project on "
                        f"their PYTHONPATH?); nothing of it was stored, re-run to resume")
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
