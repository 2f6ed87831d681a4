"""The comparison scripts' bad command-line values (:mod:`lumped.cliutil`'s convention: one
``error:`` line and exit 2); scenes, specs, stores and output paths have their own error types."""
from lumped import cliutil


class BadInput(cliutil.InputError):
    """A bad command-line value of a comparison script."""
