"""The work-precision study (``python -m comparisons work-precision``): error against run time of the
lumped solver and both FE integrators.

By concept: :mod:`.study` (the series: :func:`work_precision`), :mod:`.measures` (references, orders,
the cheapest run, the crossover), :mod:`.report` (CSV, JSON summary, ``report.md``), :mod:`.plots`,
:mod:`.cli`.
"""
from .report import summary, write
from .study import work_precision

__all__ = ["summary", "work_precision", "write"]
