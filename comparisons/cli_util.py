"""The comparison scripts' side of the CLI convention (:mod:`lumped.cliutil`): bad input is one
``error:`` line and exit 2, a run that fails exit 1 (its message), Ctrl-C 130."""
from lumped import cliutil


class BadInput(cliutil.InputError):
    """A bad command-line value (scenes, specs, stores and output paths have their own types)."""


def bad_input_types():
    from lumped.scene import SceneError

    from .report import OutputError
    from .spec import SpecError
    from .store import StoreError

    return (BadInput, SceneError, OutputError, SpecError, StoreError)


def run_command(func, args):
    """Call a script's ``main(args)`` under the convention."""
    from fem.solver import FemRunError

    from .runner import SchedulerError, SweepAborted

    return cliutil.run_command(func, args, input_errors=bad_input_types() + (SchedulerError,),
                               run_errors=(FemRunError, FloatingPointError, SweepAborted))
