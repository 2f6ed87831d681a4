"""FE-verified inverse design (``python -m comparisons design``): the pulse whose FE end density
meets a target.

By concept: :mod:`.study` (the lumped design, the FE's mesh error, the answer: :func:`fe_design`),
:mod:`.search` (the safeguarded secant on one mesh), :mod:`.runs` (the FE points, kept in a store),
:mod:`.report` (``report.md``, ``design.csv``, the printed answer), :mod:`.plots`, :mod:`.cli`.
"""
from .report import write as write
from .runs import FemPoints as FemPoints
from .study import FeDesign as FeDesign
from .study import fe_design, lumped_design

#: The public face (the functions a user calls; the names above it are the study's parts).
__all__ = ["fe_design", "lumped_design"]
