"""The cross-check (``python -m comparisons crosscheck``, the main job): both models on one scene,
and where their difference comes from.

By concept: :mod:`.study` (the comparison: :func:`crosscheck`, :class:`CrossCheck`), :mod:`.causes`
(the split of the difference by cause), :mod:`.runs` (the runs behind the split), :mod:`.report`
(the verdict, ``crosscheck.csv``, ``report.md``), :mod:`.plots`, :mod:`.cli` (the command line).
"""
from .causes import CAUSES, Split, split
from .report import verdict, write
from .study import DEFAULT_SCENE, CrossCheck, crosscheck, warm_lumped

__all__ = ["CAUSES", "DEFAULT_SCENE", "CrossCheck", "Split", "crosscheck", "split", "verdict", "warm_lumped",
           "write"]
