"""Run a sweep: skip what the store has, execute the rest on local processes or a Dask cluster,
commit finished cases to the store in batches.

Cases stream from the spec (constant memory). For a model that runs cases faster together (the
lumped model shares one :class:`lumped.solver.Prepared` among cases that differ only in the pulse),
the cases come with the pulse axes varying fastest and go to the workers in chunks of such cases;
other models get one case per task. Before a chunk is sent its cases are claimed in the store, so
two sweeps on one store share the work instead of both doing it. Finished cases are committed a
transaction at a time, at least every :data:`FLUSH_S`.

Interrupting (Ctrl-C, SIGTERM) stops the workers, commits every finished case and frees the
claims; running the same sweep again resumes. A SIGKILL of the driver loses at most the cases in
flight and those finished in the last :data:`FLUSH_S`; its workers exit by themselves. Workers
that die: see :mod:`comparisons.sweeps.backends`.
"""
import collections
import json
import math
import os
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from base.checks import Number
from base.interrupt import sigterm_as_interrupt
from base.progress import progress_bar

from . import registry
from .backends import SchedulerError, SweepAborted, connect, on_dask, on_processes  # noqa: F401
from .spec import MAX_CASES

if TYPE_CHECKING:
    from .caselist import CaseList
    from .spec import SweepSpec
    from .store import Store

#: The runner's options (``--workers``, ``--max-cases`` of every command that sweeps, and
#: :func:`run_sweep`), each read by the one number reader wherever it is given.
WORKERS = Number("workers", 1, integer=True)
MAX_CASES_OPTION = Number("max_cases", 1, 2.0 ** 53, integer=True)

FLUSH_S = 0.1  # longest time a finished case waits for its commit
HEARTBEAT_S = 5.0  # the run's sign of life in the store (its claims are free after store.STALE_S without)
MAX_CHUNK = 128  # most cases of a batching model in one task
PULSE_AXES = ("pulse.amplitude", "pulse.period")  # what a batching model's chunk may vary


@dataclass
class SweepReport:
    n_cases: int
    stored_before: int = 0  # skipped: already stored (ok, or failed without --retry-failed)
    ran: int = 0  # executed now (including invalid scenes recorded now)
    failed: int = 0  # failed among those run now
    busy: int = 0  # skipped: claimed by another sweep running on the same store
    errors: collections.Counter = field(default_factory=collections.Counter)
    interrupted: bool = False
    wall_s: float = 0.0  # wall time of this run
    model_s: float = 0.0  # sum of the cases' run times in their workers

    def lines(self):
        out = [f"{self.n_cases} cases: {self.stored_before} already stored, {self.ran} run now"
               + (f", {self.failed} of them failed" if self.failed else "")
               + (f" ({_human_time(self.wall_s)} wall, {_human_time(self.model_s)} in the model)"
                  if self.ran else "")]
        if self.busy:
            out.append(f"  {self.busy} cases left to another sweep running on this store; "
                       f"run the same command again once it has ended to check that all are stored")
        for msg, n in self.errors.most_common(5):
            out.append(f"  failed x{n}: {msg}")
        if len(self.errors) > 5:
            out.append(f"  ... and {len(self.errors) - 5} other errors")
        return out


def _human_time(s):
    if s < 60:
        return f"{s:.1f} s"
    return f"{s / 60:.1f} min" if s < 3600 else f"{s / 3600:.2f} h"


def chunk_size(n_cases, workers, batching):
    """Cases per task: one for a model that gains nothing from company; for a batching one, enough
    to share its preparation but at least ~2 tasks per worker, at most :data:`MAX_CHUNK`."""
    if not batching:
        return 1
    return max(1, min(MAX_CHUNK, math.ceil(n_cases / (2 * max(1, workers)))))


def run_sweep(spec: "SweepSpec | CaseList", store: "Store", model: str = "lumped", *,
              workers: int | None = None, scheduler: str | None = None, client: Any = None,
              retry_failed: bool = False, progress: bool = True, allow_mixed_versions: bool = False,
              max_cases: float = MAX_CASES) -> "SweepReport":
    r"""Run the cases of ``spec`` not yet in ``store`` (docs/sweeps.md, "Execution").

    KeyboardInterrupt propagates after the workers are stopped and the finished cases committed;
    the report up to then is attached to it as ``.report``.

    Parameters
    ----------
    spec : SweepSpec or CaseList
        The cases (:func:`comparisons.sweeps.load_spec`, or a study's case list).
    store : Store
        The resumable SQLite store (:class:`comparisons.sweeps.store.Store`): a case stored there is
        not run again.
    model : str
        A registered model (``"lumped"``, ``"fem"``, ...) or ``module:function``.
    workers : int, optional
        Local processes (default the CPU count), unless ``scheduler`` or ``client`` is given.
    scheduler : str, optional
        A Dask scheduler's address or scheduler file.
    client : distributed.Client, optional
        A connected Dask client.
    retry_failed : bool
        Run again the cases stored as failed.
    progress : bool
        A progress bar on stderr.
    allow_mixed_versions : bool
        Accept a store holding another version of the model (else ``StoreError``).
    max_cases : float
        A spec of more cases is refused (``SpecError``).

    Returns
    -------
    SweepReport
        ``n_cases``, ``stored_before``, ``ran``, ``failed``, ``busy``, ``errors``, ``wall_s``, ...;
        ``lines()`` in words.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from comparisons.sweeps import load_spec, run_sweep
    >>> from comparisons.sweeps.store import Store
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     d = pathlib.Path(tmp)
    ...     _ = (d / "sweep.toml").write_text("\n".join([
    ...         f'base = "{pathlib.Path("scenes/default.toml").resolve()}"', 'model = "lumped"', "[axes]",
    ...         '"pulse.amplitude" = {linspace = [0.2, 1.0, 3], unit = "GPa"}']))
    ...     spec = load_spec(d / "sweep.toml")
    ...     with Store(d / "sweep.sqlite") as store:
    ...         first = run_sweep(spec, store, "lumped", workers=1, progress=False)
    ...         again = run_sweep(spec, store, "lumped", workers=1, progress=False)
    ...         rows = store.rows("lumped")
    >>> (first.ran, again.stored_before, again.ran)
    (3, 3, 0)
    >>> sorted(round(r["results"]["rho_end"], 1) for r in rows)   # kg/m^3 at 0.2, 0.6, 1.0 GPa
    [2103.7, 3144.5, 3641.7]
    """
    workers, max_cases = WORKERS.optional(workers), MAX_CASES_OPTION(max_cases)
    spec.check_size(max_cases)
    target = registry.check_available(model)
    version = registry.model_version(model)
    store.check_version(model, version, allow_mixed_versions)
    report = SweepReport(spec.n_cases)
    batching = registry.batches(target)
    own_client = False
    if client is None and scheduler is not None:
        client, own_client = connect(scheduler), True
    if client is not None:
        n_workers = max(1, sum(client.nthreads().values()))
        backend = f"dask:{scheduler or client.scheduler.address}"
    else:
        n_workers = workers or os.cpu_count()
        backend = f"processes:{n_workers}"
    size = chunk_size(spec.n_cases, n_workers, batching)
    run_id = store.start_run(spec.path, model, backend, report.n_cases, version)
    bar = progress_bar(total=report.n_cases, unit="case", desc=f"{model} sweep", enabled=progress)
    t_start = time.perf_counter()
    buffer = []  # finished, not yet committed
    clock = {"flush": time.monotonic(), "beat": time.monotonic()}

    def finish(case, outcome):
        buffer.append((case, outcome))
        report.ran += 1
        report.model_s += outcome["runtime_s"] or 0.0
        if outcome["status"] != "ok":
            report.failed += 1
            report.errors[outcome["error"]] += 1
            bar.set_postfix(failed=report.failed, refresh=False)
        bar.update(1)

    def flush():
        store.record_many(model, buffer, run_id, version)
        buffer.clear()
        clock["flush"] = clock["beat"] = time.monotonic()

    warmed: list[Any] = []

    def chunks():
        """Claimed chunks of runnable cases, from the spec's stream; invalid scenes are finished here."""
        group: Any = None
        block: list[Any] = []
        inner = PULSE_AXES if batching else ()
        for case in spec.iter_cases(inner=inner):
            key = json.dumps({k: v for k, v in case.axes.items() if k not in inner}, sort_keys=True)
            if block and (key != group or len(block) >= size):
                yield from claim(block)
                block = []
            group = key
            block.append(case)
        if block:
            yield from claim(block)

    def claim(block):
        todo, stored, busy = store.claim(model, block, run_id, retry_failed)
        report.stored_before += len(stored)
        report.busy += len(busy)
        bar.update(len(stored) + len(busy))
        runnable = []
        for case in todo:
            if case.error is not None:
                finish(case, {"status": "failed", "results": None, "error": f"SceneError: {case.error}",
                              "traceback": None, "runtime_s": 0.0})
            else:
                runnable.append(case)
        if runnable and not warmed and client is None:  # before the pool forks: workers inherit it
            registry.warmup(target, runnable[0].scene)
            warmed.append(True)
        if runnable:
            yield runnable

    sigterm = sigterm_as_interrupt()  # SIGTERM stops the sweep as Ctrl-C does
    sigterm.__enter__()
    try:
        gen = (on_dask(chunks(), target, client) if client is not None
               else on_processes(chunks(), target, workers))
        try:
            for finished in gen:
                for case, outcome in finished:
                    finish(case, outcome)
                now = time.monotonic()
                if buffer and (not finished or now - clock["flush"] >= FLUSH_S):
                    flush()
                elif now - clock["beat"] >= HEARTBEAT_S:
                    store.heartbeat(run_id)
                    clock["beat"] = now
                report.wall_s = time.perf_counter() - t_start
        finally:
            gen.close()
        flush()
    except KeyboardInterrupt as err:
        flush()
        report.interrupted = True
        store.finish_run(run_id, "interrupted")
        err.report = report  # type: ignore[attr-defined]  # the report rides on the exception
        raise
    except SweepAborted as err:
        flush()
        store.finish_run(run_id, f"error: {err}")
        err.report = report  # type: ignore[attr-defined]
        raise
    except BaseException:
        flush()
        store.finish_run(run_id, "error")
        raise
    else:
        store.finish_run(run_id, "complete")
    finally:
        bar.close()
        sigterm.__exit__(None, None, None)
        if own_client:
            client.close()
    report.wall_s = time.perf_counter() - t_start
    return report
