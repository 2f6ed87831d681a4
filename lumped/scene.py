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
    [pulse]     amplitude (> 0), period (> 0), shape ("sin2" default | "step"),
                cycles (whole number >= 1; default endless; not with "step")
    [fem]       settings of the FE model: the FE validates its own section (fem.settings)

``--set section.key=value`` overrides (:func:`parse_overrides`). Bad input raises
:class:`SceneError` naming the key and what is allowed.
"""
import dataclasses
import hashlib
import json
import math
import tomllib
from collections.abc import Set
from dataclasses import dataclass
from pathlib import Path

from .cliutil import InputError
from .hardening import hardening_from_dict
from .keys import did_you_mean, number
from .powders import POWDERS, Powder
from .pulse import SHAPES


class SceneError(InputError):
    """Invalid scene input; the message names the key and what is allowed."""


@dataclass(frozen=True)
class Geometry:
    rod_radius: float  # r_m, m
    powder_radius: float  # R0, m
    shell_radius: float  # R_c0, m

    @property
    def has_rod(self):
        return self.rod_radius > 0.0

    @property
    def has_shell(self):
        return self.shell_radius > self.powder_radius


@dataclass(frozen=True)
class Pulse:
    amplitude: float  # p_m, Pa
    period: float  # T, s
    shape: str = "sin2"
    cycles: int | None = None  # None: endless (the paper's periodic signal)

    @property
    def shape_code(self):
        return SHAPES[self.shape]

    @property
    def n_cycles(self):
        """``cycles`` as a float, ``inf`` for an endless train (compiled code's form)."""
        return math.inf if self.cycles is None else float(self.cycles)


@dataclass(frozen=True)
class Scene:
    geometry: Geometry
    powder: Powder
    pulse: Pulse
    fem: object = None  # the [fem] section, parsed by the FE (fem.settings.FemSettings)
    source: str | None = None  # file it came from (not part of the physics)
    raw: dict | None = dataclasses.field(default=None, compare=False, repr=False)  # the input as given

    def to_dict(self):
        """The full resolved scene as plain data (round-trips through :func:`scene_from_dict`)."""
        powder = self.powder.to_dict()
        powder = {k: v for k, v in powder.items() if v is not None}
        pulse = {k: v for k, v in dataclasses.asdict(self.pulse).items() if v is not None}
        fem = {k: v for k, v in dataclasses.asdict(self.fem).items() if v is not None} if self.fem else {}
        return {"geometry": dataclasses.asdict(self.geometry), "powder": powder, "pulse": pulse, "fem": fem}

    def hash(self):
        """SHA-256 of the resolved scene (canonical JSON)."""
        return hashlib.sha256(json.dumps(self.to_dict(), sort_keys=True).encode()).hexdigest()

    @property
    def title(self):
        g, p = self.geometry, self.pulse
        shell = f", shell {g.shell_radius * 1e3:g} mm" if g.has_shell else ", no shell"
        pulse = f"step {p.amplitude / 2e9:g} GPa" if p.shape == "step" else (
            f"p_m {p.amplitude / 1e9:g} GPa, T {p.period * 1e6:g} us"
            + ("" if p.cycles is None else f", {p.cycles} cycle(s)"))
        return (f"{self.powder.name}: rod {g.rod_radius * 1e3:g} mm, powder {g.powder_radius * 1e3:g} mm"
                f"{shell}; {pulse}")


# ---------------------------------------------------------------------------------------------
# validation
#: The keys of each scene section (public: sweeps check their axes against it).
SCENE_KEYS = {
    "geometry": {"rod_radius", "powder_radius", "shell_radius"},
    "powder": {"name", "theta0", "rho_max", "hardening", "E_s", "nu_s"},
    "pulse": {"amplitude", "period", "shape", "cycles"},
    "fem": None,  # the FE's own keys (fem.settings.KEYS), looked up when first asked
}


class _FemKeys(Set):
    """The keys of the ``[fem]`` section, as the FE defines them (:data:`fem.settings.KEYS`)."""

    def _keys(self):
        from fem.settings import KEYS

        return KEYS

    def __contains__(self, key):
        return key in self._keys()

    def __iter__(self):
        return iter(sorted(self._keys()))

    def __len__(self):
        return len(self._keys())


SCENE_KEYS["fem"] = _FemKeys()
#: The keys of a ``[powder.hardening]`` table, by kind.
HARDENING_KEYS = {
    "saturating": {"kind", "tau0_max", "Gamma_s", "n"},
    "table": {"kind", "Gamma0", "tau0"},
    "compaction_curve": {"kind", "rho", "p"},
}


def _unknown(key, allowed):
    return SceneError(f"unknown scene key '{key}'{did_you_mean(key.split('.')[-1], allowed)}; "
                      f"allowed: {', '.join(sorted(allowed))}")


def _number(d, section, key, default=None, *, positive=False, nonnegative=False, integer=False):
    name = f"{section}.{key}"
    if key not in d:
        if default is _REQUIRED:
            raise SceneError(f"missing scene key '{name}'")
        return default
    return number(d[key], f"scene key '{name}'", positive=positive, nonnegative=nonnegative, integer=integer,
                  error=SceneError)


_REQUIRED = object()


def _choice(d, section, key, choices, default):
    v = d.get(key, default)
    if v not in choices:
        raise SceneError(f"scene key '{section}.{key}' must be one of {', '.join(map(repr, choices))} (got "
                         f"{v!r})")
    return v


#: Largest radius a scene may give (m): far beyond any press, and far from overflow of R^2.
RADIUS_MAX = 1e3
#: Smallest loose porosity: the lumped model hands over to eq. (10) at theta = 1e-4.
THETA0_MIN = 1e-3


def _geometry(d):
    r_m = _number(d, "geometry", "rod_radius", 0.0, nonnegative=True)
    R0 = _number(d, "geometry", "powder_radius", _REQUIRED, positive=True)
    R_c0 = _number(d, "geometry", "shell_radius", R0, positive=True)
    for key, value in (("rod_radius", r_m), ("powder_radius", R0), ("shell_radius", R_c0)):
        if value > RADIUS_MAX:
            raise SceneError(f"scene key 'geometry.{key}' must be at most {RADIUS_MAX:g} m (got {value!r})")
    if 0.0 < r_m < 1e-6 * R0:
        raise SceneError(f"scene key 'geometry.rod_radius' must be 0 (no rod) or at least 1e-6 powder_radius "
                         f"(got {r_m!r})")
    if r_m >= R0:
        raise SceneError(f"scene key 'geometry.rod_radius' must be < powder_radius ({r_m!r} >= {R0!r})")
    if R_c0 < R0:
        raise SceneError(f"scene key 'geometry.shell_radius' must be >= powder_radius ({R_c0!r} < {R0!r})")
    return Geometry(r_m, R0, R_c0)


def _theta0(d, default):
    theta0 = _number(d, "powder", "theta0", default)
    if theta0 is None or not THETA0_MIN <= theta0 < 1.0:
        raise SceneError(f"scene key 'powder.theta0' must lie in [{THETA0_MIN:g}, 1) (got {theta0!r})")
    return theta0


def _numbers(d, section, key):
    """A list of finite numbers at ``section.key``."""
    v = d[key]
    if not isinstance(v, list) or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
        raise SceneError(f"scene key '{section}.{key}' must be a list of numbers (got {v!r})")
    if not all(math.isfinite(x) for x in v):
        raise SceneError(f"scene key '{section}.{key}' must hold finite numbers (got {v!r})")
    return [float(x) for x in v]


def _powder(d):
    E_s = _number(d, "powder", "E_s", None, positive=True)
    nu_s = _number(d, "powder", "nu_s", None)
    if nu_s is not None and not -1.0 < nu_s < 0.5:
        raise SceneError(f"scene key 'powder.nu_s' must lie in (-1, 0.5) (got {nu_s!r})")
    custom = "rho_max" in d or "hardening" in d
    name = d.get("name", "custom" if custom else None)
    if not isinstance(name, str):
        raise SceneError(f"scene key 'powder.name' must be one of {', '.join(map(repr, POWDERS))} "
                         f"or a custom powder with rho_max, theta0, [powder.hardening] (got {name!r})")
    if custom and name in POWDERS:  # a built-in powder with some of its data changed: start from it
        base = POWDERS[name]
        h = d.get("hardening", {})
        if not isinstance(h, dict):
            raise SceneError("scene key 'powder.hardening' must be a table")
        base_h = base.hardening.to_dict()
        if h.get("kind", base_h["kind"]) == base_h["kind"]:
            h = {**base_h, **h}
        d = {"rho_max": base.rho_max, "theta0": base.theta0, "E_s": base.E_s, "nu_s": base.nu_s, **d,
             "hardening": h}
        E_s = base.E_s if E_s is None else E_s
        nu_s = base.nu_s if nu_s is None else nu_s
    if not custom:
        if name not in POWDERS:
            raise SceneError(f"unknown powder '{name}' in 'powder.name'{did_you_mean(name, POWDERS)}; "
                             f"built-in: {', '.join(POWDERS)}; or give rho_max, theta0 and "
                             "[powder.hardening]")
        base = POWDERS[name]
        return dataclasses.replace(base, theta0=_theta0(d, base.theta0),
                                   E_s=base.E_s if E_s is None else E_s,
                                   nu_s=base.nu_s if nu_s is None else nu_s)
    rho_max = _number(d, "powder", "rho_max", _REQUIRED, positive=True)
    if "theta0" not in d:
        raise SceneError("missing scene key 'powder.theta0' (a custom powder needs rho_max, theta0, "
                         "[powder.hardening])")
    theta0 = _theta0(d, None)
    h = d.get("hardening")
    if not isinstance(h, dict):
        raise SceneError("missing scene table '[powder.hardening]' (a custom powder needs one)")
    kind = h.get("kind", "saturating")
    if kind not in HARDENING_KEYS:
        raise SceneError(f"scene key 'powder.hardening.kind' must be one of "
                         f"{', '.join(map(repr, HARDENING_KEYS))} (got {kind!r})")
    for key in h:
        if key not in HARDENING_KEYS[kind]:
            raise _unknown(f"powder.hardening.{key}", HARDENING_KEYS[kind])
    for key in HARDENING_KEYS[kind] - {"kind"}:
        if key not in h:
            raise SceneError(f"missing scene key 'powder.hardening.{key}' (kind {kind!r})")
    spec = dict(h, kind=kind)
    for key in HARDENING_KEYS[kind] - {"kind"}:
        if kind == "saturating":
            spec[key] = _number(h, "powder.hardening", key, positive=True)
        else:
            spec[key] = _numbers(h, "powder.hardening", key)
    if kind == "compaction_curve":
        spec.update(rho_max=rho_max, theta0=theta0)
    try:
        law = hardening_from_dict(spec)
    except (ValueError, TypeError) as err:
        raise SceneError(f"scene table 'powder.hardening': {err}") from None
    return Powder(name, rho_max, theta0, law, E_s, nu_s)


def _pulse(d):
    shape = _choice(d, "pulse", "shape", tuple(SHAPES), "sin2")
    amplitude = _number(d, "pulse", "amplitude", _REQUIRED, positive=True)
    period = _number(d, "pulse", "period", _REQUIRED if shape == "sin2" else 1.0, positive=True)
    cycles = _number(d, "pulse", "cycles", None, positive=True, integer=True)
    if cycles is not None and shape == "step":
        raise SceneError("scene key 'pulse.cycles' applies to shape 'sin2' only (a step never ends)")
    return Pulse(amplitude, period, shape, cycles)


def _fem(d, pulse):
    """The ``[fem]`` section belongs to the FE model: it validates it (:func:`fem.settings.parse`)."""
    from fem.settings import parse

    return parse(d, pulse)


def scene_from_dict(raw, source=None):
    """Validate plain data (as read from TOML) into a :class:`Scene`."""
    if not isinstance(raw, dict):
        raise SceneError("a scene must be a table of sections")
    for section, body in raw.items():
        if section not in SCENE_KEYS:
            raise _unknown(section, set(SCENE_KEYS))
        if not isinstance(body, dict):
            raise SceneError(f"scene section '{section}' must be a table")
        for key in body:
            if key not in SCENE_KEYS[section]:
                raise _unknown(f"{section}.{key}", SCENE_KEYS[section])
    for section in ("geometry", "powder", "pulse"):
        if section not in raw:
            raise SceneError(f"missing scene section '[{section}]'")
    pulse = _pulse(raw["pulse"])
    return Scene(_geometry(raw["geometry"]), _powder(raw["powder"]), pulse, _fem(raw.get("fem", {}), pulse),
                 source, json.loads(json.dumps(raw)))


def parse_overrides(items):
    """``["section.key=value", ...]`` -> ``{"section.key": value}``; values are read as TOML
    (numbers, strings, lists) and as plain strings when they are not valid TOML."""
    out = {}
    for item in items:
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or "." not in key:
            raise SceneError(f"--set expects section.key=value (got {item!r})")
        try:
            value = tomllib.loads(f"v = {text.strip()}")["v"]
        except tomllib.TOMLDecodeError:
            value = text.strip()
        out[key] = value
    return out


def apply_overrides(raw, overrides):
    """A copy of the raw scene dict with ``{"section.key": value}`` set (nested keys allowed)."""
    raw = json.loads(json.dumps(raw))
    for dotted, value in overrides.items():
        parts = dotted.split(".")
        node = raw
        for part in parts[:-1]:
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise SceneError(f"cannot set '{dotted}': '{part}' is not a table")
        node[parts[-1]] = value
    return raw


def read_toml(path):
    path = Path(path)
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as err:
        raise SceneError(f"cannot read scene file '{path}': {err}") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise SceneError(f"scene file '{path}' is not valid TOML: {err}") from None


def load_scene(path, overrides=None):
    """Read, override and validate a scene file."""
    raw = apply_overrides(read_toml(path), overrides or {})
    return scene_from_dict(raw, source=str(path))


def with_overrides(scene, overrides):
    """A new validated scene: ``scene``'s input with ``{"section.key": value}`` set (so that
    ``powder.name`` selects another built-in powder rather than renaming this one)."""
    base = scene.raw if scene.raw is not None else scene.to_dict()
    return scene_from_dict(apply_overrides(base, overrides), source=scene.source)
