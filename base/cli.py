"""The one command-line convention of ``python -m lumped``, ``python -m fem`` and
``python -m comparisons`` (each CLI builds its parser with :class:`ArgumentParser` and runs its
command through :func:`run_command`).

Exit codes:

- ``0``: done (a result, whatever it says: "no amplitude reaches zero porosity" is a result only
  when the command's job is to say so; see below);
- ``1``: a run that failed (:class:`base.errors.RunFailed`, ``FloatingPointError`` or a CLI's own run errors;
  a full disk, :class:`base.errors.WriteFailed`; a closed standard output): one ``error: ...`` line
  naming the time, the element, the case or the file;
- ``2``: bad input (:class:`base.errors.InputError`, argparse errors, a CLI's own input errors): one
  ``error: ...`` line naming the key or argument and what is allowed, no traceback;
- ``130``: interrupted (Ctrl-C); what was finished is kept (each CLI says where);
- ``141``: the reader of the output went away (``... | head``): no message, as a shell's own tools.

The same option names for the same things: ``--set SECTION.KEY=VALUE`` (repeatable),
``--json`` (machine output, SI units), ``--out`` (where results go), ``--quiet`` (no progress
bar; progress bars are drawn on a terminal only). :func:`add_common` adds them.
"""
import argparse
import sys

from .errors import InputError, RunFailed, WriteFailed
from .extras import missing_extra
from .progress import close_bars


class ArgumentParser(argparse.ArgumentParser):
    """argparse with the convention's bad-input form: one ``error:`` line, exit code 2 (no usage
    block; ``--help`` shows it)."""

    def error(self, message):
        print(f"error: {message} (see {self.prog} --help)", file=sys.stderr)
        raise SystemExit(2)


def add_common(parser, *, set_=True, json=True, out=None, quiet=True):
    """Add the shared options to a (sub)parser: ``--set``, ``--json``, ``--quiet`` and, if ``out``
    is a help text, ``--out``."""
    if set_:
        parser.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                            help="override a scene key (repeatable)")
    if json:
        parser.add_argument("--json", action="store_true", help="print JSON (SI units)")
    if out is not None:
        parser.add_argument("--out", metavar="PATH", help=out)
    if quiet:
        parser.add_argument("--quiet", "--no-progress", dest="quiet", action="store_true",
                            help="no progress bar")
    return parser


def missing_extra_exit(err: ImportError) -> int:
    """Exit 2 with the install hint of :func:`base.extras.missing_extra` (re-raises any other ImportError)."""
    hint = missing_extra(err)
    if hint is None:
        raise err
    close_bars()
    return error(hint, 2)


def run_main(module: str) -> int:
    """``python -m PACKAGE``: import the CLI ``module`` and run its ``main``; an optional package
    missing (:func:`base.extras.missing_extra`) is one ``error:`` line and exit 2."""
    import importlib

    try:
        return importlib.import_module(module).main()
    except ImportError as err:
        return missing_extra_exit(err)


def error(message, code):
    """Print one ``error:`` line and return ``code``."""
    text = " ".join(str(message).split("\n")[0].split()) or type(message).__name__
    print(f"error: {text}", file=sys.stderr)
    return code


class _Stdout:
    """The standard output, whose write errors (a full disk behind it, ``> /dev/full``) are a
    failed run (:class:`RunFailed`: the result is lost); a reader gone stays ``BrokenPipeError``."""

    def __init__(self, stream):
        self._stream = stream

    def _call(self, name, *args):
        try:
            return getattr(self._stream, name)(*args)
        except BrokenPipeError:
            raise
        except OSError as err:
            raise RunFailed(f"cannot write the standard output: {err.strerror or err}; the result is "
                            f"lost") from None

    def write(self, text):
        return self._call("write", text)

    def flush(self):
        return self._call("flush")

    def __getattr__(self, name):
        return getattr(self._stream, name)


def run_command(fn, args, *, input_errors=(), run_errors=(), interrupted=None):
    """Run ``fn(args)`` under the convention; returns the exit code (``fn``'s int, else 0).

    ``input_errors`` / ``run_errors``: a CLI's own exception classes for bad input (2) and failed
    runs (1), besides :class:`InputError` / :class:`RunFailed`; an optional package missing is bad
    input too (:func:`base.extras.missing_extra`). ``interrupted``: the line printed
    on Ctrl-C or SIGTERM (default ``"interrupted"``; SIGTERM is handled as Ctrl-C is,
    :func:`base.interrupt.sigterm_as_interrupt`). An ``OSError`` (a path that cannot be read or
    written) counts as bad input. A numerical warning (``RuntimeWarning``: overflow, invalid value,
    division by zero) raised in this project's code is a failed run (1), never a warning printed
    beside a result (:mod:`base.warning_policy`).
    """
    from .interrupt import sigterm_as_interrupt
    from .warning_policy import numerical_warnings_fail, warning_text

    if sys.stdout is None:  # started with its standard output closed (>&-): the result would be lost
        return error("standard output is closed: the result would be lost; redirect it to a file or to "
                     "/dev/null", 1)
    stdout = sys.stdout
    sys.stdout = _Stdout(stdout)
    try:
        with sigterm_as_interrupt(), numerical_warnings_fail():
            code = fn(args)
            sys.stdout.flush()  # a full disk or a lost reader behind stdout shows here, not at exit
    except KeyboardInterrupt:
        close_bars()
        print(interrupted or "interrupted", file=sys.stderr)
        return 130
    except (RunFailed, FloatingPointError, *run_errors) as err:
        close_bars()
        if isinstance(err, WriteFailed):  # a full disk: the result directories it made are removed
            from .outputs import discard_new_dirs

            discard_new_dirs()
        return error(err, 1)
    except RuntimeWarning as err:
        close_bars()
        return error(warning_text(err), 1)
    except (InputError, *input_errors) as err:
        close_bars()
        return error(err, 2)
    except ImportError as err:  # an optional package (an extra) not installed
        return missing_extra_exit(err)
    except BrokenPipeError:  # the reader of our output stopped (``| head``): no message, the shell's code
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # no second error at exit
        return 141
    except OSError as err:
        close_bars()
        where = f" '{err.filename}'" if getattr(err, "filename", None) else ""
        # a full disk is a run that failed (1); a path that cannot be read or written, bad input (2)
        from .outputs import discard_new_dirs, is_disk_full  # (imported here: a run's start-up skips it)

        if is_disk_full(err):
            discard_new_dirs()
            return error(f"cannot write{where}: {err.strerror or err}", 1)
        return error(f"{err.strerror or err}{where}", 2)
    finally:
        sys.stdout = stdout
        close_bars()
    return 0 if code is None else int(code)
