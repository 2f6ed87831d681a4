"""Sweep specs: a base scene and axes over scene keys; the product of the axes is the set of cases.

A spec is a TOML file::

    description = "Fig. 2: rho_end(p_m), AM, T = 29 us"   # optional, free text
    base = "../default.toml"      # optional: scene file, relative to this spec
    model = "lumped"              # optional: default for --model

    [scene.pulse]                 # optional inline scene, merged over `base` (SI units)
    period = 29e-6

    [axes]                        # dotted scene keys (quote them, or nest: [axes.pulse])
    "pulse.amplitude" = {linspace = [0.1, 2.0, 20], unit = "GPa"}  # start, stop, count
    "pulse.period" = {logspace = [-6, -4, 21]}                      # 10^-6 .. 10^-4 s
    "geometry.rod_radius" = [0.0, 1e-3, 2e-3]                       # a plain list (SI)
    "powder.name" = {values = ["AM", "alpha-AM"]}                   # `values` (+ optional unit)

``unit`` converts the written numbers to SI (for ``logspace`` the exponents are of the value in
that unit; the table is :mod:`lumped.units`). An axis may not give a value twice (compared in SI).
Cases whose combination is not a valid scene are still cases: they are recorded as failed with the
scene's message, not refused here. Everything wrong with the spec itself raises
:class:`SpecError` with a message naming the spec and the key. The cases are counted from the
axes (:attr:`SweepSpec.n_cases`, checked against a limit by :meth:`SweepSpec.check_size`) and
built one at a time (:meth:`SweepSpec.iter_cases`).
"""
import functools
import hashlib
import itertools
import json
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fem.settings import SCENE_KEYS, scene_from_dict
from lumped import units
from lumped.keys import SceneError, did_you_mean, number
from lumped.scene import HARDENING_KEYS, apply_overrides, read_toml


class SpecError(ValueError):
    """Invalid sweep spec; the message names the spec file and the key."""


TOP_KEYS = ("description", "base", "model", "scene", "axes")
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


def _unknown_key(where, key):
    allowed = sorted(f"{s}.{k}" for s, ks in SCENE_KEYS.items() for k in ks)
    allowed += sorted(f"powder.hardening.{k}" for k in _HARDENING_ALL)
    return f"{where}: unknown scene key '{key}'{did_you_mean(key, allowed)}; allowed: {', '.join(allowed)}"


@dataclass(frozen=True)
class Axis:
    key: str
    values: tuple


@dataclass(frozen=True)
class Case:
    index: int  # position in the product (axes in spec order, last axis fastest)
    axes: dict  # {"section.key": value} for this case, SI
    key: str  # canonical JSON of `axes` (sorted keys): the case's identity within a sweep
    raw: dict  # the scene data (base + inline + axes) before validation
    scene: object = None  # validated lumped.scene.Scene, or None if invalid
    error: str | None = None  # the SceneError message if invalid

    @functools.cached_property
    def scene_hash(self):
        """Scene.hash() of the resolved scene; for an invalid one ``raw-`` + hash of the raw data."""
        if self.scene is not None:
            return self.scene.hash()
        return "raw-" + hashlib.sha256(json.dumps(self.raw, sort_keys=True).encode()).hexdigest()

    @property
    def inputs(self):
        """What the store keeps as the case's inputs: its axis values and its full scene."""
        return {"axes": self.axes, "scene": self.scene.to_dict() if self.scene is not None else self.raw}


def case_key(axes):
    return json.dumps(axes, sort_keys=True, separators=(",", ":"))


@dataclass(frozen=True)
class SweepSpec:
    path: str
    base: dict  # raw scene data: base file merged with the inline [scene]
    axes: tuple  # of Axis
    model: str | None = None
    description: str = ""

    @property
    def n_cases(self):
        """The number of cases, from the axes alone (nothing is built)."""
        return math.prod(len(a.values) for a in self.axes)

    @property
    def shape(self):
        return " x ".join(str(len(a.values)) for a in self.axes) or "1"

    def check_size(self, max_cases=MAX_CASES):
        """Refuse a sweep of more than ``max_cases`` cases before building any."""
        if self.n_cases > max_cases:
            raise SpecError(f"spec '{self.path}' has {self.n_cases:,} cases ({self.shape}), more than the "
                            f"limit of {max_cases:,}; thin the axes or raise the limit with --max-cases")

    def case(self, index, combo):
        axes = {a.key: v for a, v in zip(self.axes, combo, strict=True)}
        raw = apply_overrides(self.base, axes)
        try:
            scene, error = scene_from_dict(raw, source=self.path), None
        except SceneError as err:
            scene, error = None, str(err)
        return Case(index, axes, case_key(axes), raw, scene, error)

    def iter_cases(self, inner=()):
        """The cases one at a time (constant memory), validated (an invalid scene gives a case with
        ``error``). In spec order (last axis fastest), or with the axes named in ``inner`` varying
        fastest (so that cases differing only in those keys come together); ``Case.index`` is the
        position in spec order either way."""
        n = len(self.axes)
        strides = [math.prod(len(a.values) for a in self.axes[i + 1:]) for i in range(n)]
        order = [i for i in range(n) if self.axes[i].key not in inner] + [
            i for i in range(n) if self.axes[i].key in inner]
        for pos in itertools.product(*(range(len(self.axes[i].values)) for i in order)):
            at = dict(zip(order, pos, strict=True))
            yield self.case(sum(at[i] * strides[i] for i in range(n)),
                            tuple(self.axes[i].values[at[i]] for i in range(n)))

    def cases(self):
        """Every case of the product as a list, in spec order (small sweeps; see :meth:`iter_cases`)."""
        return list(self.iter_cases())


def _merge(a, b):
    """Deep merge of TOML tables: ``b`` over ``a``."""
    out = dict(a)
    for k, v in b.items():
        out[k] = _merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def _check_scene_keys(where, raw):
    if not isinstance(raw, dict):
        raise SpecError(f"{where}: a scene must be a table of sections")
    for section, body in raw.items():
        if section not in SCENE_KEYS:
            raise SpecError(_unknown_key(where, section))
        if not isinstance(body, dict):
            raise SpecError(f"{where}: scene section '{section}' must be a table")
        for key, value in body.items():
            if not scene_key_known(f"{section}.{key}"):
                raise SpecError(_unknown_key(where, f"{section}.{key}"))
            if section == "powder" and key == "hardening" and isinstance(value, dict):
                for hk in value:
                    if not scene_key_known(f"powder.hardening.{hk}"):
                        raise SpecError(_unknown_key(where, f"powder.hardening.{hk}"))


def _number(where, v, what):
    return number(v, f"{where}: {what}", error=SpecError)


def _axis_values(where, key, form, max_cases=MAX_CASES):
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


def _check_distinct(where, key, values):
    """Refuse an axis that gives one value twice (it would be one case counted twice)."""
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


def _flatten_axes(where, table, prefix=""):
    """[axes] entries as (dotted key, form); nested tables ([axes.pulse]) are flattened."""
    out = []
    for k, v in table.items():
        key = f"{prefix}{k}"
        nested = (isinstance(v, dict) and key in (*SCENE_KEYS, "powder.hardening")
                  and not any(f in v for f in (*FORMS, "unit")))
        if nested:
            out += _flatten_axes(where, v, key + ".")
            continue
        if not scene_key_known(key):
            raise SpecError(_unknown_key(f"{where}: axis", key))
        out.append((key, v))
    return out


def spec_from_dict(data, path="<spec>", base_dir=".", max_cases=MAX_CASES):
    where = f"spec '{path}'"
    for k in data:
        if k not in TOP_KEYS:
            raise SpecError(f"{where}: unknown key '{k}'{did_you_mean(k, TOP_KEYS)}; "
                            f"allowed: {', '.join(TOP_KEYS)}")
    base = {}
    if "base" in data:
        if not isinstance(data["base"], str):
            raise SpecError(f"{where}: 'base' must be the path of a scene file (got {data['base']!r})")
        base_path = Path(base_dir) / data["base"]
        if not base_path.is_file():
            raise SpecError(f"{where}: base scene file '{base_path}' not found")
        try:
            base = read_toml(base_path)
        except SceneError as err:
            raise SpecError(f"{where}: {err}") from None
        _check_scene_keys(f"{where}: base scene '{base_path}'", base)
    if "scene" in data:
        _check_scene_keys(f"{where}: [scene]", data["scene"])
        base = _merge(base, data["scene"])
    if "base" not in data and "scene" not in data:
        raise SpecError(f"{where}: no scene: give 'base' (a scene file) and/or a [scene] table")
    axes_table = data.get("axes", {})
    if not isinstance(axes_table, dict):
        raise SpecError(f"{where}: 'axes' must be a table of scene keys")
    axes, seen = [], set()
    for key, form in _flatten_axes(where, axes_table):
        if key in seen:
            raise SpecError(f"{where}: axis '{key}' is given twice")
        seen.add(key)
        axes.append(Axis(key, _axis_values(where, key, form, max_cases)))
    model = data.get("model")
    if model is not None and not isinstance(model, str):
        raise SpecError(f"{where}: 'model' must be a string (got {model!r})")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise SpecError(f"{where}: 'description' must be a string")
    return SweepSpec(str(path), base, tuple(axes), model, description)


def load_spec(path, overrides=None, max_cases=MAX_CASES):
    """Read a spec file; ``overrides`` ({"section.key": value}, from --set) change the base scene.
    An axis grid of more than ``max_cases`` values is refused before it is built."""
    path = Path(path)
    if not path.is_file():
        raise SpecError(f"spec file '{path}' not found")
    try:
        data = tomllib.loads(path.read_text())
    except (OSError, UnicodeDecodeError) as err:
        raise SpecError(f"cannot read spec file '{path}': {err}") from None
    except tomllib.TOMLDecodeError as err:
        raise SpecError(f"spec file '{path}' is not valid TOML: {err}") from None
    spec = spec_from_dict(data, str(path), path.parent, max_cases)
    if overrides:
        for key in overrides:
            if not scene_key_known(key):
                raise SpecError(_unknown_key("--set", key))
            for axis in spec.axes:
                if key == axis.key or axis.key.startswith(key + ".") or key.startswith(axis.key + "."):
                    raise SpecError(f"--set {key}: '{axis.key}' is an axis of spec '{path}' (each case sets "
                                    f"it); change the axis in the spec, or drop the --set")
        spec = SweepSpec(spec.path, apply_overrides(spec.base, overrides), spec.axes, spec.model,
                         spec.description)
    return spec
