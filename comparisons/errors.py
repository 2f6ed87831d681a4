"""The comparison scripts' bad command-line values (:mod:`base.cli`'s convention: one
``error:`` line and exit 2); scenes, specs, stores and output paths have their own error types."""
from base.errors import InputError


class BadInput(InputError):
    """A bad command-line value of a comparison script."""
