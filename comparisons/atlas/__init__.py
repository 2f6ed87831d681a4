"""The validity atlas of the lumped model (``python -m comparisons atlas``, also ``uniformity --atlas``;
``uniformity`` runs a smaller map): the split by cause over the parameters that decide it.

By concept: :mod:`.study` (the points, their cases and runs on the sweep runner, the table, the cost
estimate), :mod:`.criterion` (the groups that decide each cause and the 1 % boundary),
:mod:`.paper_points` (points on the paper's curves), :mod:`.heldout` (held-out scenes off the
grid), :mod:`.report` (``report.md``), :mod:`.plots`, :mod:`.cli` (the command lines).
"""
from .criterion import fit as fit
from .study import cases as cases
from .study import check_cost as check_cost
from .study import point_model
from .study import points as points
from .study import run as run
from .study import table as table
from .study import threshold_minimum as threshold_minimum

#: The public face (the function a user calls; the names above it are the study's parts).
__all__ = ["point_model"]
