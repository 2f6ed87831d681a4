"""The stability study (``python -m comparisons stability``): the stiff and extreme cases, both
models, each under a wall-clock limit.

By concept: :mod:`.study` (the cases and the sweep's model), :mod:`.runs` (one case: both models, or
refused up front), :mod:`.time_limit` (a call in a child process killed at the limit),
:mod:`.report` (``stability.csv``, ``report.md``), :mod:`.cli`.
"""
from .report import write as write
from .runs import both_models
from .study import CASES as CASES
from .study import build_cases as build_cases
from .time_limit import call_limited as call_limited

#: The public face (the function a user calls; the names above it are the study's parts).
__all__ = ["both_models"]
