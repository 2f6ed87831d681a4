"""The three sections of a scene that the lumped model reads, validated: ``[geometry]``
(:class:`Geometry`), ``[powder]`` (a :class:`lumped.powders.Powder`: built-in, a built-in with some
data changed, or custom with its ``[powder.hardening]`` law) and ``[pulse]`` (:class:`Pulse`); the
keys allowed (:data:`SCENE_KEYS`, :data:`HARDENING_KEYS`) and the messages of bad input
(:class:`lumped.keys.SceneError`, naming the key). :mod:`lumped.scene` puts them together.
"""
import dataclasses
import functools
import math
from dataclasses import dataclass

import numpy as np
from scipy.constants import mu_0

from base.checks import did_you_mean

from . import pulse
from .hardening import hardening_from_dict
from .keys import REQUIRED, SceneError, key_choice, key_number, key_numbers, unknown_key
from .powders import POWDERS, Powder
from .pulse import SHAPES, TRACES, Load, first_hump_end
from .trace import VALUE_KEY, Trace, inline_trace, read_trace


@dataclass(frozen=True)
class Geometry:
    rod_radius: float  # r_m, m
    powder_radius: float  # R0, m
    shell_radius: float  # R_c0, m

    @property
    def has_rod(self) -> bool:
        return self.rod_radius > 0.0

    @property
    def has_shell(self) -> bool:
        return self.shell_radius > self.powder_radius


@dataclass(frozen=True)
class Pulse:
    """The scene's ``[pulse]`` (docs/scenes.md): ``amplitude`` (``p_m``, Pa: the envelope at
    ``t = 0`` of ``"sin2"``, twice the level of ``"step"``, the peak pressure of a trace),
    ``period`` (``T``, s: the period of ``"sin2"``, the first hump's duration of a trace, nominal
    for ``"step"``), ``shape``, ``cycles`` (None: endless), ``decrement`` (``"sin2"``: each hump's
    envelope over the previous one's), ``trace`` (a :class:`lumped.trace.Trace` for ``"table"`` and
    ``"current"``) and the coil's ``field_per_ampere`` (``H / I``, 1/m; ``"current"``).
    :meth:`load` is its compiled bundle (:data:`lumped.pulse.Load`)."""

    amplitude: float  # p_m, Pa
    period: float  # T, s
    shape: str = "sin2"
    cycles: int | None = None  # None: endless (the paper's periodic signal)
    decrement: float = 1.0  # sin2: each hump's envelope over the previous one's; 1: undamped
    trace: Trace | None = None  # table, current
    field_per_ampere: float | None = None  # current: H / I, 1/m

    @property
    def shape_code(self) -> int:
        return SHAPES[self.shape]

    @property
    def n_cycles(self) -> float:
        """``cycles`` as a float, ``inf`` for an endless train (compiled code's form)."""
        return math.inf if self.cycles is None else float(self.cycles)

    @functools.cached_property
    def _load(self) -> Load:
        """The bundle at the scene's amplitude and period (a trace's arrays built once)."""
        if self.shape == "sin2":
            return pulse.sin2(self.amplitude, self.period, self.decrement, self.n_cycles)
        if self.shape == "step":
            return pulse.step(self.amplitude, self.period)
        tr = self.trace
        return pulse.trace(SHAPES[self.shape], tr.t / trace_hump(tr), tr.fraction, self.amplitude,
                           self.period)

    def load(self, p_m: float | None = None, T: float | None = None) -> Load:
        """The compiled bundle of this pulse (:data:`lumped.pulse.Load`), at amplitude ``p_m`` and
        time scale ``T`` when given (the threshold search, the design: cheap, the arrays shared)."""
        base = self._load
        if p_m is None and T is None:
            return base
        return base._replace(p_m=base.p_m if p_m is None else float(p_m), T=base.T if T is None else float(T))

    def to_dict(self) -> dict:
        """The pulse's keys as a scene gives them (SI; round-trips through :func:`parse_pulse`)."""
        out = {"amplitude": self.amplitude, "period": self.period, "shape": self.shape}
        if self.cycles is not None:
            out["cycles"] = self.cycles
        if self.decrement != 1.0:
            out["decrement"] = self.decrement
        if self.trace is not None:
            out.update(self.trace.to_dict())
        if self.field_per_ampere is not None:
            out["field_per_ampere"] = self.field_per_ampere
        return out

    def describe(self) -> str:
        """The pulse in words, human units (a scene's title)."""
        if self.shape == "step":
            return f"step {self.amplitude / 2e9:g} GPa"
        if self.shape == "sin2":
            return (f"p_m {self.amplitude / 1e9:g} GPa, T {self.period * 1e6:g} us"
                    + ("" if self.decrement == 1.0 else f", decrement {self.decrement:g}")
                    + ("" if self.cycles is None else f", {self.cycles} cycle(s)"))
        what = "pressure table" if self.shape == "table" else "current trace"
        return (f"{what} of {self.trace.time.size} points, peak {self.amplitude / 1e9:g} GPa, first hump "
                f"{self.period * 1e6:g} us")


def trace_hump(tr: Trace) -> float:
    """The duration of a trace's own first hump (s; :func:`lumped.pulse.first_hump_end`)."""
    return first_hump_end(tr.t, tr.pressure_fraction)


#: The keys of the sections the lumped model reads (public: sweeps check their axes against them,
#: with the keys of the other sections: :func:`scene_keys`).
SCENE_KEYS = {
    "geometry": frozenset({"rod_radius", "powder_radius", "shell_radius"}),
    "powder": frozenset({"name", "theta0", "rho_max", "hardening", "E_s", "nu_s"}),
    "pulse": frozenset({"amplitude", "period", "shape", "cycles", "decrement", "time", "pressure", "current",
                        "file", "sha256", "scale", "field_per_ampere"}),
}
#: The keys of a ``[powder.hardening]`` table, by kind.
HARDENING_KEYS = {
    "saturating": {"kind", "tau0_max", "Gamma_s", "n"},
    "table": {"kind", "Gamma0", "tau0"},
    "compaction_curve": {"kind", "rho", "p"},
}


#: Largest radius a scene may give (m): far beyond any press, and far from overflow of R^2.
RADIUS_MAX = 1e3
#: Smallest loose porosity: the lumped model hands over to eq. (10) at theta = 1e-4.
THETA0_MIN = 1e-3
#: Largest pulse amplitude a scene may give (Pa): 1 TPa, hundreds of times the pressures of magnetic
#: pulse compaction (GPa) and the largest amplitude the threshold search tries
#: (:func:`lumped.threshold.p_m0`); beyond it the materials' laws (a rigid-plastic powder, the
#: elastic shell of eq. (14)) describe nothing real and the speeds grow without bound.
AMPLITUDE_MAX = 1e12
#: Largest ratio of a ``sin2`` pulse's period to the motion's inertial time ``R0 sqrt(rho0/p_m)``
#: (:func:`inertial_time`): the times of a run reach ``T``, whose round-off (``T * 2.2e-16``) must
#: stay far below the steps that resolve the motion (a fraction of the inertial time); at 1e12 it
#: is ``2e-4`` of it. Far beyond (5e16 on the default scene, ``T = 1e12 s``) the run "rested" with
#: nothing compacted; the quasi-static limit the long periods tend to is reached long before.
PERIOD_RATIO_MAX = 1e12


def inertial_time(powder_radius: float, rho0: float, amplitude: float) -> float:
    """The motion's inertial time scale ``R0 sqrt(rho0 / p_m)`` (s)."""
    return powder_radius * math.sqrt(rho0 / amplitude)


def check_period(period: float, t_inertial: float, what: str, error=SceneError) -> None:
    """Refuse (``error``) a period beyond :data:`PERIOD_RATIO_MAX` inertial times, naming ``what``."""
    if period > PERIOD_RATIO_MAX * t_inertial:
        raise error(f"{what} = {period:.6g} s is more than {PERIOD_RATIO_MAX:g} times the motion's inertial "
                    f"time R0 sqrt(rho0/p_m) = {t_inertial:.3g} s: in double precision the run's times "
                    f"would no longer resolve the motion (the quasi-static limit of long periods is "
                    f"reached far below); give at most {PERIOD_RATIO_MAX * t_inertial:.3g} s")


def parse_geometry(d):
    r_m = key_number(d, "geometry", "rod_radius", 0.0, nonnegative=True)
    R0 = key_number(d, "geometry", "powder_radius", REQUIRED, positive=True)
    R_c0 = key_number(d, "geometry", "shell_radius", R0, positive=True)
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
    theta0 = key_number(d, "powder", "theta0", default)
    if theta0 is None or not THETA0_MIN <= theta0 < 1.0:
        raise SceneError(f"scene key 'powder.theta0' must lie in [{THETA0_MIN:g}, 1) (got {theta0!r})")
    return theta0


def parse_powder(d):
    E_s = key_number(d, "powder", "E_s", None, positive=True)
    nu_s = key_number(d, "powder", "nu_s", None)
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
    rho_max = key_number(d, "powder", "rho_max", REQUIRED, positive=True)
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
                         f"{', '.join(map(repr, HARDENING_KEYS))} (got {kind!r})"
                         f"{did_you_mean(kind, HARDENING_KEYS)}")
    for key in h:
        if key not in HARDENING_KEYS[kind]:
            raise unknown_key(f"powder.hardening.{key}", HARDENING_KEYS[kind])
    for key in HARDENING_KEYS[kind] - {"kind"}:
        if key not in h:
            raise SceneError(f"missing scene key 'powder.hardening.{key}' (kind {kind!r})")
    spec = dict(h, kind=kind)
    for key in HARDENING_KEYS[kind] - {"kind"}:
        if kind == "saturating":
            spec[key] = key_number(h, "powder.hardening", key, positive=True)
        else:
            spec[key] = key_numbers(h, "powder.hardening", key)
    if kind == "compaction_curve":
        spec.update(rho_max=rho_max, theta0=theta0)
    try:
        law = hardening_from_dict(spec)
    except (ValueError, TypeError) as err:
        raise SceneError(f"scene table 'powder.hardening': {err}") from None
    return Powder(name, rho_max, theta0, law, E_s, nu_s)


#: The ``[pulse]`` keys each shape takes (any other is refused, naming the shape).
PULSE_KEYS = {
    "sin2": frozenset({"amplitude", "period", "shape", "cycles", "decrement"}),
    "step": frozenset({"amplitude", "period", "shape"}),
    "table": frozenset({"amplitude", "period", "shape", "time", "pressure", "file", "sha256", "scale"}),
    "current": frozenset({"amplitude", "period", "shape", "time", "current", "file", "sha256", "scale",
                          "field_per_ampere"}),
}


def _refuse_keys(d, shape):
    for key in sorted(set(d) - PULSE_KEYS[shape]):
        takes = [s for s, keys in PULSE_KEYS.items() if key in keys]
        why = {"cycles": " (a trace ends after its last point; a step never ends)"}.get(key, "")
        raise SceneError(f"scene key 'pulse.{key}' does not apply to shape {shape!r} (it applies to "
                         f"{', '.join(map(repr, takes))}){why}")


def _amplitude(d, what):
    amplitude = key_number(d, "pulse", "amplitude", REQUIRED, positive=True)
    _check_amplitude(amplitude, what)
    return amplitude


def _check_amplitude(amplitude, what):
    if amplitude > AMPLITUDE_MAX:
        raise SceneError(f"{what} must be at most {AMPLITUDE_MAX:g} Pa (got {amplitude!r}): 1 TPa is "
                         f"hundreds of times the pressures of pulse compaction, and beyond it the models' "
                         f"material laws describe nothing real")


def _trace(d, shape, base):
    """The :class:`Trace` of a trace shape: from ``file`` or inline, not both."""
    inline = [k for k in ("time", VALUE_KEY[shape]) if k in d]
    if "file" in d:
        if inline:
            raise SceneError(f"scene key 'pulse.file' and the inline 'pulse.{inline[0]}' both given: give "
                             "the trace one way")
        if not isinstance(d["file"], str) or not d["file"]:
            raise SceneError(f"scene key 'pulse.file' must be a file name (got {d['file']!r})")
        tr = read_trace(d["file"], shape, base)
        if "sha256" in d and d["sha256"] != tr.sha256:
            raise SceneError(f"scene key 'pulse.file': file '{d['file']}' is not the one this scene was "
                             f"made with (its SHA-256 differs from pulse.sha256): it changed since")
        return tr
    if "sha256" in d:
        raise SceneError("scene key 'pulse.sha256' applies to a trace from 'pulse.file' only")
    if len(inline) < 2:
        raise SceneError(f"shape {shape!r} needs its trace: 'pulse.file' (a CSV file) or both 'pulse.time' "
                         f"and 'pulse.{VALUE_KEY[shape]}' (lists, SI)")
    return inline_trace(d, shape)


def parse_pulse(d, base=None):
    """The scene's :class:`Pulse` from its ``[pulse]`` table ``d``; a trace's ``file`` is relative
    to the directory ``base`` (the scene file's; default the current one)."""
    shape = key_choice(d, "pulse", "shape", tuple(SHAPES), "sin2")
    _refuse_keys(d, shape)
    if shape not in TRACES:
        amplitude = _amplitude(d, "scene key 'pulse.amplitude'")
        period = key_number(d, "pulse", "period", REQUIRED if shape == "sin2" else 1.0, positive=True)
        cycles = key_number(d, "pulse", "cycles", None, positive=True, integer=True)
        decrement = key_number(d, "pulse", "decrement", 1.0)
        if not 0.0 < decrement <= 1.0:
            raise SceneError(f"scene key 'pulse.decrement' must lie in (0, 1] (got {decrement!r}): each "
                             "hump's envelope over the previous one's (1: the undamped train)")
        return Pulse(amplitude, period, shape, cycles, decrement)
    tr = _trace(d, shape, base)
    k = key_number(d, "pulse", "field_per_ampere", REQUIRED, positive=True) if shape == "current" else None
    if "amplitude" in d and "scale" in d:
        raise SceneError("scene keys 'pulse.amplitude' and 'pulse.scale' both given: the amplitude is the "
                         "trace's peak pressure, the scale a factor on the trace; give one")
    if "amplitude" in d:
        amplitude = _amplitude(d, "scene key 'pulse.amplitude'")
    else:
        scale = key_number(d, "pulse", "scale", 1.0, positive=True)
        peak = scale * float(np.max(np.abs(tr.values)))
        amplitude = peak if shape == "table" else 0.5 * mu_0 * (k * peak) ** 2
        if not 0.0 < amplitude < math.inf:
            raise SceneError(f"the trace's peak pressure {amplitude!r} Pa (pulse.scale {scale!r}) must be "
                             "positive and finite")
        _check_amplitude(amplitude, "the trace's peak pressure" + (" (pulse.scale)" if "scale" in d else ""))
    period = key_number(d, "pulse", "period", None, positive=True)
    return Pulse(amplitude, trace_hump(tr) if period is None else period, shape, None, 1.0, tr, k)
