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
- ``130``: interrupted (Ctrl-C); what was finished is kept (each CLI says where);
- ``141``: the reader of the output went away (``... | head``): no message, as a shell's own tools.

The same option names for the same things: ``--set SECTION.KEY=VALUE`` (repeatable),
``--json`` (machine output, SI units), ``--out`` (where results go), ``--quiet`` (no progress
bar; progress bars are drawn on a terminal only). :func:`add_common` adds them.
"""
import argparse
import json
import math
import sys
import warnings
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
    """The one progress bar of the project: ``tqdm`` on stderr, drawn only if ``enabled`` (from
    :func:`show_progress`, or a function's ``progress`` argument) and stderr is a terminal, whoever
    asks (a library caller's ``progress=True`` into a pipe or a file draws nothing); ``kw`` as
    tqdm's (``total``, ``desc``, ``unit``, ``leave``, ...). Disabled, it still counts and iterates,
    drawing nothing. :func:`run_command` clears every bar still open before its last line."""
    return _tqdm()(iterable, disable=not (enabled and sys.stderr.isatty()), file=sys.stderr,
                   dynamic_ncols=True, **kw)


def _tqdm():
    from tqdm import tqdm

    return tqdm


def close_bars():
    """Clear every progress bar still open (one an exception left behind), so that no bar is drawn
    after a command's last line (``interrupted``, ``error: ...``)."""
    for bar in list(getattr(_tqdm(), "_instances", ())):
        bar.leave = False
        bar.close()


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


def _non_finite(obj, path="result"):
    """The path (``result['key'][2]``) of the first non-finite float in ``obj``, or None."""
    if isinstance(obj, float):
        return None if math.isfinite(obj) else f"{path} = {obj!r}"
    if isinstance(obj, dict):
        items = obj.items()
    elif isinstance(obj, (list, tuple)):
        items = enumerate(obj)
    else:
        return None
    for k, v in items:
        where = _non_finite(v, f"{path}[{k!r}]")
        if where is not None:
            return where
    return None


def _to_none(obj, test):
    if isinstance(obj, float) and test(obj):
        return None
    if isinstance(obj, dict):
        return {k: _to_none(v, test) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_to_none(v, test) for v in obj]
    return obj


def dumps(obj, *, nulls="none", default=None, **kw):
    """The one JSON writer of every result (``--json``, ``summary.json``, the stores, the CSVs'
    provenance): strict JSON (``allow_nan=False``; numpy scalars and arrays as numbers and lists).
    A non-finite number is a failed result: :class:`RunFailed` naming where it is. ``nulls="nan"``:
    NaN marks a missing value (a study's table, e.g. a column of a failed case) and is written as
    ``null``, an infinity is still refused; ``nulls="all"``: every non-finite number is written as
    ``null`` (what a failed run leaves, metadata)."""
    def plain(o):
        if hasattr(o, "tolist"):  # numpy scalars and arrays
            return o.tolist()
        if default is not None:
            return default(o)
        raise TypeError(f"a value of type {type(o).__name__} is not JSON-serialisable")

    obj = json.loads(json.dumps(obj, default=plain))  # plain data (numpy values as floats), NaN kept
    if nulls != "none":
        obj = _to_none(obj, math.isnan if nulls == "nan" else (lambda v: not math.isfinite(v)))
    where = _non_finite(obj)
    if where is not None:
        raise RunFailed(f"a non-finite number in the result: {where} (refused: a result must be finite)")
    return json.dumps(obj, allow_nan=False, **kw)


#: The optional packages of each extra of ``pyproject.toml``: a command that needs one which is not
#: installed says which extra to install (exit 2), instead of a traceback.
EXTRAS = {"skfem": "fem", "meshio": "fem", "h5py": "fem", "pyvista": "render", "imageio": "render",
          "imageio_ffmpeg": "render", "dask": "dask", "distributed": "dask"}


def missing_extra(err: ImportError) -> str | None:
    """The install hint for ``err`` when it is an optional package of :data:`EXTRAS` missing, else None."""
    top = (getattr(err, "name", None) or "").split(".")[0]
    extra = EXTRAS.get(top)
    if extra is None:
        return None
    return (f"this command needs the optional package '{top}', which is not installed: "
            f"pip install -e \".[{extra}]\" (or \".[all]\")")


def missing_extra_exit(err: ImportError) -> int:
    """Exit 2 with the install hint of :func:`missing_extra` (re-raises any other ImportError)."""
    hint = missing_extra(err)
    if hint is None:
        raise err
    close_bars()
    return error(hint, 2)


def run_main(module: str) -> int:
    """``python -m PACKAGE``: import the CLI ``module`` and run its ``main``; an optional package
    missing (:func:`missing_extra`) is one ``error:`` line and exit 2."""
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


#: The modules whose numerical warnings are failures under :func:`run_command` (a regex of module names).
OWN_MODULES = r"(lumped|fem|comparisons)(\.|$)"


def _warning_text(err):
    """``"overflow encountered in power (lumped/hardening.py:42)"``: the warning and our line it came from."""
    import traceback

    own = [f for f in traceback.extract_tb(err.__traceback__)
           if any(f"/{p}/" in f.filename for p in ("lumped", "fem", "comparisons"))]
    where = f" ({'/'.join(Path(own[-1].filename).parts[-2:])}:{own[-1].lineno})" if own else ""
    return f"numerical trouble: {err}{where}; the result would not be trustworthy"


def run_command(fn, args, *, input_errors=(), run_errors=(), interrupted=None):
    """Run ``fn(args)`` under the convention; returns the exit code (``fn``'s int, else 0).

    ``input_errors`` / ``run_errors``: a CLI's own exception classes for bad input (2) and failed
    runs (1), besides :class:`InputError` / :class:`RunFailed`; an optional package missing is bad
    input too (:func:`missing_extra`). ``interrupted``: the line printed
    on Ctrl-C or SIGTERM (default ``"interrupted"``; SIGTERM is handled as Ctrl-C is,
    :func:`lumped.interrupt.sigterm_as_interrupt`). An ``OSError`` (a path that cannot be read or
    written) counts as bad input. A numerical warning (``RuntimeWarning``: overflow, invalid value,
    division by zero) raised in this project's code is a failed run (1), never a warning printed
    beside a result.
    """
    from .interrupt import sigterm_as_interrupt

    try:
        with sigterm_as_interrupt(), warnings.catch_warnings():
            warnings.filterwarnings("error", category=RuntimeWarning, module=OWN_MODULES)
            code = fn(args)
    except KeyboardInterrupt:
        close_bars()
        print(interrupted or "interrupted", file=sys.stderr)
        return 130
    except (RunFailed, FloatingPointError, *run_errors) as err:
        close_bars()
        return error(err, 1)
    except RuntimeWarning as err:
        close_bars()
        return error(_warning_text(err), 1)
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
        return error(f"{err.strerror or err}{where}", 2)
    finally:
        close_bars()
    return 0 if code is None else int(code)
