"""Checking names and numbers of any input (scenes, sweep specs and stores, CLI options): the one
"did you mean" hint and the one number check. The scene-key validators built on them are
:mod:`lumped.keys`."""
import difflib
import math


def did_you_mean(word, allowed):
    """``" (did you mean 'x'?)"`` for the entry of ``allowed`` closest to ``word`` ignoring case
    (``gpa`` -> ``GPa``, ``lumpd`` -> ``lumped``), else ``""``: the one hint of every name the
    project matches (scene keys and values, models, powders, units, options' names)."""
    allowed = [str(a) for a in allowed]
    folded = {}
    for a in sorted(allowed):
        folded.setdefault(a.lower(), a)
    word = str(word)
    if word.lower() in folded and folded[word.lower()] != word:
        return f" (did you mean '{folded[word.lower()]}'?)"
    hint = difflib.get_close_matches(word.lower(), sorted(folded), n=1)
    return f" (did you mean '{folded[hint[0]]}'?)" if hint and folded[hint[0]] != word else ""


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
