"""The scene-key validators, one definition for scenes (:mod:`lumped.scene` and the sections that the
layers above validate, e.g. the FE's ``[fem]``): :class:`SceneError` and the key checks with their
messages, on :mod:`base.checks` (the "did you mean" hint, the number check)."""
import math

from base.checks import did_you_mean, number
from base.errors import InputError


class SceneError(InputError):
    """Invalid scene input; the message names the key and what is allowed."""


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
