"""The work-precision study (``python -m comparisons work-precision``): error against run time of the
lumped solver and both FE integrators.

By concept: :mod:`.study` (the series: :func:`work_precision`), :mod:`.measures` (references, orders,
the cheapest run, the crossover), :mod:`.report` (CSV, JSON summary, ``report.md``), :mod:`.plots`,
:mod:`.cli`.
"""
from .report import summary as summary
from .report import write as write
from .study import work_precision

#: The public face (the function a user calls; the names above it are the study's parts).
__all__ = ["work_precision"]
