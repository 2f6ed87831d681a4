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
that unit; the table is :mod:`base.units`). An axis may not give a value twice (compared in SI).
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
import os
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from base.checks import did_you_mean
from base.inputs import read_text
from fem.settings import scene_from_dict
from lumped.keys import SceneError, plain_data
from lumped.scene import Scene, apply_overrides, read_toml

from .axes import (
    FORMS,
    MAX_CASES,
    SpecError,
    axis_values,
    check_scene_keys,
    flatten_axes,
    scene_key_known,
    unknown_key_message,
)

__all__ = ["FORMS", "MAX_CASES", "TOP_KEYS", "Axis", "Case", "SpecError", "SweepSpec", "case_key",
           "load_spec", "scene_key_known", "spec_from_dict"]


TOP_KEYS = ("description", "base", "model", "scene", "axes")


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
    scene: "Scene | None" = None  # validated lumped.scene.Scene, or None if invalid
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


def spec_from_dict(data, path="<spec>", base_dir=".", max_cases=MAX_CASES):
    where = f"spec '{path}'"
    if not isinstance(data, dict):
        raise SpecError(f"{where}: a spec must be a table")
    try:
        data = plain_data(data, what="spec key")  # a TOML date or time anywhere: refused naming its key
    except SceneError as err:
        raise SpecError(f"{where}: {err}") from None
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
        check_scene_keys(f"{where}: base scene '{base_path}'", base)
    if "scene" in data:
        check_scene_keys(f"{where}: [scene]", data["scene"])
        base = _merge(base, data["scene"])
    if "base" not in data and "scene" not in data:
        raise SpecError(f"{where}: no scene: give 'base' (a scene file) and/or a [scene] table")
    axes_table = data.get("axes", {})
    if not isinstance(axes_table, dict):
        raise SpecError(f"{where}: 'axes' must be a table of scene keys")
    axes, seen = [], set()
    for key, form in flatten_axes(where, axes_table):
        if key in seen:
            raise SpecError(f"{where}: axis '{key}' is given twice")
        seen.add(key)
        axes.append(Axis(key, axis_values(where, key, form, max_cases)))
    model = data.get("model")
    if model is not None and not isinstance(model, str):
        raise SpecError(f"{where}: 'model' must be a string (got {model!r})")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise SpecError(f"{where}: 'description' must be a string")
    return SweepSpec(str(path), base, tuple(axes), model, description)


def load_spec(path: str | os.PathLike, overrides: Mapping | None = None,
              max_cases: float = MAX_CASES) -> "SweepSpec":
    r"""Read a spec file (docs/sweeps.md, "Spec format"): a base scene and axes, or a list of cases.

    Parameters
    ----------
    path : str or os.PathLike
        The spec, TOML; its ``base`` scene is relative to the spec's directory.
    overrides : Mapping, optional
        ``{"section.key": value}`` (from ``--set``) change the base scene.
    max_cases : float
        An axis grid of more than this many cases is refused (``SpecError``) before it is built.

    Returns
    -------
    SweepSpec
        ``n_cases``, the cases (``cases()``), the base scene, the axes.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from comparisons.sweeps import load_spec
    >>> with tempfile.TemporaryDirectory() as d:
    ...     path = pathlib.Path(d) / "sweep.toml"
    ...     _ = path.write_text("\n".join([
    ...         f'base = "{pathlib.Path("scenes/default.toml").resolve()}"', 'model = "lumped"', "[axes]",
    ...         '"pulse.amplitude" = {linspace = [0.2, 1.0, 3], unit = "GPa"}']))
    ...     spec = load_spec(path)
    >>> spec.n_cases
    3
    """
    path = Path(path)
    if not path.exists():
        raise SpecError(f"spec file '{path}' not found")
    try:
        data = tomllib.loads(read_text(path, "spec file", SpecError))
    except tomllib.TOMLDecodeError as err:
        raise SpecError(f"spec file '{path}' is not valid TOML: {err}") from None
    spec = spec_from_dict(data, str(path), path.parent, max_cases)
    if overrides:
        for key in overrides:
            if not scene_key_known(key):
                raise SpecError(unknown_key_message("--set", key))
            for axis in spec.axes:
                if key == axis.key or axis.key.startswith(key + ".") or key.startswith(axis.key + "."):
                    raise SpecError(f"--set {key}: '{axis.key}' is an axis of spec '{path}' (each case sets "
                                    f"it); change the axis in the spec, or drop the --set")
        spec = SweepSpec(spec.path, apply_overrides(spec.base, overrides), spec.axes, spec.model,
                         spec.description)
    return spec
