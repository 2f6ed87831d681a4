"""Ctrl-C (and SIGTERM, handled the same way: :func:`sigterm_as_interrupt`) around compiled code:
:class:`deferred_interrupt`.

A SIGINT that arrives while a numba-compiled function runs is raised by Python's default handler
at the next Python bytecode, which can be inside numba's own return path; the call then ends in a
``SystemError`` instead of a ``KeyboardInterrupt``. Within ``with deferred_interrupt() as di:`` a
SIGINT is only recorded; ``di.check()`` (between compiled calls) and the end of the block raise
``KeyboardInterrupt`` if one came; so is a SIGTERM where :func:`sigterm_as_interrupt` made it
Ctrl-C's twin. Outside the main thread, or where the signals do not raise (a worker process
ignoring SIGINT, SIGTERM left to its default), nothing changes.
"""
import contextlib
import os
import signal
import threading

#: Where a signal is not raised but delivered again :data:`REDELIVER_S` later: the Python code of
#: numba and llvmlite, which compile and load kernels partly through ctypes callbacks, where an
#: exception raised by a signal handler is printed ("Exception ignored on calling ctypes callback
#: function") and dropped: the Ctrl-C was lost and the run went on to its end (exit 0).
COMPILER_PATHS = (f"{os.sep}numba{os.sep}", f"{os.sep}llvmlite{os.sep}")
REDELIVER_S = 0.05
#: Frames looked through for the compiler's (a kernel's loading is a few dozen frames deep).
FRAMES = 200
#: The signals :func:`raise_interrupt` (and a :class:`deferred_interrupt` block) received in this
#: process, in order: signals are the process's, and so is their record. :func:`base.startup.main`
#: reads it (:func:`received`) so that a Ctrl-C or SIGTERM that something swallowed (a library's
#: ``except:`` around an import, a ctypes callback, a redelivery whose timer died with the main
#: thread) still ends the run as interrupted (exit 130), not as finished.
_RECEIVED: list = []


def received():
    """Whether a Ctrl-C or SIGTERM reached :func:`raise_interrupt` (or a deferring block) in this
    process."""
    return bool(_RECEIVED)


def in_compiler(frame):
    """Whether ``frame`` (a signal handler's) lies within numba's or llvmlite's Python code."""
    for _ in range(FRAMES):
        if frame is None:
            return False
        if any(p in frame.f_code.co_filename for p in COMPILER_PATHS):
            return True
        frame = frame.f_back
    return False


def raise_interrupt(signum, frame):
    """Ctrl-C's and SIGTERM's handler (:mod:`base.startup`, :func:`sigterm_as_interrupt`): raise
    ``KeyboardInterrupt``; within the compiler (:func:`in_compiler`) the same signal is sent again
    a moment later instead, until it lands where Python can raise it. Either way the signal is
    recorded (:func:`received`)."""
    _RECEIVED.append(signum)
    if in_compiler(frame):
        timer = threading.Timer(REDELIVER_S, os.kill, (os.getpid(), signum))
        timer.daemon = True
        timer.start()
        return
    raise KeyboardInterrupt


_terminate = raise_interrupt  # SIGTERM's handler under sigterm_as_interrupt: what Ctrl-C does
#: The handlers that raise ``KeyboardInterrupt`` (:class:`deferred_interrupt` records what they
#: would raise instead).
RAISING = (signal.default_int_handler, raise_interrupt)


class deferred_interrupt:
    def __init__(self):
        self.pending = False
        self._old = {}

    def _handler(self, signum, frame):
        self.pending = True
        _RECEIVED.append(signum)

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            # only where the signal would raise KeyboardInterrupt anyway
            for sig in (signal.SIGINT, signal.SIGTERM):
                old = signal.getsignal(sig)
                if old in RAISING:
                    self._old[sig] = old
                    signal.signal(sig, self._handler)
        return self

    def check(self):
        """Raise ``KeyboardInterrupt`` if a SIGINT (or SIGTERM) came since the block began."""
        if self.pending:
            self.pending = False
            raise KeyboardInterrupt

    def __exit__(self, exc_type, exc, tb):
        for sig, old in self._old.items():
            signal.signal(sig, old)
        self._old = {}
        if exc_type is None:
            self.check()
        return False


@contextlib.contextmanager
def sigterm_as_interrupt():
    """Within the block, SIGTERM (what ``timeout``, batch schedulers and systemd send) does what
    Ctrl-C does: it raises ``KeyboardInterrupt`` (recorded for the next check within a
    :class:`deferred_interrupt` block), so a run stops in the same orderly way and keeps what it
    finished; also in a process started with SIGINT ignored (a background job of a script). Outside
    the main thread nothing changes; the handler before the block is restored after it."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.signal(signal.SIGTERM, _terminate)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


class _PlainInterrupt:
    """:func:`plain_interrupt`'s block (a class, not a generator: entered once per compiled call,
    it costs 0.1 us instead of 1.3)."""

    __slots__ = ()

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        if exc_type is not None and issubclass(exc_type, SystemError) \
                and isinstance(exc.__cause__ or exc.__context__, KeyboardInterrupt):
            raise KeyboardInterrupt from None
        return False


_PLAIN = _PlainInterrupt()


def plain_interrupt():
    """Within the block, a Ctrl-C that Python raised inside numba's return path (it comes out as
    a ``SystemError`` caused by the ``KeyboardInterrupt``) is raised as the plain
    ``KeyboardInterrupt`` it is."""
    return _PLAIN
