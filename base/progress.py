"""The one progress bar of the project (``tqdm`` on stderr, drawn on a terminal only)."""
import sys


def show_progress(args):
    """Progress bars: on a terminal, not with ``--quiet`` or ``--json``."""
    return not getattr(args, "quiet", False) and not getattr(args, "json", False) and sys.stderr.isatty()


def progress_bar(iterable=None, *, enabled, **kw):
    """The one progress bar of the project: ``tqdm`` on stderr, drawn only if ``enabled`` (from
    :func:`show_progress`, or a function's ``progress`` argument) and stderr is a terminal, whoever
    asks (a library caller's ``progress=True`` into a pipe or a file draws nothing); ``kw`` as
    tqdm's (``total``, ``desc``, ``unit``, ``leave``, ...). Disabled, it still counts and iterates,
    drawing nothing. :func:`base.cli.run_command` clears every bar still open before its last line."""
    return _tqdm()(iterable, disable=not (enabled and sys.stderr.isatty()), file=sys.stderr,
                   dynamic_ncols=True, **kw)


def _tqdm():
    from tqdm import tqdm

    return tqdm


def close_bars():
    """Clear every progress bar still open (one an exception left behind), so that no bar is drawn
    after a command's last line (``interrupted``, ``error: ...``); none if tqdm was never imported
    (no bar was made: a command's start-up does not pay for tqdm's import)."""
    if "tqdm" not in sys.modules:
        return
    for bar in list(getattr(_tqdm(), "_instances", ())):
        bar.leave = False
        bar.close()
