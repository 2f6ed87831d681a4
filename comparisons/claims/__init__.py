"""``python -m comparisons claims``: the paper's qualitative conclusions checked by both models.

The package, by concept: :mod:`.cases` (the paper's curves and the FE cases on them),
:mod:`.runs` (the FE runs of a point: the sweep models), :mod:`.compute` (the sweep and the
lumped model, assembled into curves), :mod:`.measures` (plain measures of a curve),
:mod:`.verdict` (parts and verdicts), :mod:`.rods`, :mod:`.scaling`, :mod:`.shells` (the claims'
checks), :mod:`.catalog` (the claims), :mod:`.table` (JSON, CSV, the table), :mod:`.plots`,
:mod:`.report`, :mod:`.cli`.
"""
from .cli import add_parser, main

__all__ = ["add_parser", "main"]
