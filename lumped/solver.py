"""Solve the lumped uniform-compaction model of one scene (docs/model.md, eqs. (1)-(10)).

``solve(scene)`` returns a :class:`LumpedResult` in the manner of scipy's ``OdeResult``.
"""
import functools
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from base.checks import Number
from base.compiled import interpreted, numba_loaded
from base.errors import InputError
from base.interrupt import plain_interrupt

from . import copper, kernel, path
from .compaction_time import t_compacted
from .pulse import SIN2, STEP, Load, duration, pressures, with_scales
from .scene import Scene
from .sections import check_pulse, inertial_time
from .tables import path_tables
from .uniform import R_c_of_R, R_of_theta, UniformPath, p_el, theta_of_R
from .zero_porosity import alpha_gamma

ENDED_BY = ("rest", "creep", "zero_porosity", "time_cap")

#: Porosity at which the integration hands over to the low-porosity solution (10), corrected for
#: the regular part of the acceleration (lumped.zero_porosity.finish). The threshold p_m0 then moves
#: by ~4e-7 between 1e-4 and 1e-9, ~1e-5 at 1e-3 (tests check it).
THETA_SWITCH = 1e-4
#: Step attempts per call of the compiled loop (~0.05 s): between calls Python sees Ctrl-C.
CHUNK = 20_000
#: Periods of the default cap of a ``sin2`` run (at least 1e4 inertial times: :meth:`Prepared.time_cap`).
MAX_PERIODS = 100_000
#: Default limit of step attempts of one run (then ``"time_cap"``); ``Prepared(max_steps=...)``.
MAX_STEPS = 50_000_000

#: The options of a run (:func:`solve`, :class:`Prepared`), each read by the one number reader
#: (:class:`base.checks.Number`, an ``InputError`` naming it) wherever it is given.
RTOL = Number("rtol", 1e-14, 1e-2, why="below 1e-14 the step's error estimate is round-off; above 1e-2 "
                                      "the step control no longer follows the motion (rtol = 10 gave the "
                                      "loose density)")
CREEP_FRACTION = Number("creep_fraction", 0.0, 0.5, lo_open=True)
MAX_PERIODS_OPTION = Number("max_periods", 0.0, 1e15, lo_open=True)
THETA_SWITCH_OPTION = Number("theta_switch", 1e-12, 1e-3,
                      why="the hand-over porosity to eq. (10): at most the least loose porosity "
                          "(lumped.sections.THETA0_MIN), at least where R meets round-off")
MAX_STEPS_OPTION = Number("max_steps", 1, 2.0 ** 53, integer=True)


@dataclass(frozen=True)
class LumpedResult:
    """End state and trajectory of a lumped run (SI units).

    ``ended_by``: ``"rest"`` (at rest and no later pulse can move it), ``"creep"`` (an endless
    train creeping towards the quasi-static state, finished there; ``t_end`` is the last computed
    stop), ``"zero_porosity"`` (reached ``theta = 0``; ``impact_speed`` > 0 is the elastic impact)
    or ``"time_cap"``. ``t_compacted``: when the density made 99.9 % of its increase
    (:func:`lumped.compaction_time.t_compacted`, the FE's definition too). The trajectory arrays
    are at the accepted steps and events. ``validity``: the expected difference of ``rho_end``
    from the field model, by cause, from the validity atlas (:class:`lumped.validity.Validity`;
    worked out when first read, so that a run that does not read it does not pay for it).
    """

    rho_end: float
    theta_end: float
    reached_zero: bool
    impact_speed: float
    t_end: float
    stops: int
    ended_by: str
    t_compacted: float
    t: np.ndarray
    R: np.ndarray
    v: np.ndarray
    theta: np.ndarray
    p_c: np.ndarray
    p_el: np.ndarray
    p_c_el: np.ndarray
    Gamma0: np.ndarray
    validity_of: object = field(default=None, repr=False, compare=False)  # () -> Validity, or one

    @property
    def validity(self):
        v = self.validity_of
        if callable(v):
            v = v()
            object.__setattr__(self, "validity_of", v)  # worked out once
        return v

    def summary(self) -> dict:
        """The CLI's JSON dict (SI)."""
        return {"rho_end": self.rho_end, "theta_end": self.theta_end, "reached_zero": self.reached_zero,
                "impact_speed": self.impact_speed, "t_end": self.t_end, "stops": self.stops,
                "ended_by": self.ended_by, "t_compacted": self.t_compacted}


def checked_pulse(method):
    """A :class:`Prepared` method ``f(self, pulse=None, ...)`` whose pulse bundle's amplitude and
    time scale are checked first, as a scene's are (:meth:`Prepared.check`: an ``InputError``
    naming them); ``None`` is the scene's own pulse, already checked, and so are the bundle
    :meth:`Prepared.at` made last and the last one checked (no check again: a search runs many)."""

    @functools.wraps(method)
    def checked(self, pulse=None, *args, **kwargs):
        if pulse is not None and pulse is not self.pulse and pulse is not self._checked:
            self.check(pulse, f"Prepared.{method.__name__}")
        return method(self, pulse, *args, **kwargs)

    return checked


class Prepared:
    """What a scene's runs share: the uniform path and its hand-over to zero porosity
    (:data:`lumped.path.Path`), the scene's pulse (:attr:`pulse`, a
    :data:`lumped.pulse.Load`). Each run takes a pulse bundle: amplitude and time scale changed
    cheaply by ``prepared.pulse._replace(p_m=..., T=...)`` or ``scene.pulse.load(p_m, T)`` (the
    threshold search, the design)."""

    def __init__(self, scene: Scene, rtol: float = 1e-10, creep_fraction: float = 1e-2,
                 max_periods: float | None = None, theta_switch: float = THETA_SWITCH,
                 max_steps: int = MAX_STEPS) -> None:
        if not isinstance(scene, Scene):
            raise InputError(f"Prepared needs a lumped.scene.Scene (got {type(scene).__name__})")
        rtol, creep_fraction = RTOL(rtol), CREEP_FRACTION(creep_fraction)
        max_periods = MAX_PERIODS_OPTION.optional(max_periods)
        theta_switch, max_steps = THETA_SWITCH_OPTION(theta_switch), MAX_STEPS_OPTION(max_steps)
        g, pw = scene.geometry, scene.powder
        self.scene = scene
        with interpreted():  # array laws once per scene: numpy, no compiled code to load
            self._build(g, pw, theta_switch)
        self._par_plain = tuple(self.par)  # what kernel.run_from_python passes
        self.pulse = scene.pulse.load()
        self._checked = self.pulse  # the last bundle checked (Prepared.check)
        self._last_setup: tuple = (None, None, None)  # Prepared._setup's last bundle
        self.rtol, self.creep_fraction, self.rho0 = float(rtol), float(creep_fraction), float(pw.rho0)
        # max_periods None: the default cap in time (time_cap), at least MAX_PERIODS periods
        self.max_periods, self._periods_only = max_periods or MAX_PERIODS, max_periods is not None
        self.max_steps, self.steps = int(max_steps), 0

    def _build(self, g, pw, theta_switch):
        """The uniform path, its tables and its hand-over to zero porosity (:data:`Path`)."""
        try:
            self.path = UniformPath(g.rod_radius, g.powder_radius, pw.theta0, pw.hardening)
            self.x, self.c = self.path.coefficients
            self.xs, self.C = path_tables(self.path, g.shell_radius, pw.rho_max)
        except (ValueError, FloatingPointError) as err:  # a scene within each key's range, not together
            raise InputError(f"the scene's compaction path cannot be built from geometry.rod_radius, "
                             f"geometry.powder_radius, powder.theta0 and powder.hardening ({err}); "
                             f"{self.scene.title}") from None
        self.R_min = R_of_theta(0.0, g.rod_radius, g.powder_radius, pw.theta0)
        R_sw = R_of_theta(theta_switch, g.rod_radius, g.powder_radius, pw.theta0)
        R_c_min = R_c_of_R(self.R_min, g.powder_radius, g.shell_radius)
        alpha, gamma = alpha_gamma(g.rod_radius, self.R_min, R_c_min, pw.rho_max, copper.rho_c,
                                   float(self.path.tau0(0.0)))
        self.par = path.Path(float(g.rod_radius), float(g.powder_radius), float(g.shell_radius),
                             float(pw.theta0), float(pw.rho_max), float(copper.rho_c), self.x, self.c,
                             self.xs, self.C, float(self.path.s_uniform[1]), float(R_sw), float(self.R_min),
                             float(alpha), float(gamma))

    def at(self, p_m: float, T: float | None = None) -> Load:
        """The scene's pulse at amplitude ``p_m`` (and time scale ``T``), as
        :meth:`lumped.sections.Pulse.load` makes it, checked as :meth:`check` checks it."""
        base = self.pulse
        p_m, T = check_pulse(p_m, base.T if T is None else T, self.scene.geometry, self.scene.powder,
                             self.scene.pulse.shape, what="Prepared.at: ", error=InputError)
        self._checked = pulse = with_scales(base, p_m, T)
        return pulse

    def check(self, pulse: Load, what: str = "Prepared") -> Load:
        """``pulse`` if it is a :data:`lumped.pulse.Load` whose amplitude and time scale a scene
        could give (:func:`lumped.sections.check_pulse`, the period against the inertial time
        too), else an ``InputError`` naming ``what``; remembered as checked (the last one only)."""
        if not isinstance(pulse, Load):
            raise InputError(f"{what}: the pulse must be a lumped.pulse.Load (prepared.at(p_m, T) or "
                             f"scene.pulse.load(p_m, T); got {type(pulse).__name__})")
        check_pulse(pulse.p_m, pulse.T, self.scene.geometry, self.scene.powder, self.scene.pulse.shape,
                    what=f"{what}: ", error=InputError)
        self._checked = pulse
        return pulse

    def t_nat(self, p_m: float) -> float:
        """The inertial time scale ``R0 sqrt(rho0 / p_m)`` (s; :func:`lumped.sections.inertial_time`)."""
        return inertial_time(self.scene.geometry.powder_radius, self.scene.powder.rho0, p_m)

    def time_cap(self, pulse: Load, t_nat: float | None = None) -> float:
        """The run's cap in time (s): ``max(MAX_PERIODS T, 1e4 t_nat)`` (``sin2``; so that very short
        periods still get the inertial times the motion needs), a trace's duration plus ``1e4 t_nat``
        (after its last point the body stops within a few inertial times), ``1e4 t_nat`` (step);
        with ``max_periods`` given, ``max_periods T`` (not a step: the caller asked for a cap in
        periods, of a trace's first hump). ``t_nat``: the inertial time at ``pulse.p_m`` if known."""
        t_nat = self.t_nat(pulse.p_m) if t_nat is None else t_nat
        if pulse.shape == STEP:
            return 1e4 * t_nat
        if self._periods_only:
            return pulse.T * self.max_periods
        if pulse.shape == SIN2:
            return max(pulse.T * MAX_PERIODS, 1e4 * t_nat)
        return duration(pulse) + 1e4 * t_nat

    def first_step(self, pulse: Load, t_nat: float | None = None) -> float:
        """The first step of a run (s): ``1e-2 min(T, t_nat)``, ``1e-2 t_nat`` under a step."""
        t_nat = self.t_nat(pulse.p_m) if t_nat is None else t_nat
        return 1e-2 * (t_nat if pulse.shape == STEP else min(pulse.T, t_nat))

    @checked_pulse
    def run(self, pulse: Load | None = None) -> kernel.End:
        """Kernel run under ``pulse`` (a :data:`lumped.pulse.Load`; default :attr:`pulse`, the
        scene's); returns its
        :data:`lumped.kernel.End` (``attempts``: the run's step attempts, also :attr:`steps`).

        The run is capped in time (:meth:`time_cap`; ``t_nat = R0 sqrt(rho0/p_m)``) and at
        ``max_steps`` step attempts; either ends it as
        ``"time_cap"``. The compiled loop returns every :data:`CHUNK` steps, so Ctrl-C
        (``KeyboardInterrupt``, also when Python raises it inside numba's return path, where it
        comes out as a ``SystemError``) stops a long run within a fraction of a second. A run that meets a
        non-finite acceleration, or a step below round-off while moving, raises
        ``FloatingPointError`` (never a silent NaN)."""
        return self._run(self.pulse if pulse is None else pulse, False)[0]

    def _setup(self, pulse, record):
        """``(pulse, control, start state)`` of a run under ``pulse`` as the kernel takes them
        (plain tuples of :data:`lumped.pulse.Load`, :data:`lumped.kernel.Control`,
        :data:`lumped.kernel.State`: :func:`lumped.kernel.run_from_python`), kept for the last
        bundle run (a sweep or a benchmark runs one bundle again and again)."""
        last = self._last_setup
        if last[0] is pulse and last[1] == record:
            return last[2]
        p_m = pulse.p_m
        t_nat = inertial_time(self.par.R0, self.rho0, p_m)
        h0 = self.first_step(pulse, t_nat)
        ctl = (self.time_cap(pulse, t_nat), h0, 1e-13 * h0, self.rtol, math.sqrt(p_m / self.rho0),
               self.creep_fraction, record)  # kernel.Control's fields
        st = (0.0, self.par.R0, 0.0, h0, 0, self.par.R0, 0)  # kernel.State's: at rest at R0
        self._last_setup = (pulse, record, (tuple(pulse), ctl, st))
        return self._last_setup[2]

    def _run(self, pulse, record):
        """:meth:`run`, and the trajectory ``(n, 3)`` (``t, R, v``) when ``record``."""
        p_m = pulse.p_m
        plain, ctl, st = self._setup(pulse, record)
        par = self._par_plain
        buf, n, steps = np.empty((1024 if record else 1, 3)), 0, 0
        while True:
            budget = min(CHUNK, self.max_steps - steps)
            with plain_interrupt():  # Ctrl-C inside numba's return path: a plain KeyboardInterrupt
                end, st, buf, n = kernel.run_from_python(plain, par, ctl, st, buf, n, budget)
            steps += end.attempts
            if end.code != kernel.END_MORE:
                break
            if steps >= self.max_steps:
                end = end._replace(code=kernel.END_CAP, impact_speed=0.0)
                break
        self.steps = steps
        if end.attempts != steps:
            end = end._replace(attempts=steps)
        if end.code == kernel.END_FAILED:
            raise FloatingPointError(f"lumped model: the integration failed (non-finite acceleration or a "
                                     f"step below round-off) at t = {end.t_end * 1e6:.6g} us, "
                                     f"R = {end.R_end * 1e3:.6g} mm "
                                     f"(p_m = {p_m:.6g} Pa, T = {pulse.T:.6g} s; {self.scene.title})")
        return end, buf[:n]

    def theta_end(self, end: kernel.End) -> float:
        """The end porosity of a run that ended by ``end`` (eq. (6); 0 at zero porosity)."""
        if end.code == kernel.END_ZERO:
            return 0.0
        g, pw = self.scene.geometry, self.scene.powder
        with interpreted():
            return max(float(theta_of_R(end.R_end, g.rod_radius, g.powder_radius, pw.theta0)), 0.0)

    def rho_end(self, end: kernel.End) -> float:
        """The end density of a run that ended by ``end`` (kg/m^3)."""
        return self.scene.powder.rho_max * (1.0 - self.theta_end(end))

    def _end_state(self, pulse):
        e, traj = self._run(pulse, True)
        g, pw = self.scene.geometry, self.scene.powder
        t, R = traj[:, 0].copy(), traj[:, 1].copy()
        with interpreted():  # array laws: numpy
            theta = np.maximum(theta_of_R(R, g.rod_radius, g.powder_radius, pw.theta0), 0.0)
        theta_end = self.theta_end(e)
        rho_end = pw.rho_max * (1.0 - theta_end)
        end = {"rho_end": rho_end, "theta_end": theta_end, "reached_zero": e.code == kernel.END_ZERO,
               "impact_speed": float(e.impact_speed), "t_end": float(e.t_end), "stops": int(e.stops),
               "ended_by": ENDED_BY[e.code],
               "t_compacted": t_compacted(np.append(t, e.t_end),
                                          np.append(pw.rho_max * (1.0 - theta), rho_end))}
        bad = [k for k, v in end.items() if isinstance(v, float) and not math.isfinite(v)]
        if bad:  # never a silent inf or NaN (exit 1 in the CLIs)
            what = ", ".join(f"{k} = {end[k]}" for k in bad)
            raise FloatingPointError(f"lumped model: the end state is not finite ({what}; "
                                     f"p_m = {pulse.p_m:.6g} Pa, T = {pulse.T:.6g} s; {self.scene.title})")
        return end, t, R, traj[:, 2].copy(), theta

    @checked_pulse
    def summary(self, pulse: Load | None = None) -> dict:
        """The end state's JSON dict (as :meth:`LumpedResult.summary`) under ``pulse`` (default the
        scene's) without building the trajectory's pressures (what a sweep needs, at a fraction
        of :meth:`result`'s cost)."""
        return self._end_state(self.pulse if pulse is None else pulse)[0]

    @checked_pulse
    def result(self, pulse: Load | None = None) -> LumpedResult:
        """A :class:`LumpedResult` with the trajectory, under ``pulse`` (default the scene's)."""
        pulse = self.pulse if pulse is None else pulse
        end, t, R, v, theta = self._end_state(pulse)
        g = self.scene.geometry
        with interpreted(not numba_loaded()):  # the trajectory's pressures (one compiled call if numba is in)
            pc = pressures(t, pulse)
        with interpreted():  # the array laws: numpy
            if g.has_shell:
                pcel = copper.p_c_el(R, R_c_of_R(R, g.powder_radius, g.shell_radius), g.powder_radius)
            else:
                pcel = np.zeros_like(R)
            with np.errstate(divide="ignore", invalid="ignore"):
                pel = np.where(theta > 0, p_el(np.maximum(theta, 1e-300), R, g.rod_radius,
                                               self.path.tau0(theta)), np.inf)
        return LumpedResult(**end, t=t, R=R, v=v, theta=theta, p_c=pc, p_el=pel, p_c_el=pcel,
                            Gamma0=self.path.Gamma0(theta),
                            validity_of=self.validity(pulse, end["ended_by"]))

    @checked_pulse
    def validity(self, pulse: Load | None = None, ended_by=None):
        """The :class:`lumped.validity.Validity` of a run under ``pulse`` (default the scene's) that
        ended by ``ended_by``, as a callable that works it out (the atlas read once per process; a
        few array operations; picklable)."""
        import functools

        from .validity import validity

        pulse = self.pulse if pulse is None else pulse
        return functools.partial(validity, self.scene, pulse.p_m, pulse.T, ended_by=ended_by)


def solve(scene: Scene, **options: Any) -> LumpedResult:
    """Run the lumped model of ``scene`` (eqs. (1)-(10) of docs/model.md) to its end.

    Parameters
    ----------
    scene : Scene
        A validated scene (:func:`lumped.scene.load_scene`).
    **options
        ``rtol``, ``creep_fraction``, ``max_periods``, ``theta_switch``, ``max_steps``, checked as
        :class:`Prepared` checks them (an unknown one raises ``InputError``).

    Returns
    -------
    LumpedResult
        The end state (``rho_end`` in kg/m^3, ``theta_end``, ``ended_by``, ``t_end``,
        ``impact_speed`` ...) and the trajectory (``t``, ``R``, ``v``, ``theta`` ...), SI units.

    Examples
    --------
    >>> import lumped
    >>> r = lumped.solve(lumped.load_scene("scenes/default.toml"))
    >>> print(f"rho_end {r.rho_end:.1f} kg/m^3, theta_end {r.theta_end:.4f}, ended_by {r.ended_by}")
    rho_end 2908.2 kg/m^3, theta_end 0.2054, ended_by rest
    """
    unknown = sorted(set(options) - {"rtol", "creep_fraction", "max_periods", "theta_switch", "max_steps"})
    if unknown:
        raise InputError(f"solve: unknown option(s) {', '.join(unknown)}; options: rtol, creep_fraction, "
                         "max_periods, theta_switch, max_steps")
    return Prepared(scene, **options).result()
