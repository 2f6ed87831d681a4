"""A function run under a wall-clock limit, in a forked child process killed at the limit (so that
nothing hangs): :func:`call_limited`."""
import multiprocessing
import time


def _child(conn, fn, arg):
    try:
        conn.send(("ok", fn(arg)))
    except BaseException as err:  # noqa: BLE001 - everything goes back to the parent as a failure
        conn.send(("failed", f"{type(err).__name__}: {err}".splitlines()[0][:300]))
    finally:
        conn.close()


def call_limited(fn, arg, limit):
    """``(status, value, wall_s)``: ``fn(arg)`` in a forked child killed after ``limit`` s;
    status ``"ok"``, ``"failed"`` (value: the message), ``"time_limit"`` or ``"died"``. Where a
    child cannot be forked (a daemonic Dask worker) the call runs here, unlimited, as status says."""
    t0 = time.perf_counter()
    try:
        ctx = multiprocessing.get_context("fork")
        recv, send = ctx.Pipe(duplex=False)
        proc = ctx.Process(target=_child, args=(send, fn, arg))
        proc.start()
    except (AssertionError, OSError, ValueError):
        # e.g. "daemonic processes are not allowed to have children"
        try:
            return "ok (no limit)", fn(arg), time.perf_counter() - t0
        except Exception as err:  # noqa: BLE001
            return "failed", f"{type(err).__name__}: {err}", time.perf_counter() - t0
    send.close()
    try:
        if recv.poll(limit):
            try:
                status, value = recv.recv()
            except EOFError:
                status, value = "died", None
        else:
            status, value = "time_limit", None
    finally:
        if proc.is_alive():
            proc.kill()
        proc.join()
        recv.close()
    if status == "died" or (status != "time_limit" and proc.exitcode not in (0, None) and status != "ok"):
        value = value or f"the process running it died (exit code {proc.exitcode})"
    return status, value, time.perf_counter() - t0
