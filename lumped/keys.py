"""Checking input keys and numbers, one definition for scenes (:mod:`lumped.scene` and the sections
that the layers above validate, e.g. the FE's ``[fem]``), sweep specs and stores: the "did you mean"
hint, the number check, and the scene-key validators with their messages."""
import difflib
import math

from .cliutil import InputError


class SceneError(InputError):
    """Invalid scene input; the message names the key and what is allowed."""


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


#: ``default`` of :func:`key_number` for a key that must be given.
REQUIRED = object()


def unknown_key(key, allowed):
    """The :class:`SceneError` for an unknown scene key or section ``key`` (dotted), with a hint."""
    return SceneError(f"unknown scene key '{key}'{did_you_mean(key.split('.')[-1], allowed)}; "
                      f"allowed: {', '.join(sorted(allowed))}")


def key_number(table, section, key, default=REQUIRED, *, positive=False, nonnegative=False, integer=False):
    """The number at ``section.key`` of a scene's ``table`` (``default`` when absent; absent and
    :data:`REQUIRED`: refused), checked as :func:`number` does."""
    name = f"{section}.{key}"
    if key not in table:
        if default is REQUIRED:
            raise SceneError(f"missing scene key '{name}'")
        return default
    return number(table[key], f"scene key '{name}'", positive=positive, nonnegative=nonnegative,
                  integer=integer, error=SceneError)


def key_choice(table, section, key, choices, default):
    """The value at ``section.key`` (``default`` when absent), one of ``choices``."""
    v = table.get(key, default)
    if v not in choices:
        raise SceneError(f"scene key '{section}.{key}' must be one of {', '.join(map(repr, choices))} (got "
                         f"{v!r}){did_you_mean(v, choices) if isinstance(v, str) else ''}")
    return v


def key_numbers(table, section, key):
    """The list of finite numbers at ``section.key``."""
    v = table[key]
    if not isinstance(v, list) or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
        raise SceneError(f"scene key '{section}.{key}' must be a list of numbers (got {v!r})")
    if not all(math.isfinite(x) for x in v):
        raise SceneError(f"scene key '{section}.{key}' must hold finite numbers (got {v!r})")
    return [float(x) for x in v]
