"""``python -m comparisons COMMAND``: the studies (``crosscheck``, ``atlas`` and ``uniformity``,
``work-precision``, ``stability``, ``design``, ``claims``), each adding its own subcommand from its
package's ``cli`` module, and the sweep engine's ``sweep``, ``sweep-export`` and ``sweep-plot``
(:mod:`comparisons.sweeps.cli`); every command runs under the
CLIs' one convention (:mod:`base.cli`): bad input is one ``error:`` line and exit 2, a run that
fails exit 1 (its message), Ctrl-C 130."""
import importlib

import base.cli
from base.cli import ArgumentParser

#: The studies' command lines: each module adds its own subcommand(s) (``add_parser(sub)``).
STUDIES = ("crosscheck.cli", "atlas.cli", "work_precision.cli", "stability.cli", "design.cli", "claims.cli")


def build_parser():
    from .sweeps import cli as sweeps_cli

    p = ArgumentParser(prog="python -m comparisons",
                       description="Studies and parameter sweeps of the compaction models.")
    sub = p.add_subparsers(dest="command", required=True, parser_class=ArgumentParser)
    sweeps_cli.add_parsers(sub)
    for name in STUDIES:
        importlib.import_module(f".{name}", __package__).add_parser(sub)
    return p


def run_command(func, args):
    """Call a study's ``func(args)`` under the convention, with the comparisons' error types."""
    from fem.solver import FemRunError

    from .report import OutputError
    from .sweeps import cli as sweeps_cli

    return base.cli.run_command(func, args, input_errors=(OutputError, *sweeps_cli.INPUT_ERRORS),
                                run_errors=(FemRunError, FloatingPointError, *sweeps_cli.RUN_ERRORS))


def main(argv=None):
    from .sweeps import cli as sweeps_cli

    args = build_parser().parse_args(argv)
    if args.command in sweeps_cli.COMMANDS:
        return sweeps_cli.run(args)
    return run_command(args.func, args)
