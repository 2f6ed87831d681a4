"""FE-verified inverse design (``python -m comparisons design``): the pulse whose FE end density
meets a target.

By concept: :mod:`.study` (the lumped design, the FE's mesh error, the answer: :func:`fe_design`),
:mod:`.search` (the safeguarded secant on one mesh), :mod:`.runs` (the FE points, kept in a store),
:mod:`.report` (``report.md``, ``design.csv``, the printed answer), :mod:`.plots`, :mod:`.cli`.
"""
from .report import write
from .runs import FemPoints
from .study import FeDesign, fe_design, lumped_design

__all__ = ["FeDesign", "FemPoints", "fe_design", "lumped_design", "write"]
