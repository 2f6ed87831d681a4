"""The validity atlas of the lumped model (``python -m comparisons atlas``, also ``uniformity --atlas``;
``uniformity`` runs a smaller map): the split by cause over the parameters that decide it.

By concept: :mod:`.study` (the points, their cases and runs on the sweep runner, the table, the cost
estimate), :mod:`.criterion` (the groups that decide each cause and the 1 % boundary),
:mod:`.paper_points` (points on the paper's curves), :mod:`.heldout` (held-out scenes off the
grid), :mod:`.report` (``report.md``), :mod:`.plots`, :mod:`.cli` (the command lines).
"""
from .criterion import fit
from .study import cases, check_cost, point_model, points, run, table, threshold_minimum

__all__ = ["cases", "check_cost", "fit", "point_model", "points", "run", "table", "threshold_minimum"]
