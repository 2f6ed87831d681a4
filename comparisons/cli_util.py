"""The comparison scripts' side of the CLI convention: bad input is one ``error:`` line and exit 2,
a run that fails exit 1 (its message), Ctrl-C 130."""
import sys


class BadInput(ValueError):
    """A bad command-line value (not a scene or spec error, which have their own types)."""


def bad_input_types():
    from lumped.scene import SceneError

    from .report import OutputError
    from .spec import SpecError
    from .store import StoreError

    return (BadInput, SceneError, OutputError, SpecError, StoreError)


def run_command(func, args):
    """Call a script's ``main(args)``; bad input -> ``error: ...`` and 2."""
    try:
        return func(args)
    except bad_input_types() as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
