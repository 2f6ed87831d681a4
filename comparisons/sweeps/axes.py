"""The axes of a sweep spec (:mod:`comparisons.sweeps.spec`): the scene keys they may name (those of
an FE scene, :data:`fem.settings.SCENE_KEYS`, and ``powder.hardening.*``), their forms
(``linspace``, ``logspace``, ``values`` or a plain list, with an optional ``unit``) and the checks
of their values; bad input raises :class:`SpecError` naming the spec and the key.
"""
import json

import numpy as np

from base import units
from base.checks import did_you_mean, number
from base.errors import InputError
from fem.settings import SCENE_KEYS
from lumped.keys import SceneError, plain_data
from lumped.scene import HARDENING_KEYS


class SpecError(InputError):
    """Invalid sweep spec; the message names the spec file and the key."""


FORMS = ("linspace", "logspace", "values")
#: Most cases a sweep may have unless ``--max-cases`` raises it (each case is a stored row of ~1-2 kB)
MAX_CASES = 1_000_000

_HARDENING_ALL = set().union(*HARDENING_KEYS.values())


def _clean(v):
    """Round a generated float to 15 significant digits (1e-06, not 1.0000000000000002e-06)."""
    return float(f"{v:.15g}")


def scene_key_known(key):
    parts = key.split(".")
    if len(parts) == 2:
        return parts[0] in SCENE_KEYS and parts[1] in SCENE_KEYS[parts[0]]
    return len(parts) == 3 and parts[:2] == ["powder", "hardening"] and parts[2] in _HARDENING_ALL


def unknown_key_message(where, key):
    allowed = sorted(f"{s}.{k}" for s, ks in SCENE_KEYS.items() for k in ks)
    allowed += sorted(f"powder.hardening.{k}" for k in _HARDENING_ALL)
    return f"{where}: unknown scene key '{key}'{did_you_mean(key, allowed)}; allowed: {', '.join(allowed)}"


def check_scene_keys(where, raw):
    if not isinstance(raw, dict):
        raise SpecError(f"{where}: a scene must be a table of sections")
    for section, body in raw.items():
        if section not in SCENE_KEYS:
            raise SpecError(unknown_key_message(where, section))
        if not isinstance(body, dict):
            raise SpecError(f"{where}: scene section '{section}' must be a table")
        for key, value in body.items():
            if not scene_key_known(f"{section}.{key}"):
                raise SpecError(unknown_key_message(where, f"{section}.{key}"))
            if section == "powder" and key == "hardening" and isinstance(value, dict):
                for hk in value:
                    if not scene_key_known(f"powder.hardening.{hk}"):
                        raise SpecError(unknown_key_message(where, f"powder.hardening.{hk}"))


def _number(where, v, what):
    return number(v, f"{where}: {what}", error=SpecError)


def axis_values(where, key, form, max_cases=MAX_CASES):
    """Values of one axis (SI) from its written form (refusing a grid of more than ``max_cases``
    values before it is allocated)."""
    if isinstance(form, list):
        form = {"values": form}
    if not isinstance(form, dict):
        raise SpecError(f"{where}: axis '{key}' must be a list or a table with one of "
                        f"{', '.join(FORMS)} (got {form!r})")
    kinds = [k for k in form if k in FORMS]
    extra = [k for k in form if k not in FORMS and k != "unit"]
    if len(kinds) != 1 or extra:
        got = ", ".join(form) or "nothing"
        raise SpecError(f"{where}: axis '{key}' needs exactly one of {', '.join(FORMS)} "
                        f"and optionally unit (got {got})")
    kind = kinds[0]
    factor = 1.0
    if "unit" in form:
        unit, dim = form["unit"], units.DIMENSION.get(key)
        if dim is None:
            raise SpecError(f"{where}: axis '{key}' takes no unit (it is dimensionless or not a number; "
                            f"give SI values); got unit {unit!r}")
        try:
            factor = units.factor(unit, dim)
        except ValueError as err:
            raise SpecError(f"{where}: axis '{key}': {err}") from None
    return _check_distinct(where, key, _form_values(where, key, kind, form[kind], factor, max_cases))


def _check_values(where, key, values):
    """Refuse an axis value that cannot be a case's key: a TOML date or time (or any value no scene
    key holds), a number that is not finite (NaN, infinity) or beyond double precision; a value
    that is a number but out of its key's range is a case, recorded as failed with the scene's
    message."""
    for i, v in enumerate(values):
        try:
            plain_data(v, f"{key}[{i}]")
        except SceneError as err:
            raise SpecError(f"{where}: axis '{key}' value {i + 1}: {err}") from None
        for x in _numbers_in(v):
            try:
                number(x, f"{where}: axis '{key}' value {i + 1}", error=SpecError)
            except SpecError as err:
                raise SpecError(f"{err} (an axis value is a case's key: it must be a finite number, a "
                                f"string, a boolean, a list or a table)") from None
    return values


def _numbers_in(v):
    """The numbers in a plain value (a list's, a table's)."""
    if isinstance(v, dict):
        return [x for w in v.values() for x in _numbers_in(w)]
    if isinstance(v, list):
        return [x for w in v for x in _numbers_in(w)]
    return [v] if isinstance(v, (int, float)) and not isinstance(v, bool) else []


def _check_distinct(where, key, values):
    """Refuse an axis that gives one value twice (it would be one case counted twice)."""
    _check_values(where, key, values)
    first = {}
    for i, v in enumerate(values):
        number_ = isinstance(v, (int, float)) and not isinstance(v, bool)
        ident = float(v) if number_ else json.dumps(v, sort_keys=True)
        if ident in first:
            raise SpecError(f"{where}: axis '{key}' gives the value {v!r} twice (positions "
                            f"{first[ident] + 1} and {i + 1}); give each value once")
        first[ident] = i
    return values


def _form_values(where, key, kind, arg, factor, max_cases):
    if kind == "values":
        if not isinstance(arg, list) or not arg:
            raise SpecError(f"{where}: axis '{key}': values must be a non-empty list (got {arg!r})")
        if factor != 1.0:
            return tuple(_clean(_number(where, v, f"axis '{key}' value") * factor) for v in arg)
        return tuple(arg)
    if (not isinstance(arg, list) or len(arg) != 3 or isinstance(arg[2], bool)
            or not isinstance(arg[2], (int, float)) or not float(arg[2]).is_integer() or arg[2] < 1):
        raise SpecError(f"{where}: axis '{key}': {kind} needs [start, stop, count] with count a whole "
                        f"number >= 1 (got {arg!r})")
    start = _number(where, arg[0], f"axis '{key}' {kind} start")
    stop = _number(where, arg[1], f"axis '{key}' {kind} stop")
    n = int(arg[2])
    if n > max_cases:
        raise SpecError(f"{where}: axis '{key}': {kind} of {n:,} values, more than the limit of "
                        f"{max_cases:,} cases; thin the axis or raise the limit with --max-cases")
    with np.errstate(over="ignore"):
        grid = np.linspace(start, stop, n) if kind == "linspace" else np.logspace(start, stop, n)
    if not np.all(np.isfinite(grid)):
        raise SpecError(f"{where}: axis '{key}': {kind} {arg!r} overflows")
    return tuple(_clean(float(v) * factor) for v in grid)


def flatten_axes(where, table, prefix=""):
    """[axes] entries as (dotted key, form); nested tables ([axes.pulse]) are flattened."""
    out = []
    for k, v in table.items():
        key = f"{prefix}{k}"
        nested = (isinstance(v, dict) and key in (*SCENE_KEYS, "powder.hardening")
                  and not any(f in v for f in (*FORMS, "unit")))
        if nested:
            out += flatten_axes(where, v, key + ".")
            continue
        if not scene_key_known(key):
            raise SpecError(unknown_key_message(f"{where}: axis", key))
        out.append((key, v))
    return out
