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

from base.checks import did_you_mean
from base.errors import InputError

from . import pulse
from .hardening import RANGES as HARDENING_RANGES
from .hardening import hardening_from_dict
from .keys import REQUIRED, SceneError, key_choice, key_number, key_numbers, key_range, unknown_key
from .powders import POWDERS, Powder
from .pulse import SHAPES, TRACES, Load, first_hump_end, with_scales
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
        p_m = base.p_m if p_m is None else AMPLITUDE.read(p_m, "p_m", InputError)
        T = base.T if T is None else PERIOD.read(T, "T", InputError)
        return with_scales(base, p_m, T)

    def first_hump(self) -> "Pulse":
        """The pulse's first hump alone, ``0 <= t <= T`` (docs/model.md, "Pulses as presses make
        them"; :func:`lumped.pulse.first_hump_end`), as a pulse of its own: the one pulse of the
        split by cause. ``"sin2"``: one period (``cycles = 1``) at the same ``decrement``; a trace:
        its points up to the end of its first hump (the pressure the same at every time up to
        there, 0 after), inline; ``self`` for a pulse that is its own first hump (one period of
        ``"sin2"``, a trace that ends within its first hump, a step, whose pressure never falls)."""
        if self.shape == "step" or (self.shape == "sin2" and self.cycles == 1):
            return self
        if self.shape == "sin2":
            return dataclasses.replace(self, cycles=1)
        tr = self.trace
        end = trace_hump(tr)
        k = int(np.searchsorted(tr.t, end, side="right"))  # the points up to the hump's end
        if k >= tr.time.size:
            return self
        cut = Trace(tr.kind, tr.time[:k].copy(), tr.values[:k].copy())
        # the same pressure at every time: the cut trace's peak and hump, over the whole one's
        ratio = float(np.max(np.abs(cut.values)) / np.max(np.abs(tr.values)))
        peak = ratio * ratio if tr.kind == "current" else ratio
        return dataclasses.replace(self, amplitude=self.amplitude * peak,
                                   period=self.period * trace_hump(cut) / end, trace=cut)

    def scale_for(self, p_m: float) -> float | None:
        """A trace's ``scale``, the factor on the trace as measured, that gives it the peak pressure
        ``p_m`` (Pa): ``p_m / p_peak`` for a pressure table, ``sqrt(p_m / p_peak)`` for a current
        trace (its pressure goes with the square), ``p_peak`` the measured trace's peak pressure
        (:func:`peak_pressure`); None for ``"sin2"`` and ``"step"``."""
        if self.trace is None:
            return None
        ratio = p_m / peak_pressure(self.trace, self.field_per_ampere)
        return math.sqrt(ratio) if self.shape == "current" else ratio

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


def peak_pressure(tr: Trace, field_per_ampere: float | None = None, scale: float = 1.0) -> float:
    """The peak pressure (Pa) of a trace times ``scale`` (a factor on its values): a table's
    largest pressure times ``scale``, a current trace's ``mu0 (k scale max |I|)^2 / 2``
    (``k = field_per_ampere``; docs/scenes.md)."""
    peak = scale * float(np.max(np.abs(tr.values)))
    if tr.kind == "table":
        return peak
    from scipy.constants import mu_0  # (here: scipy.constants is a start-up's 10-30 ms)

    k = field_per_ampere
    return 0.5 * mu_0 * (k * peak) * (k * peak)  # (k peak)^2 as a product: inf beyond range, no OverflowError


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
#: Smallest powder radius (m): 1 um holds a few dozen of the nanopowders' particles (10-100 nm)
#: across; below it the layer is no continuum.
RADIUS_MIN = 1e-6
#: Thinnest powder layer ``R0 - r_m``, as a fraction of ``R0`` (the rod's largest radius is
#: ``(1 - LAYER_MIN) R0``): 1e-4 of a 10 mm radius is 1 um, a few dozen particles. A thinner
#: layer's compaction path (its table of ``Gamma0(theta)``) is not resolved in double precision
#: (a rod one ulp below the powder radius failed in the spline).
LAYER_MIN = 1e-4
#: Smallest loose porosity: the lumped model hands over to eq. (10) at theta = 1e-4.
THETA0_MIN = 1e-3
#: Largest loose porosity: a powder of more than 99 % pores is a foam, whose loose density
#: ``rho_max (1 - theta0)`` the laws of docs/powders.md were never calibrated near.
THETA0_MAX = 0.99
#: The solid's density range (kg/m^3): from the lightest solids (lithium 534, polymers ~900) to
#: beyond the densest (osmium 22,590).
RHO_MAX_RANGE = (500.0, 25e3)
#: The solid's Young modulus range (Pa), FE data: from soft polymers (MPa) to beyond diamond
#: (1.2 TPa).
E_S_RANGE = (1e6, 1e13)
#: Largest pulse amplitude a scene may give (Pa): 1 TPa, hundreds of times the pressures of magnetic
#: pulse compaction (GPa) and the largest amplitude the threshold search tries
#: (:func:`lumped.threshold.p_m0`); beyond it the materials' laws (a rigid-plastic powder, the
#: elastic shell of eq. (14)) describe nothing real and the speeds grow without bound.
AMPLITUDE_MAX = 1e12
#: Smallest pulse amplitude (Pa): the least strength a powder's matrix may have
#: (:data:`lumped.hardening.TAU0_MIN`, 1 kPa, 1e-6 of the GPa of pulse compaction). Far below it
#: the dimensionless groups of :mod:`lumped.groups` underflow (``amplitude = 1e-320`` gave a math
#: domain error) and the inertial time ``R0 sqrt(rho0/p_m)`` grows without bound.
AMPLITUDE_MIN = 1e3
#: Largest ratio of a ``sin2`` pulse's period to the motion's inertial time ``R0 sqrt(rho0/p_m)``
#: (:func:`inertial_time`): the times of a run reach ``T``, whose round-off (``T * 2.2e-16``) must
#: stay far below the steps that resolve the motion (a fraction of the inertial time); at 1e12 it
#: is ``2e-4`` of it. Far beyond (5e16 on the default scene, ``T = 1e12 s``) the run "rested" with
#: nothing compacted; the quasi-static limit the long periods tend to is reached long before.
PERIOD_RATIO_MAX = 1e12
#: Smallest ratio of a ``sin2`` pulse's period to the inertial time: the run resolves every
#: period (some 30 steps each) over the few inertial times the motion takes, some 3.5 / ratio
#: steps (measured: 3.2e5 at 1.1e-5); at 1e-6 that is ~4e6 steps, ~15 s, and below it the run
#: would end at the step limit (``T = 5e-324 s`` ran 100 s to a "time_cap" at t = 0). Such a
#: pulse train acts as its mean, the step limit: ``pulse.shape = "step"`` computes it directly.
PERIOD_RATIO_MIN = 1e-6
#: Most pulses of a finite train: counted in double precision by the compiled loop (exact up to
#: 2^53); a longer train is the endless one (leave ``cycles`` out).
CYCLES_MAX = 2.0 ** 53
#: Least ``pulse.decrement``: below it a damped train's second hump is below 1e-6 of its first.
DECREMENT_MIN = 1e-6


def inertial_time(powder_radius: float, rho0: float, amplitude: float) -> float:
    """The motion's inertial time scale ``R0 sqrt(rho0 / p_m)`` (s)."""
    return powder_radius * math.sqrt(rho0 / amplitude)


def period_in_range(period: float, t_inertial: float, train: bool = True) -> bool:
    """Is a period (a trace's time scale) at most :data:`PERIOD_RATIO_MAX` inertial times and, for
    a periodic train (``train``), at least :data:`PERIOD_RATIO_MIN` of one? (:func:`check_period`)"""
    return period <= PERIOD_RATIO_MAX * t_inertial and (not train or period >= PERIOD_RATIO_MIN * t_inertial)


def check_period(period: float, t_inertial: float, what: str, error=SceneError, train: bool = True) -> None:
    """Refuse (``error``) a period (a trace's time scale) beyond :data:`PERIOD_RATIO_MAX` inertial
    times or, for a periodic train (``train``: ``sin2``), below :data:`PERIOD_RATIO_MIN` of one,
    naming ``what`` (:func:`period_in_range`). A trace shorter than that is an impulse, which a run
    resolves in one step."""
    if period_in_range(period, t_inertial, train):
        return
    if period > PERIOD_RATIO_MAX * t_inertial:
        raise error(f"{what} = {period:.6g} s is more than {PERIOD_RATIO_MAX:g} times the motion's inertial "
                    f"time R0 sqrt(rho0/p_m) = {t_inertial:.3g} s: in double precision the run's times "
                    f"would no longer resolve the motion (the quasi-static limit of long periods is "
                    f"reached far below); give at most {PERIOD_RATIO_MAX * t_inertial:.3g} s")
    if train and period < PERIOD_RATIO_MIN * t_inertial:
        raise error(f"{what} = {period:.6g} s is less than {PERIOD_RATIO_MIN:g} of the motion's inertial "
                    f"time R0 sqrt(rho0/p_m) = {t_inertial:.3g} s: resolving every period over the "
                    f"motion would take more than ~{3.5 / PERIOD_RATIO_MIN:.0e} steps; such a train acts as "
                    f"its mean, the step limit: give pulse.shape = \"step\" (the step is p_m/2), or a "
                    f"period of at least {PERIOD_RATIO_MIN * t_inertial:.3g} s")


def check_pulse(p_m, T, geometry, powder, shape="sin2", what="", error=SceneError):
    """The amplitude ``p_m`` and period ``T`` of a run, checked as a scene's ``pulse.amplitude``
    and ``pulse.period`` are (:data:`AMPLITUDE_MIN` to :data:`AMPLITUDE_MAX`; a period or a
    trace's time scale against the inertial time, :func:`check_period`); ``what``: how the message names them
    (default the scene keys). Returns ``(p_m, T)`` as floats."""
    if isinstance(p_m, float) and isinstance(T, float) and AMPLITUDE.inside(p_m) and PERIOD.inside(T) and (
            shape == "step" or period_in_range(T, inertial_time(geometry.powder_radius, powder.rho0, p_m),
                                               shape == "sin2")):
        return float(p_m), float(T)  # the common case, no message built
    p_m = AMPLITUDE.read(p_m, f"{what}p_m" if what else None, error)
    T = PERIOD.read(T, f"{what}T" if what else None, error)
    if shape != "step":
        check_period(T, inertial_time(geometry.powder_radius, powder.rho0, p_m),
                     f"{what}T" if what else "scene key 'pulse.period'", error, train=shape == "sin2")
    return p_m, T


def parse_geometry(d):
    R0 = key_number(d, "geometry", "powder_radius", REQUIRED, lo=RADIUS_MIN, hi=RADIUS_MAX, unit="m",
                    why="a radius below 1 um holds a few nanopowder particles; beyond 1 km no press")
    r_m = key_number(d, "geometry", "rod_radius", 0.0, lo=0.0, hi=RADIUS_MAX, unit="m")
    R_c0 = key_number(d, "geometry", "shell_radius", R0, positive=True, hi=RADIUS_MAX, unit="m")
    if 0.0 < r_m < 1e-6 * R0:
        raise SceneError(f"scene key 'geometry.rod_radius' must be 0 (no rod) or at least 1e-6 powder_radius "
                         f"(got {r_m!r})")
    if r_m >= R0:
        raise SceneError(f"scene key 'geometry.rod_radius' must be < powder_radius ({r_m!r} >= {R0!r})")
    if R0 - r_m < LAYER_MIN * R0:
        raise SceneError(f"scene key 'geometry.rod_radius' must be at most (1 - {LAYER_MIN:g}) "
                         f"powder_radius = {(1 - LAYER_MIN) * R0:.6g} m (got {r_m!r}): a powder layer "
                         f"thinner than {LAYER_MIN:g} of its radius is a few particles thick, and its "
                         "compaction path is not resolved in double precision")
    if R_c0 < R0:
        raise SceneError(f"scene key 'geometry.shell_radius' must be >= powder_radius ({R_c0!r} < {R0!r})")
    return Geometry(r_m, R0, R_c0)


def _theta0(d, default):
    return key_number(d, "powder", "theta0", default, lo=THETA0_MIN, hi=THETA0_MAX,
                      why=f"below {THETA0_MIN:g} the lumped model's hand-over to eq. (10) at theta = 1e-4 "
                          f"comes at once; above {THETA0_MAX:g} the powder is a foam")


def parse_powder(d):
    E_s = key_number(d, "powder", "E_s", None, lo=E_S_RANGE[0], hi=E_S_RANGE[1], unit="Pa",
                     why="from soft polymers (MPa) to beyond diamond (1.2 TPa)")
    nu_s = key_number(d, "powder", "nu_s", None, lo=-1.0, hi=0.5, lo_open=True, hi_open=True)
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
    rho_max = key_number(d, "powder", "rho_max", REQUIRED, lo=RHO_MAX_RANGE[0], hi=RHO_MAX_RANGE[1],
                         unit="kg/m^3", why="from the lightest solids (lithium 534 kg/m^3) to beyond the "
                                            "densest (osmium 22,590 kg/m^3)")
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
    for key in sorted(HARDENING_KEYS[kind] - {"kind"}):
        if kind == "saturating":
            spec[key] = key_number(h, "powder.hardening", key, **HARDENING_RANGES[key])
        else:
            spec[key] = key_numbers(h, "powder.hardening", key, **HARDENING_RANGES[key])
    if kind == "compaction_curve":
        spec.update(rho_max=rho_max, theta0=theta0)
    try:
        law = hardening_from_dict(spec)
    except (ValueError, TypeError) as err:
        raise SceneError(f"scene table 'powder.hardening': {err}") from None
    return Powder(name, rho_max, theta0, law, E_s, nu_s)


#: ``pulse.amplitude`` and ``pulse.period`` (a ``sin2`` period also against the inertial time,
#: :func:`check_period`), read as every way of giving them reads them (:func:`check_pulse`).
AMPLITUDE = key_range("pulse.amplitude", lo=AMPLITUDE_MIN, hi=AMPLITUDE_MAX, unit="Pa",
                      why="below 1 kPa (the least strength of a powder's matrix) nothing is compacted; 1 TPa "
                          "is hundreds of times the pressures of pulse compaction, and beyond it the "
                          "models' material laws describe nothing real")
PERIOD = key_range("pulse.period", positive=True, unit="s")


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


def _amplitude(d):
    if "amplitude" not in d:
        raise SceneError("missing scene key 'pulse.amplitude'")
    return AMPLITUDE.read(d["amplitude"], error=SceneError)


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
        amplitude = _amplitude(d)
        period = key_number(d, "pulse", "period", REQUIRED if shape == "sin2" else 1.0, positive=True,
                            unit="s")
        cycles = key_number(d, "pulse", "cycles", None, lo=1, hi=CYCLES_MAX, integer=True)
        decrement = key_number(d, "pulse", "decrement", 1.0, lo=DECREMENT_MIN, hi=1.0,
                               why="each hump's envelope over the previous one's (1: the undamped train); "
                                   "below 1e-6 the second hump is nothing and the first a spike near t = 0 "
                                   "(a nearly critically damped discharge: give it as a table)")
        return Pulse(amplitude, period, shape, cycles, decrement)
    tr = _trace(d, shape, base)
    k = (key_number(d, "pulse", "field_per_ampere", REQUIRED, positive=True, unit="1/m")
         if shape == "current" else None)
    if "amplitude" in d and "scale" in d:
        raise SceneError("scene keys 'pulse.amplitude' and 'pulse.scale' both given: the amplitude is the "
                         "trace's peak pressure, the scale a factor on the trace; give one")
    if "amplitude" in d:
        amplitude = _amplitude(d)
    else:
        amplitude = peak_pressure(tr, k, key_number(d, "pulse", "scale", 1.0, positive=True))
        keys = ["pulse.file" if "file" in d else f"pulse.{VALUE_KEY[shape]}"]
        keys += ["pulse.field_per_ampere"] if shape == "current" else []
        keys += ["pulse.scale"] if "scale" in d else []
        what = f"the trace's peak pressure (from {', '.join(keys)})"
        if not 0.0 < amplitude < math.inf:
            raise SceneError(f"{what} {amplitude!r} Pa must be positive and finite")
        AMPLITUDE.named(what).read(amplitude, error=SceneError)
    period = key_number(d, "pulse", "period", None, positive=True, unit="s")
    return Pulse(amplitude, trace_hump(tr) if period is None else period, shape, None, 1.0, tr, k)
