"""Checking input keys and numbers, one definition for scenes (:mod:`lumped.scene`), sweep specs
and stores (:mod:`comparisons`): the "did you mean" hint and the number check."""
import difflib
import math


def did_you_mean(word, allowed):
    """``" (did you mean 'x'?)"`` for the entry of ``allowed`` closest to ``word``, else ``""``."""
    hint = difflib.get_close_matches(str(word), sorted(allowed), n=1)
    return f" (did you mean '{hint[0]}'?)" if hint else ""


def number(value, name, *, positive=False, nonnegative=False, integer=False, error=ValueError):
    """``value`` as a float (an int with ``integer``), or ``error`` raised with a message naming
    ``name`` (e.g. ``"scene key 'pulse.period'"``) and what is allowed."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise error(f"{name} must be a number (got {value!r})")
    if integer and not float(value).is_integer():
        raise error(f"{name} must be a whole number (got {value!r})")
    if not math.isfinite(value):
        raise error(f"{name} must be finite (got {value!r})")
    if positive and not value > 0:
        raise error(f"{name} must be > 0 (got {value!r})")
    if nonnegative and not value >= 0:
        raise error(f"{name} must be >= 0 (got {value!r})")
    return int(value) if integer else float(value)
