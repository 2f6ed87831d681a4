"""The scene-key validators, one definition for scenes (:mod:`lumped.scene` and the sections that the
layers above validate, e.g. the FE's ``[fem]``): :class:`SceneError` and the key checks with their
messages, on :mod:`base.checks` (the "did you mean" hint, the one number reader).

Every number key of every section is read by :func:`key_number` (or :func:`key_numbers` for a
list): what is not a number (a string, a boolean, a TOML date or time), an integer beyond double
precision, a value that is not finite and a value outside the key's range are refused naming the
key. :func:`plain_data` refuses, before anything else, a value that no scene key can hold (a TOML
date or time anywhere in the scene), naming its key.
"""
import datetime

from base.checks import Number, did_you_mean, shown
from base.errors import InputError


class SceneError(InputError):
    """Invalid scene input; the message names the key and what is allowed."""


#: ``default`` of :func:`key_number` for a key that must be given.
REQUIRED = object()


def unknown_key(key, allowed):
    """The :class:`SceneError` for an unknown scene key or section ``key`` (dotted), with a hint."""
    return SceneError(f"unknown scene key '{key}'{did_you_mean(key.split('.')[-1], allowed)}; "
                      f"allowed: {', '.join(sorted(allowed))}")


def plain_data(value, where="", what="scene key"):
    """A copy of ``value`` (a scene's tables as read from TOML or given from Python) as plain data:
    tables with string keys, lists, strings, numbers, booleans. A TOML date or time (or any other
    object) is refused (:class:`SceneError`) naming its key: no scene key holds one."""
    if isinstance(value, dict):
        out = {}
        for k, v in value.items():
            if not isinstance(k, str) or not k.strip():
                raise SceneError(f"{what} names must be non-empty strings (got {k!r} in "
                                 f"'{where or 'the scene'}')")
            out[k] = plain_data(v, f"{where}.{k}" if where else k, what)
        return out
    if isinstance(value, (list, tuple)):
        return [plain_data(v, f"{where}[{i}]", what) for i, v in enumerate(value)]
    if isinstance(value, (str, bool, int, float)) or value is None:
        return value
    kind = "a TOML date or time: " if isinstance(value, (datetime.date, datetime.time)) else ""
    raise SceneError(f"{what} '{where}' holds {shown(value)} ({kind}scenes and specs hold numbers, strings, "
                     f"lists and tables)")


def key_number(table, section, key, default=REQUIRED, *, positive=False, nonnegative=False, integer=False,
               lo=None, hi=None, lo_open=False, hi_open=False, unit="", why=""):
    """The number at ``section.key`` of a scene's ``table`` (``default`` when absent; absent and
    :data:`REQUIRED`: refused), read by the one number reader (:class:`base.checks.Number`) with
    the key's range (``positive``: > 0, ``nonnegative``: >= 0, or ``lo``/``hi``; ``why`` the
    reason of the range)."""
    name = f"{section}.{key}"
    if key not in table:
        if default is REQUIRED:
            raise SceneError(f"missing scene key '{name}'")
        return default
    return key_range(name, positive=positive, nonnegative=nonnegative, integer=integer, lo=lo, hi=hi,
                     lo_open=lo_open, hi_open=hi_open, unit=unit, why=why).read(table[key], error=SceneError)


def key_range(name, *, positive=False, nonnegative=False, integer=False, lo=None, hi=None, lo_open=False,
              hi_open=False, unit="", why=""):
    """The :class:`base.checks.Number` of scene key ``name`` (dotted)."""
    if positive and lo is None:
        lo, lo_open = 0.0, True
    elif nonnegative and lo is None:
        lo = 0.0
    return Number(f"scene key '{name}'", lo, hi, lo_open, hi_open, integer, unit, why)


def key_choice(table, section, key, choices, default):
    """The value at ``section.key`` (``default`` when absent), one of ``choices``."""
    v = table.get(key, default)
    if isinstance(v, (dict, list)) or v not in choices:
        raise SceneError(f"scene key '{section}.{key}' must be one of {', '.join(map(repr, choices))} (got "
                         f"{shown(v)}){did_you_mean(v, choices) if isinstance(v, str) else ''}")
    return v


def key_numbers(table, section, key, **limits):
    """The list of finite numbers at ``section.key``, each read as :func:`key_number` reads one
    (``limits``: each number's range, as :func:`key_range` takes it), the message naming the
    element (``powder.hardening.tau0[2]``)."""
    v = table[key]
    if not isinstance(v, list) or not v:
        raise SceneError(f"scene key '{section}.{key}' must be a non-empty list of numbers (got {shown(v)})")
    rng = key_range(f"{section}.{key}", **limits)
    # a float within the range is itself (the reader's fast path); the message names the element
    return [float(x) if isinstance(x, float) and not rng.integer and rng.inside(x) else
            rng.read(x, f"scene key '{section}.{key}[{i}]'", SceneError) for i, x in enumerate(v)]
