"""Scenes: TOML files loaded once into an immutable, validated :class:`Scene` (SI units).

Sections and keys::

    [geometry]  rod_radius (>= 0, default 0), powder_radius (> rod_radius), shell_radius
                (>= powder_radius, default powder_radius = no shell); radii at most 1 km
    [powder]    name ("AM" | "alpha-AM"), optional theta0 override (1e-3 <= theta0 < 1), optional
                E_s, nu_s (FE elastic data). A custom powder gives rho_max, theta0 and a
                [powder.hardening] table: kind = "saturating" (tau0_max, Gamma_s, n),
                "table" (Gamma0 = [...], tau0 = [...]) or "compaction_curve" (rho = [...], p = [...]).
                A built-in powder with some of these keys starts from its own data (e.g.
                powder.hardening.n changes only n of its saturating law).
    [pulse]     shape ("sin2" default | "step" | "table" | "current"), amplitude (p_m > 0, at most
                1e12 Pa), period (T > 0); "sin2": cycles (whole number >= 1; default endless),
                decrement (in [1e-6, 1], default 1: each hump's envelope over the previous one's);
                "table": time = [...], pressure = [...] (SI) or file = "trace.csv" (relative to
                the scene file; units in its header), scale; "current": the same with
                current = [...] and field_per_ampere (H / I, 1/m). A trace's amplitude is its
                peak pressure, its period its first hump's duration (both optional).

(validated by :mod:`lumped.sections`). Any other section belongs to a layer above (the FE's
``[fem]``): the caller that knows it passes its :class:`Section` (name, keys, parse function) to
:func:`load_scene` / :func:`scene_from_dict`, which then validates it too (``scene.fem`` is what the
section's parse function returned); without one, the section is kept as plain data (the lumped model
ignores it). The scene remembers its sections, so :func:`with_overrides` validates again with the
same ones.

``--set section.key=value`` overrides (:func:`parse_overrides`). Bad input raises
:class:`SceneError` naming the key and what is allowed.
"""
import dataclasses
import difflib
import hashlib
import json
import os
import tomllib
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

from base.inputs import read_text

from .keys import SceneError, plain_data, unknown_key
from .powders import Powder
from .sections import (
    HARDENING_KEYS,
    SCENE_KEYS,
    Geometry,
    Pulse,
    check_period,
    inertial_time,
    parse_geometry,
    parse_powder,
    parse_pulse,
)

__all__ = ["SCENE_KEYS", "HARDENING_KEYS", "Geometry", "Pulse", "Scene", "SceneError", "Section",
           "apply_overrides", "load_scene", "parse_overrides", "read_toml", "scene_from_dict", "scene_keys",
           "with_overrides", "with_pulse", "with_section"]


class Section(NamedTuple):
    """A scene section that a layer above the lumped model validates (the FE's ``[fem]``):
    ``parse(table, pulse)`` turns the section's table (plain data; its keys already checked against
    ``keys``) into the object the scene holds as ``scene.<name>`` (a dataclass, or plain data), or
    raises :class:`SceneError` naming the key."""

    name: str
    keys: frozenset
    parse: Callable[[dict, "Pulse"], Any]


def _plain(value):
    """A parsed section as plain data: a dataclass's fields (``None`` left out), else itself."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {k: v for k, v in dataclasses.asdict(value).items() if v is not None}
    return value


@dataclass(frozen=True)
class Scene:
    """A validated scene (SI units); the sections beyond geometry, powder and pulse are attributes
    too (``scene.fem``), as their :class:`Section` parsed them (or plain data without one)."""

    geometry: Geometry
    powder: Powder
    pulse: Pulse
    others: tuple = ()  # ((name, parsed section), ...) of the other sections, in input order
    source: str | None = None  # file it came from (not part of the physics)
    raw: Mapping | None = dataclasses.field(default=None, compare=False, repr=False)  # the input as given
    sections: tuple = dataclasses.field(default=(), compare=False, repr=False)  # Sections it was read with

    def __getattr__(self, name):
        for key, value in self.__dict__.get("others", ()):
            if key == name:
                return value
        raise AttributeError(f"scene has no section '{name}'")

    def to_dict(self) -> dict:
        """The full resolved scene as plain data (round-trips through :func:`scene_from_dict`)."""
        powder = self.powder.to_dict()
        powder = {k: v for k, v in powder.items() if v is not None}
        out = {"geometry": dataclasses.asdict(self.geometry), "powder": powder, "pulse": self.pulse.to_dict()}
        out.update((name, _plain(value)) for name, value in self.others)
        return out

    def hash(self) -> str:
        """SHA-256 of the resolved scene (canonical JSON)."""
        return hashlib.sha256(json.dumps(self.to_dict(), sort_keys=True).encode()).hexdigest()

    @property
    def title(self) -> str:
        g = self.geometry
        shell = f", shell {g.shell_radius * 1e3:g} mm" if g.has_shell else ", no shell"
        return (f"{self.powder.name}: rod {g.rod_radius * 1e3:g} mm, powder {g.powder_radius * 1e3:g} mm"
                f"{shell}; {self.pulse.describe()}")


def scene_keys(sections: Iterable[Section] = ()) -> dict:
    """The keys of each section of a scene read with ``sections``: ``{section: keys}``."""
    return {**SCENE_KEYS, **{s.name: frozenset(s.keys) for s in sections}}


def _check_keys(raw, sections):
    """Every section a table, every key known; a section no :class:`Section` owns is refused when
    sections were given (their caller knows every section) or when its name is a near miss of a
    lumped section (``[pulses]``), else kept as plain data."""
    if not isinstance(raw, dict):
        raise SceneError("a scene must be a table of sections")
    keys = scene_keys(sections)
    if "" in raw or any(not str(s).strip() for s in raw):
        raise SceneError(f"a scene section name is empty (got {sorted(map(repr, raw))}); sections: "
                         f"{', '.join(sorted(keys))}")
    for section, body in raw.items():
        if section not in keys and (sections or difflib.get_close_matches(section, SCENE_KEYS, n=1)
                                    or hasattr(Scene, section) or section in Scene.__dataclass_fields__):
            raise unknown_key(section, set(keys))
        if not isinstance(body, dict):
            raise SceneError(f"scene section '{section}' must be a table")
        for key in body if section in keys else ():
            if key not in keys[section]:
                raise unknown_key(f"{section}.{key}", keys[section])
    for section in SCENE_KEYS:
        if section not in raw:
            raise SceneError(f"missing scene section '[{section}]'")


def scene_from_dict(raw: Mapping, source: str | None = None, sections: Iterable[Section] = ()) -> Scene:
    """Validate plain data (as read from TOML) into a :class:`Scene`.

    Parameters
    ----------
    raw : Mapping
        The scene's sections as TOML gives them, SI units: ``geometry``, ``powder``, ``pulse`` and
        any other (docs/scenes.md).
    source : str, optional
        The scene file's path: a trace's ``pulse.file`` is relative to its directory (else to the
        current one).
    sections : iterable of Section
        The :class:`Section` of each section beyond geometry, powder and pulse that the caller
        validates (the FE's ``[fem]``: :func:`fem.scene_from_dict`).

    Returns
    -------
    Scene
        The validated, immutable scene; a bad key or value raises :class:`lumped.keys.SceneError`
        (an ``InputError``) naming it.

    Examples
    --------
    >>> import lumped
    >>> scene = lumped.scene_from_dict({
    ...     "geometry": {"rod_radius": 1e-3, "powder_radius": 10e-3, "shell_radius": 11e-3},
    ...     "powder": {"name": "AM"},
    ...     "pulse": {"amplitude": 0.5e9, "period": 29e-6, "shape": "sin2"}})
    >>> scene.title
    'AM: rod 1 mm, powder 10 mm, shell 11 mm; p_m 0.5 GPa, T 29 us'
    >>> round(lumped.solve(scene).rho_end, 1)   # kg/m^3: the default scene's
    2908.2
    """
    sections = tuple(sections)
    for s in sections:
        if s.name in SCENE_KEYS or hasattr(Scene, s.name) or s.name in Scene.__dataclass_fields__:
            raise ValueError(f"a Section cannot be named '{s.name}' (a name of the Scene itself)")
    raw = plain_data(raw)  # a TOML date or time anywhere: refused naming its key
    _check_keys(raw, sections)
    pulse = parse_pulse(raw["pulse"], None if source is None else Path(source).parent)
    geometry, powder = parse_geometry(raw["geometry"]), parse_powder(raw["powder"])
    if pulse.shape != "step":  # the three sections together: the period against the motion's time scale
        check_period(pulse.period, inertial_time(geometry.powder_radius, powder.rho0, pulse.amplitude),
                     "scene key 'pulse.period'", train=pulse.shape == "sin2")
    owners = {s.name: s for s in sections}
    others = [(name, owners[name].parse(body, pulse) if name in owners else body)
              for name, body in raw.items() if name not in SCENE_KEYS]
    others += [(s.name, s.parse({}, pulse)) for s in sections if s.name not in raw]
    return Scene(geometry, powder, pulse, tuple(others), source, raw, sections)


def parse_overrides(items):
    """``["section.key=value", ...]`` -> ``{"section.key": value}``; values are read as TOML
    (numbers, strings, lists) and as plain strings when they are not valid TOML."""
    out = {}
    for item in items:
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or "." not in key:
            raise SceneError(f"--set expects section.key=value (got {item!r})")
        if any(not part.strip() for part in key.split(".")):
            raise SceneError(f"--set expects section.key=value with no empty name in 'section.key' "
                             f"(got {item!r})")
        try:
            value = tomllib.loads(f"v = {text.strip()}")["v"]
        except tomllib.TOMLDecodeError:
            value = text.strip()
        out[key] = value
    return out


def apply_overrides(raw, overrides):
    """A copy of the raw scene dict with ``{"section.key": value}`` set (nested keys allowed)."""
    raw = plain_data(raw)
    for dotted, value in overrides.items():
        parts = dotted.split(".")
        node = raw
        for part in parts[:-1]:
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise SceneError(f"cannot set '{dotted}': '{part}' is not a table")
        node[parts[-1]] = plain_data(value, dotted)
    return raw


def read_toml(path):
    """The tables of the TOML file ``path`` (a bounded read: :func:`base.inputs.read_text`), a
    relative ``pulse.file`` made absolute against the file's directory (a trace is relative to the
    scene file that names it, also when the scene is merged into data validated elsewhere: a sweep
    spec's base scene, a study's scene)."""
    path = Path(path)
    text = read_text(path, "scene file", SceneError)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise SceneError(f"scene file '{path}' is not valid TOML: {err}") from None
    pulse = data.get("pulse")
    if isinstance(pulse, dict) and isinstance(pulse.get("file"), str) and pulse["file"] \
            and not Path(pulse["file"]).is_absolute():
        pulse["file"] = str((path.parent / pulse["file"]).absolute())
    return data


def load_scene(path: str | os.PathLike, overrides: Mapping | None = None,
               sections: Iterable[Section] = ()) -> Scene:
    """Read, override and validate a scene file.

    Parameters
    ----------
    path : str or os.PathLike
        A TOML scene file (docs/scenes.md), SI units.
    overrides : Mapping, optional
        ``{"section.key": value}`` set before validation (as ``--set section.key=value``).
    sections : iterable of Section
        As :func:`scene_from_dict`.

    Returns
    -------
    Scene
        The validated, immutable scene (:func:`scene_from_dict`).

    Examples
    --------
    >>> import lumped
    >>> scene = lumped.load_scene("scenes/default.toml", {"pulse.period": 21e-6})
    >>> scene.pulse.amplitude, scene.pulse.period, scene.powder.name
    (500000000.0, 2.1e-05, 'AM')
    """
    raw = apply_overrides(read_toml(path), overrides or {})
    return scene_from_dict(raw, source=str(path), sections=sections)


def with_section(scene: Scene, name: str, **changes) -> Scene:
    """``scene`` with fields of its parsed section ``name`` (a dataclass, as its :class:`Section`
    parsed it, e.g. the FE's ``[fem]``) changed: ``dataclasses.replace``, then validated again by the
    section's parse function (once; the other sections are kept as they are), and the scene's input
    (``raw``, what :func:`with_overrides` starts from) changed alike. The same scene as
    ``with_overrides(scene, {"name.key": value, ...})``, without a round trip through plain data."""
    section = next((s for s in scene.sections if s.name == name), None)
    if section is None or not dataclasses.is_dataclass(getattr(scene, name, None)):
        raise ValueError(f"with_section: '{name}' is not a parsed section of the scene")
    value = section.parse(_plain(dataclasses.replace(getattr(scene, name), **changes)), scene.pulse)
    base = scene.raw if scene.raw is not None else scene.to_dict()
    raw = plain_data({**base, name: {**base.get(name, {}), **changes}})
    others = tuple((n, value if n == name else v) for n, v in scene.others)
    return dataclasses.replace(scene, others=others, raw=raw)


def with_pulse(scene: Scene, p_m: float | None = None, T: float | None = None) -> Scene:
    """``scene`` at the pulse amplitude ``p_m`` (Pa) and period ``T`` (s), each unchanged when
    None: :func:`with_overrides` of ``pulse.amplitude`` and ``pulse.period``, and for a trace given
    with a ``scale`` the amplitude (its peak pressure) in place of the scale (a trace takes one of
    the two)."""
    base = scene.raw if scene.raw is not None else scene.to_dict()
    over = {}
    if p_m is not None:
        over["pulse.amplitude"] = float(p_m)
        if "scale" in base.get("pulse", {}):
            base = {**base, "pulse": {k: v for k, v in base["pulse"].items() if k != "scale"}}
    if T is not None:
        over["pulse.period"] = float(T)
    return scene_from_dict(apply_overrides(base, over), source=scene.source, sections=scene.sections)


def with_overrides(scene: Scene, overrides: Mapping) -> Scene:
    """A new validated scene: ``scene``'s input with ``{"section.key": value}`` set.

    Parameters
    ----------
    scene : Scene
        The scene to start from (it is not changed: scenes are immutable).
    overrides : Mapping
        ``{"section.key": value}``, SI units; ``powder.name`` selects another built-in powder rather
        than renaming this one.

    Returns
    -------
    Scene
        The new scene, validated with the sections ``scene`` was read with.

    Examples
    --------
    >>> import lumped
    >>> scene = lumped.load_scene("scenes/default.toml")
    >>> hard = lumped.with_overrides(scene, {"pulse.amplitude": 2e9})   # above the threshold
    >>> lumped.solve(hard).ended_by, scene.pulse.amplitude
    ('zero_porosity', 500000000.0)
    """
    base = scene.raw if scene.raw is not None else scene.to_dict()
    return scene_from_dict(apply_overrides(base, overrides), source=scene.source, sections=scene.sections)
