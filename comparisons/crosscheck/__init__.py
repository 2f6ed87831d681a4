"""The cross-check (``python -m comparisons crosscheck``, the main job): both models on one scene,
and where their difference comes from.

By concept: :mod:`.study` (the comparison: :func:`crosscheck`, :class:`CrossCheck`), :mod:`.causes`
(the split of the difference by cause), :mod:`.runs` (the runs behind the split), :mod:`.report`
(the verdict, ``crosscheck.csv``, ``report.md``), :mod:`.plots`, :mod:`.cli` (the command line).
"""
from .causes import CAUSES as CAUSES
from .causes import Split as Split
from .causes import split as split
from .report import verdict as verdict
from .report import write as write
from .study import DEFAULT_SCENE as DEFAULT_SCENE
from .study import CrossCheck as CrossCheck
from .study import crosscheck
from .study import warm_lumped as warm_lumped

#: The public face (the functions a user calls; the names above it are the study's parts).
__all__ = ["crosscheck"]
