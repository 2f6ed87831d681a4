"""Ctrl-C around compiled code: :class:`deferred_interrupt`.

A SIGINT that arrives while a numba-compiled function runs is raised by Python's default handler
at the next Python bytecode, which can be inside numba's own return path; the call then ends in a
``SystemError`` instead of a ``KeyboardInterrupt``. Within ``with deferred_interrupt() as di:`` a
SIGINT is only recorded; ``di.check()`` (between compiled calls) and the end of the block raise
``KeyboardInterrupt`` if one came. Outside the main thread, or where SIGINT is ignored (worker
processes), nothing changes.
"""
import contextlib
import signal
import threading


class deferred_interrupt:
    def __init__(self):
        self.pending = False
        self._old = None

    def _handler(self, signum, frame):
        self.pending = True

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            old = signal.getsignal(signal.SIGINT)
            if old is signal.default_int_handler:  # only where Ctrl-C would raise anyway
                self._old = old
                signal.signal(signal.SIGINT, self._handler)
        return self

    def check(self):
        """Raise ``KeyboardInterrupt`` if a SIGINT came since the block began."""
        if self.pending:
            self.pending = False
            raise KeyboardInterrupt

    def __exit__(self, exc_type, exc, tb):
        if self._old is not None:
            signal.signal(signal.SIGINT, self._old)
            self._old = None
        if exc_type is None:
            self.check()
        return False


@contextlib.contextmanager
def plain_interrupt():
    """Within the block, a Ctrl-C that Python raised inside numba's return path (it comes out as
    a ``SystemError`` caused by the ``KeyboardInterrupt``) is raised as the plain
    ``KeyboardInterrupt`` it is."""
    try:
        yield
    except SystemError as err:
        if isinstance(err.__cause__ or err.__context__, KeyboardInterrupt):
            raise KeyboardInterrupt from None
        raise
