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


def add_runner_options(p, what="results"):
    """The sweep runner's options, the same in ``sweep``, ``uniformity`` and ``stability``:
    ``--workers``, ``--scheduler``, ``--allow-mixed-versions``, and ``--quiet``
    (:func:`lumped.cliutil.add_common`)."""
    p.add_argument("--workers", type=int, default=None, help="local worker processes (default: CPU count)")
    p.add_argument("--scheduler", default=None,
                   help="run on a dask.distributed cluster: scheduler address (tcp://host:8786) or "
                        "scheduler file")
    p.add_argument("--allow-mixed-versions", action="store_true",
                   help=f"add to a store that holds {what} of another version of the model")
    cliutil.add_common(p, set_=False, json=False, quiet=True)

