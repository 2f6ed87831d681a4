"""The one command-line convention of ``python -m lumped``, ``python -m fem`` and
``python -m comparisons`` (each CLI builds its parser with :class:`ArgumentParser` and runs its
command through :func:`run_command`).

Exit codes:

- ``0``: done (a result, whatever it says: "no amplitude reaches zero porosity" is a result only
  when the command's job is to say so; see below);
- ``1``: a run that failed (:class:`RunFailed`, ``FloatingPointError`` or a CLI's own run errors):
  one ``error: ...`` line naming the time, the element or the case;
- ``2``: bad input (:class:`InputError`, argparse errors, a CLI's own input errors): one
  ``error: ...`` line naming the key or argument and what is allowed, no traceback;
- ``130``: interrupted (Ctrl-C); what was finished is kept (each CLI says where).

The same option names for the same things: ``--set SECTION.KEY=VALUE`` (repeatable),
``--json`` (machine output, SI units), ``--out`` (where results go), ``--quiet`` (no progress
bar; progress bars are drawn on a terminal only). :func:`add_common` adds them.
"""
import argparse
import math
import os
import sys
from pathlib import Path

#: The JSON keys every model's run summary has (``lumped run --json``, ``fem run --json`` and its
#: ``summary.json``, also of a failed or interrupted run): the FE's ``theta_end`` is
#: ``1 - rho_end / rho_max`` of its unloaded density, the lumped model's counterpart.
SUMMARY_KEYS = ("rho_end", "theta_end", "reached_zero", "t_end", "t_compacted", "ended_by")


class InputError(ValueError):
    """Bad input: the message names the key or argument and what is allowed (exit code 2)."""


class RunFailed(RuntimeError):
    """A run that failed: the message names the time, the element or the case (exit code 1)."""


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


def show_progress(args):
    """Progress bars: on a terminal, not with ``--quiet`` or ``--json``."""
    return not getattr(args, "quiet", False) and not getattr(args, "json", False) and sys.stderr.isatty()


def progress_bar(iterable=None, *, enabled, **kw):
    """The one progress bar of the project: ``tqdm`` on stderr (``enabled``: from
    :func:`show_progress`, or a function's ``progress`` argument); ``kw`` as tqdm's (``total``,
    ``desc``, ``unit``, ``leave``, ...). Disabled, it still counts and iterates, drawing nothing."""
    from tqdm import tqdm

    return tqdm(iterable, disable=not enabled, file=sys.stderr, dynamic_ncols=True, **kw)


# argparse ``type=`` checkers: the message names what is allowed (argparse adds the argument)
def positive_float(text):
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number > 0 (got {text!r})") from None
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0 (got {text!r})")
    return v


def positive_int(text):
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number >= 1 (got {text!r})") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be a whole number >= 1 (got {text!r})")
    return v


def float_in(lo, hi, *, lo_open=False, hi_open=False):
    """A ``type=`` checker for a finite float in ``[lo, hi]`` (ends open if asked)."""
    left, right = "(" if lo_open else "[", ")" if hi_open else "]"

    def check(text):
        try:
            v = float(text)
        except ValueError:
            v = math.nan
        ok = math.isfinite(v) and (v > lo if lo_open else v >= lo) and (v < hi if hi_open else v <= hi)
        if not ok:
            raise argparse.ArgumentTypeError(f"must lie in {left}{lo:g}, {hi:g}{right} (got {text!r})")
        return v

    return check


def output_dir(path, name="--out"):
    """Make (if needed) and check a writable output directory; :class:`InputError` naming
    ``name`` if it is a file, below a file, or not writable."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise InputError(f"{name} '{path}' is a file, not a directory")
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise InputError(f"{name} '{path}': cannot create the directory ({err.strerror})") from None
    if not os.access(p, os.W_OK | os.X_OK):
        raise InputError(f"{name} '{path}': directory is not writable")
    return p


def output_file(path, name="--out", suffixes=None):
    """Check an output file path before any work: its directory exists and is writable, it is not
    a directory, and (if ``suffixes`` is given) its suffix is one of them (any case)."""
    p = Path(path)
    if suffixes is not None and p.suffix.lower() not in suffixes:
        raise InputError(f"{name} '{path}' must end in one of {', '.join(suffixes)}")
    if p.is_dir():
        raise InputError(f"{name} '{path}' is a directory, not a file")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise InputError(f"{name} '{path}': directory '{parent}' does not exist")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise InputError(f"{name} '{path}': directory '{parent}' is not writable")
    return p


def error(message, code):
    """Print one ``error:`` line and return ``code``."""
    text = " ".join(str(message).split("\n")[0].split()) or type(message).__name__
    print(f"error: {text}", file=sys.stderr)
    return code


def run_command(fn, args, *, input_errors=(), run_errors=(), interrupted=None):
    """Run ``fn(args)`` under the convention; returns the exit code (``fn``'s int, else 0).

    ``input_errors`` / ``run_errors``: a CLI's own exception classes for bad input (2) and failed
    runs (1), besides :class:`InputError` / :class:`RunFailed`. ``interrupted``: the line printed
    on Ctrl-C (default ``"interrupted"``). An ``OSError`` (a path that cannot be read or written)
    counts as bad input.
    """
    try:
        code = fn(args)
    except KeyboardInterrupt:
        print(interrupted or "interrupted", file=sys.stderr)
        return 130
    except (RunFailed, FloatingPointError, *run_errors) as err:
        return error(err, 1)
    except (InputError, *input_errors) as err:
        return error(err, 2)
    except OSError as err:
        where = f" '{err.filename}'" if getattr(err, "filename", None) else ""
        return error(f"{err.strerror or err}{where}", 2)
    return 0 if code is None else int(code)
