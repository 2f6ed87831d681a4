"""What every command line does first (``python -m lumped``, ``python -m fem``, ``python -m
comparisons``, ``python -m fem.render``: their ``__main__`` calls :func:`main` before it imports
anything heavy), so that the convention of :mod:`base.cli` holds from the first instant:

- Ctrl-C and SIGTERM stop the process with one line, ``interrupted``, and exit 130 also while the
  packages are still being imported (numpy, scipy, numba take a second or two) or while the
  interpreter shuts down, never with a traceback or the default SIGTERM death (143); one that
  something swallowed before it could stop the run (a library's bare ``except``) still ends it
  as interrupted, 130, when the run would have ended 0;
- SIGXFSZ (a file grown past ``ulimit -f``) is ignored, so that the write fails with ``EFBIG`` and
  ends as the full disk it is (:class:`base.errors.WriteFailed`, exit 1) instead of killing the
  process with a core dump;
- the environment is checked (:func:`check_environment`): a setting that would break an import
  (``NUMBA_NUM_THREADS=0``) is one ``error:`` line and exit 2; plots are drawn into files by
  matplotlib's Agg backend whatever ``MPLBACKEND`` says (the tool never opens a window, and an
  unknown backend would otherwise fail every plot);
- a closed standard output (``>&-``) is a failed run (exit 1, one line) before any work: the
  result would be lost (:func:`base.cli.run_command`).

This module imports only the standard library's ``os``, ``signal`` and ``sys`` (and
:mod:`base.interrupt`, which imports only the standard library too).
"""
import os
import signal
import sys

#: The environment variables checked at start, and what they must be.
CHECKED = {"NUMBA_NUM_THREADS": "a positive integer (the threads of numba's parallel loops)"}


def install():
    """The first thing a CLI does: SIGTERM raises ``KeyboardInterrupt`` as Ctrl-C does (a SIGINT
    left ignored by the parent, a script's background job, stays ignored), SIGXFSZ is ignored,
    plots go to the Agg backend."""
    from .interrupt import raise_interrupt  # (the standard library only, as this module)

    signal.signal(signal.SIGTERM, raise_interrupt)
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:  # not where it was left ignored
        signal.signal(signal.SIGINT, raise_interrupt)
    if hasattr(signal, "SIGXFSZ"):
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    os.environ["MPLBACKEND"] = "Agg"
    _matplotlib_config()


def _matplotlib_config():
    """Where matplotlib keeps its font cache: its own choice if it can write there, else (no writable
    home: a read-only container, another user's install) a private directory of the user's in the
    temporary directory, instead of matplotlib's warning and a new temporary directory each run."""
    if os.environ.get("MPLCONFIGDIR"):
        return
    home = os.environ.get("XDG_CONFIG_HOME") or os.path.join(os.path.expanduser("~"), ".config")
    config = os.path.join(home, "matplotlib")
    try:
        os.makedirs(config, exist_ok=True)
        if os.access(config, os.W_OK | os.X_OK):
            return
    except OSError:
        pass
    from .jitcache import private_dir

    private = private_dir("pulsecompact-matplotlib-{uid}")
    if private is not None:
        os.environ["MPLCONFIGDIR"] = str(private)


def check_environment(environ=None):
    """The first environment setting that would break the tool, as an error message, or None."""
    environ = os.environ if environ is None else environ
    for name, what in CHECKED.items():
        value = environ.get(name)
        if value is not None and not (value.strip().isdigit() and int(value) > 0):
            return f"{name}={value!r}: must be {what}; unset it or give e.g. {name}=1"
    return None


def interrupted(err):
    """Whether ``err`` is a Ctrl-C (or SIGTERM), also when a library wrapped it (an import or a
    compiled call that turned the ``KeyboardInterrupt`` into another error)."""
    seen = set()
    while err is not None and id(err) not in seen:
        if isinstance(err, KeyboardInterrupt):
            return True
        seen.add(id(err))
        err = err.__cause__ or err.__context__
    return False


def _forget_interrupt():
    """Clear CPython's record of a Ctrl-C that escaped code it ran for a library (a compiled module
    being imported): with it set, the interpreter kills itself with SIGINT after a clean exit, so
    the exit code is -2, not the 130 said. Running any code through ``PyRun_SimpleString`` resets
    it."""
    try:
        import ctypes

        ctypes.pythonapi.PyRun_SimpleString(b"pass")
    except (ImportError, AttributeError, OSError):
        pass


def _leave(code):
    """End the process with ``code``; a Ctrl-C or SIGTERM from now on (the interpreter shutting
    down) exits at once with the same code, without a traceback."""
    for stream in (sys.stdout, sys.stderr):
        try:
            if stream is not None:
                stream.flush()
        except (OSError, ValueError):
            pass
    if code == 130:
        _forget_interrupt()

    def quit_now(signum, frame):
        os._exit(code)

    outputs = sys.modules.get("base.outputs")
    if outputs is not None and outputs.EXIT_AT_ONCE:  # a library's file that would crash it at exit
        os._exit(code)

    if signal.getsignal(signal.SIGINT) is not signal.SIG_IGN:
        signal.signal(signal.SIGINT, quit_now)
    signal.signal(signal.SIGTERM, quit_now)
    sys.exit(code)


def main(module):
    """Run the CLI ``module``'s ``main`` under the convention from the first instant (see the module
    docstring); never returns."""
    try:
        install()
        if sys.stderr is None:  # stderr closed (2>&-): our one line has nowhere to go
            sys.stderr = open(os.devnull, "w")
        problem = check_environment()
        if problem is not None:
            print(f"error: {problem}", file=sys.stderr)
            code = 2
        else:
            from .cli import run_main

            code = run_main(module)
    except BaseException as err:  # noqa: BLE001 (a Ctrl-C anywhere before run_command took over)
        if isinstance(err, SystemExit):
            code = err.code if isinstance(err.code, int) else (0 if err.code is None else 1)
            if not isinstance(err.code, (int, type(None))):
                print(err.code, file=sys.stderr)
        elif interrupted(err):
            print("interrupted", file=sys.stderr)
            code = 130
        else:
            raise
    if code == 0 and _signalled():
        # a Ctrl-C or SIGTERM came and was swallowed before it could stop the run (a library's
        # bare except, a ctypes callback): the run was asked to stop, so it did not end as asked
        print("interrupted", file=sys.stderr)
        code = 130
    _leave(code)


def _signalled():
    """Whether this process received a Ctrl-C or SIGTERM (:func:`base.interrupt.received`)."""
    interrupt = sys.modules.get("base.interrupt")
    return interrupt is not None and interrupt.received()
