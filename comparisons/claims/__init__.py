"""``python -m comparisons claims``: the paper's qualitative conclusions checked by both models.

The package, by concept: :mod:`.cases` (the paper's curves and the FE cases on them),
:mod:`.runs` (the FE runs of a point: the sweep models), :mod:`.compute` (the sweep and the
lumped model, assembled into curves), :mod:`.measures` (plain measures of a curve),
:mod:`.verdict` (parts and verdicts), :mod:`.rods`, :mod:`.scaling`, :mod:`.shells` (the claims'
checks), :mod:`.catalog` (the claims), :mod:`.table` (JSON, CSV, the table), :mod:`.plots`,
:mod:`.report`, :mod:`.study` (the audit as one call: :func:`claims`), :mod:`.cli`.
"""
from .cli import add_parser as add_parser
from .cli import main as main
from .study import Claims as Claims
from .study import claims

#: The public face (the function a user calls; the names above it are the study's parts).
__all__ = ["claims"]
