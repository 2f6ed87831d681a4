"""Where the cases run: local worker processes (concurrent.futures) or a dask.distributed cluster.

Both take an iterator of chunks (lists of cases, run together in one task), keep only a few chunks
in flight (the iterator is read as they finish: a sweep of any size runs in constant memory), and
yield lists of ``(case, outcome)`` as chunks finish; an empty list every :data:`TICK_S` without a
finished chunk, so the driver (:mod:`comparisons.sweeps.runner`) can commit and show its heartbeat.

A local worker process that dies (killed, out of memory, a crash in compiled code) breaks the
process pool: the unfinished chunks are resubmitted to a fresh pool, and the case the dead process
was running is recorded as failed if its worker dies a second time. A worker whose driver dies
(even by SIGKILL) notices within :data:`PARENT_POLL_S` and exits. On Dask, the scheduler
reschedules the tasks of a lost worker itself; a task that keeps killing workers ends as failed
(``KilledWorker``).
"""
import asyncio
import collections
import concurrent.futures as cf
import contextlib
import json
import multiprocessing
import os
import signal
import sys
import threading
import time
from concurrent.futures.process import BrokenProcessPool

from base.errors import InputError, RunFailed

from . import registry

MAX_POOL_RESTARTS = 3  # pool breakages with no case to blame before giving up
CONNECT_TIMEOUT = "10s"
TICK_S = 0.05  # longest wait for a finished chunk before yielding an empty list
PARENT_POLL_S = 0.2  # how often a worker checks that its driver is alive
IN_FLIGHT = 2  # chunks in flight per worker


class SchedulerError(InputError):
    """The Dask scheduler cannot be reached."""


class SweepAborted(RunFailed):
    """The sweep could not go on (workers keep dying); what finished is stored."""


_STARTED = None  # in a worker: queue on which it notes (pid, case index) when it starts a case


def _watch_parent(parent):
    """Exit this worker as soon as the process that started it is gone (reparented)."""
    while os.getppid() == parent:
        time.sleep(PARENT_POLL_S)
    os._exit(1)


def _init_worker(started):
    global _STARTED
    _STARTED = started
    # workers leave Ctrl-C to the driver, which stops them and keeps the store consistent; SIGTERM
    # (the pool's way to stop them) must kill at once, not run the driver's handler forked with us
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    threading.Thread(target=_watch_parent, args=(os.getppid(),), daemon=True, name="watch-driver").start()


def _run_tracked(target, items):
    """Worker: run a chunk of ``(case index, raw scene)``, noting each case as it starts (so that a
    process that dies can be blamed)."""
    pid = os.getpid()
    # a SimpleQueue writes at once: nothing lost if we die next
    return registry.run_chunk(target, [raw for _, raw in items], lambda i: _STARTED.put((pid, items[i][0])))


class StartLog:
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
    processes = list((getattr(pool, "_processes", None) or {}).values())  # no public API before 3.14
    # the pool's manager thread, taken before shutdown() forgets it (no public API either)
    manager = getattr(pool, "_executor_manager_thread", None)
    for p in processes:
        try:
            p.terminate()
        except Exception:
            pass
    for p in processes:
        p.join(timeout=5)
    pool.shutdown(wait=False, cancel_futures=True)
    # let the manager thread see its workers gone and end before the interpreter exits: at exit
    # Python wakes a live one through its pipe, racing the thread's own closing of that pipe
    # ("Exception ignored in: <module 'threading'>", OSError Bad file descriptor, after
    # "interrupted": 1 in some 20-30 interrupted sweeps under load, while this join ran after
    # shutdown() had dropped the thread and so never ran)
    if manager is not None:
        manager.join(timeout=5)


def _exit_text(code):
    if code < 0:
        try:
            return f"killed by signal {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit code {code}"


def _failed(error):
    return {"status": "failed", "results": None, "runtime_s": None, "error": error, "traceback": None}


def on_processes(chunks, target, workers):
    """Yield lists of (case, outcome) as local worker processes finish the ``chunks``.

    A worker that dies breaks the pool: the case it was running is tried once more, the other
    unfinished cases are resubmitted to a fresh pool; a case whose worker dies twice is recorded as
    failed. Pools that break without a case to blame count towards ``MAX_POOL_RESTARTS``.
    """
    workers = workers or os.cpu_count()
    source = iter(chunks)
    pending = {}  # chunk id -> cases not finished (submitted, or to resubmit after a breakage)
    ids = iter(range(1 << 62))
    exhausted = False
    deaths = collections.Counter()
    restarts = 0
    ctx = multiprocessing.get_context()
    while True:
        log = StartLog(ctx)
        pool = cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_init_worker,
                                      initargs=(log.queue,))
        futures, processes, clean = {}, [], False

        def submit(cid):  # called only within this pass of the loop (its pool, futures, processes)
            futures[pool.submit(_run_tracked, target, [(c.index, c.raw) for c in pending[cid]])] = cid  # noqa: B023
            processes.extend(p for p in getattr(pool, "_processes", {}).values() if p not in processes)  # noqa: B023

        try:
            try:
                for cid in list(pending):
                    submit(cid)
                while True:
                    while not exhausted and len(futures) < IN_FLIGHT * workers:
                        chunk = next(source, None)
                        if chunk is None:
                            exhausted = True
                        elif chunk:
                            cid = next(ids)
                            pending[cid] = list(chunk)
                            submit(cid)
                    if not futures:
                        break
                    done, _ = cf.wait(futures, timeout=TICK_S, return_when=cf.FIRST_COMPLETED)
                    finished, broken = [], None
                    for fut in done:
                        err = fut.exception()
                        if isinstance(err, (BrokenProcessPool, KeyboardInterrupt)):
                            broken = err  # after the chunks that did finish are handed on
                            continue
                        cid = futures.pop(fut)
                        cases = pending.pop(cid)
                        if err is not None:  # e.g. an outcome that cannot be sent back
                            outcomes = [_failed(f"{type(err).__name__}: {err}")] * len(cases)
                        else:
                            outcomes = fut.result()
                        finished += zip(cases, outcomes, strict=True)
                    log.drain()
                    if finished or broken is None:
                        yield finished
                    if broken is not None:
                        raise broken
                clean = True
                return
            except BrokenProcessPool:
                processes += [p for p in getattr(pool, "_processes", {}).values() if p not in processes]
                running = {c.index for cases in pending.values() for c in cases}
                blamed = {i: code for i, code in log.culprits(processes).items() if i in running}
                dead = []
                for index, code in blamed.items():
                    deaths[index] += 1
                    if deaths[index] >= 2:
                        for cid, cases in list(pending.items()):
                            for c in cases:
                                if c.index == index:
                                    cases.remove(c)
                                    dead.append((c, _failed(f"WorkerDied: the worker process running "
                                                            f"this case died twice ({_exit_text(code)})")))
                            if not cases:
                                del pending[cid]
                if dead:
                    yield dead
                if not blamed:
                    restarts += 1
                    if restarts > MAX_POOL_RESTARTS:
                        n = sum(map(len, pending.values()))
                        raise SweepAborted(
                            f"worker processes died {restarts} times ({n} cases in flight not run); "
                            f"re-run the same command to resume") from None
                cause = ", ".join(_exit_text(c) for c in blamed.values()) or "cause unknown"
                print(f"a worker process died ({cause}); restarting the pool for "
                      f"{sum(map(len, pending.values()))} unfinished cases", file=sys.stderr)
        finally:
            if clean:
                pool.shutdown(wait=True)
            else:
                _kill_pool(pool)


#: The largest scheduler file read (a Dask scheduler file is a few hundred bytes of JSON).
SCHEDULER_FILE_MAX = 1 << 20
#: The largest first message accepted from a Dask scheduler when checking it (its handshake is
#: some hundred bytes): a service that is not Dask announces some other length, or nothing.
HANDSHAKE_MAX = 1 << 20
PROBE_TIMEOUT_S = 10.0
DEFAULT_PORT = 8786


def _scheduler_file(path):
    """The address in the Dask scheduler file ``path`` (JSON with an ``"address"``), read bounded."""
    try:
        with open(path, "rb") as f:
            data = f.read(SCHEDULER_FILE_MAX + 1)
    except OSError as err:
        raise SchedulerError(f"cannot read the scheduler file '{path}': {err.strerror or err}") from None
    if len(data) > SCHEDULER_FILE_MAX:
        raise SchedulerError(f"'{path}' is not a Dask scheduler file (larger than {SCHEDULER_FILE_MAX} "
                             f"bytes)")
    try:
        info = json.loads(data.decode("utf-8"))
    except (UnicodeDecodeError, ValueError):
        raise SchedulerError(f"'{path}' is not a Dask scheduler file (not JSON)") from None
    address = info.get("address") if isinstance(info, dict) else None
    if not isinstance(address, str) or not address.strip():
        raise SchedulerError(f"'{path}' is not a Dask scheduler file (no \"address\")")
    return address


def _host_port(address, what):
    """(protocol, host, port) of a Dask address ``tcp://host:port`` (or ``host:port``, ``host``;
    ``[v6]:port``); the port defaults to Dask's."""
    proto, sep, rest = address.partition("://")
    proto, rest = (proto, rest) if sep else ("tcp", address)
    if rest.startswith("["):
        host, _, tail = rest[1:].partition("]")
        port = tail[1:] if tail.startswith(":") else str(DEFAULT_PORT)
    else:
        host, colon, port = rest.partition(":")
        port = port if colon else str(DEFAULT_PORT)
    if not host or "/" in host:
        raise SchedulerError(f"{what}: no host in the address '{address}' (tcp://HOST:PORT)")
    if not port.isdigit() or not 1 <= int(port) <= 65535:
        raise SchedulerError(f"{what}: the port of '{address}' must be a number in 1..65535")
    return proto, host, int(port)


def _probe(proto, host, port, what, timeout=None):
    """Connect to a TCP scheduler and check that it opens with a Dask handshake (the scheduler
    speaks first: a frame length, then that many bytes), reading a bounded amount within
    ``timeout`` seconds; :class:`SchedulerError` otherwise."""
    import socket
    import struct

    timeout = PROBE_TIMEOUT_S if timeout is None else timeout
    result = {}

    def resolve():
        try:
            result["addr"] = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)
        except OSError as err:
            result["err"] = err

    t = threading.Thread(target=resolve, daemon=True, name="resolve-scheduler")
    t.start()
    t.join(timeout)
    if "err" in result or "addr" not in result:
        why = result["err"].strerror if "err" in result and result["err"].strerror else (
            str(result["err"]) if "err" in result else f"no answer within {timeout:g} s")
        raise SchedulerError(f"{what}: cannot resolve host '{host}' ({why})")
    family, kind, pnum, _, sockaddr = result["addr"][0]
    deadline = time.monotonic() + timeout
    try:
        with socket.socket(family, kind, pnum) as sock:
            sock.settimeout(timeout)
            sock.connect(sockaddr)

            def read(n):
                buf = b""
                while len(buf) < n:
                    sock.settimeout(max(0.01, deadline - time.monotonic()))
                    chunk = sock.recv(n - len(buf))
                    if not chunk:
                        break
                    buf += chunk
                return buf

            head = read(8)
            if len(head) < 8:
                raise SchedulerError(f"{what}: {host}:{port} closed the connection without a Dask handshake: "
                                     f"not a Dask scheduler")
            (n,) = struct.unpack("<Q", head)
            if not 0 < n <= HANDSHAKE_MAX or len(read(n)) < n:
                raise SchedulerError(f"{what}: {host}:{port} does not answer as a Dask scheduler does "
                                     f"(another service on that port?)")
    except TimeoutError:
        raise SchedulerError(f"{what}: {host}:{port} sent no Dask handshake within {timeout:g} s (another "
                             f"service on that port, or a firewall?)") from None
    except OSError as err:
        raise SchedulerError(f"{what}: cannot connect to {host}:{port} ({err.strerror or err})") from None


def check_scheduler(scheduler, name="--scheduler"):
    """Check ``scheduler`` (a Dask address or scheduler file) before anything is created: not
    empty, a scheduler file that exists and holds JSON with an address (read bounded), an address
    with a host and a port in 1..65535, and, for TCP, a server there that opens with a Dask
    handshake. Returns the address; :class:`SchedulerError` (exit 2) naming what is wrong."""
    text = "" if scheduler is None else str(scheduler)
    if not text.strip():
        raise SchedulerError(f"{name or 'it'} is empty (an unset variable?): give tcp://HOST:PORT or a "
                             f"scheduler file")
    what = f"{name} '{text}'" if name else f"'{text}'"
    if "://" not in text and (os.path.exists(text) or "/" in text or text.endswith(".json")):
        if not os.path.isfile(text):
            raise SchedulerError(f"{what}: scheduler file not found")
        address = _scheduler_file(text)
        what = f"{what} (address {address})"
    else:
        address = text
    proto = address.partition("://")[0] if "://" in address else "tcp"
    if proto == "tcp":  # tls://, ucx://, inproc:// (an in-process LocalCluster): distributed's to check
        _, host, port = _host_port(address, what)
        _probe(proto, host, port, what)
    return address


def scheduler_arg(text):
    """argparse type of ``--scheduler``: :func:`check_scheduler` while the arguments are parsed, so
    that every command refuses a scheduler it cannot use before it creates anything."""
    import argparse

    try:
        check_scheduler(text, name="")
    except SchedulerError as err:
        raise argparse.ArgumentTypeError(str(err)) from None
    return text


def connect(scheduler):
    """A ``distributed.Client`` of the checked ``scheduler`` (:func:`check_scheduler`)."""
    import logging

    from distributed import Client

    address = check_scheduler(scheduler)
    # a lost scheduler is said in one line (lost_scheduler), not also by the client's log
    logging.getLogger("distributed.client").setLevel(logging.CRITICAL)
    try:
        return Client(address=address, timeout=CONNECT_TIMEOUT)
    except (OSError, TimeoutError, ValueError, AssertionError, MemoryError, RuntimeError) as err:
        raise SchedulerError(f"cannot connect to the Dask scheduler '{scheduler}': {type(err).__name__}: "
                             f"{err}") from None


#: What a lost scheduler looks like to the client (besides distributed's own classes, added below).
LOST = (OSError, TimeoutError, cf.CancelledError, asyncio.CancelledError)


def lost_scheduler(err, client):
    """:class:`SweepAborted` of a sweep whose cluster went away (``err``: what the client raised)."""
    address = getattr(getattr(client, "scheduler", None), "address", None) or "the scheduler"
    why = " ".join(str(err).split("\n")[0].split()).rstrip(":")
    what = f"{type(err).__name__}: {why}" if why else type(err).__name__
    return SweepAborted(f"the Dask cluster was lost ({address}: {what}); the finished cases are stored: run "
                        f"the same command again to resume, on the cluster once it is back, or without "
                        f"--scheduler on local processes")


def on_dask(chunks, target, client):
    """Yield lists of (case, outcome) as the Dask cluster behind ``client`` finishes the ``chunks``.
    A scheduler that goes away (killed, its host down) ends the sweep as :class:`SweepAborted`
    (exit 1; what finished is stored and the same command resumes)."""
    from distributed import wait
    from distributed.scheduler import KilledWorker

    lost = LOST  # FuturesCancelledError is an asyncio/concurrent CancelledError, CommClosedError an OSError
    try:
        limit = IN_FLIGHT * max(1, sum(client.nthreads().values()))
    except lost as err:
        raise lost_scheduler(err, client) from None
    source = iter(chunks)
    futures, cancelled, exhausted = {}, 0, False
    try:
        while True:
            while not exhausted and len(futures) < limit:
                chunk = next(source, None)
                if chunk is None:
                    exhausted = True
                elif chunk:
                    first = chunk[0]
                    key = f"sweep-chunk-{first.index}-{first.scene_hash[:16]}-{os.urandom(4).hex()}"
                    fut = client.submit(registry.run_chunk, target, [c.raw for c in chunk], pure=False,
                                        key=key)
                    futures[fut] = list(chunk)
            if not futures:
                break
            try:
                done = wait(list(futures), timeout=TICK_S, return_when="FIRST_COMPLETED").done
            except TimeoutError:
                done = ()
            finished = []
            for fut in done:
                cases = futures.pop(fut)
                if fut.status == "cancelled":  # by someone else (the scheduler or another client): not run
                    if client.status not in ("running", "connecting"):
                        raise lost_scheduler(RuntimeError(f"client {client.status}"), client)
                    cancelled += len(cases)
                    continue
                if fut.status == "error":
                    # run_case turns every error of a model into an outcome: an exception here is the
                    # cluster's. A task that kept killing its workers is its cases' failure; anything
                    # else (e.g. a worker that cannot import the model) stops the sweep unrecorded.
                    err = fut.exception()
                    if not isinstance(err, KilledWorker):
                        raise SweepAborted(
                            f"the cluster could not run case {cases[0].key}: {type(err).__name__}: {err}\n"
                            f"(do the scheduler and the workers have this environment, with the project on "
                            f"their PYTHONPATH?); nothing of it was stored, re-run to resume")
                    outcomes = [_failed(f"{type(err).__name__}: {err}")] * len(cases)
                else:
                    outcomes = fut.result()
                fut.release()
                finished += zip(cases, outcomes, strict=True)
            yield finished
        if cancelled:
            raise SweepAborted(f"{cancelled} cases were cancelled on the cluster and not run; "
                               f"re-run the same command to resume")
    except lost as err:
        raise lost_scheduler(err, client) from None
    finally:
        if futures:
            with contextlib.suppress(Exception):  # the cluster may be gone
                client.cancel(list(futures))
