"""The stability study (``python -m comparisons stability``): the stiff and extreme cases, both
models, each under a wall-clock limit.

By concept: :mod:`.study` (the cases and the sweep's model), :mod:`.runs` (one case: both models, or
refused up front), :mod:`.time_limit` (a call in a child process killed at the limit),
:mod:`.report` (``stability.csv``, ``report.md``), :mod:`.cli`.
"""
from .report import write
from .runs import both_models
from .study import CASES, build_cases
from .time_limit import call_limited

__all__ = ["CASES", "both_models", "build_cases", "call_limited", "write"]
