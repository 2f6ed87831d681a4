"""The automatic choice of the integrator, ``fem.integrator = "auto"`` (docs/fem.md, "Time integration":
"the default picks the cheaper one for the scene"; "refining the mesh must never change the
integrator into a less accurate one").

The choice is by cost at equal error, on the scene's own mesh and pulse. The explicit run is the
reference of its mesh (its step, set by stability, is far below what accuracy needs). The implicit
run matches it only with a step that resolves (:func:`equal_error_steps`, constants measured by
``benchmarks/bench_auto.py``):

- the pulse in time: its ``rho_end`` error in the step, ``C / N^p`` with ``N`` steps per period
  (:data:`TIME_ERROR`), within :data:`RHO_TOL`;
- the compaction front in space: the powder moves at most ``1 /`` :data:`FRONT_STEPS` of its
  smallest element per step (the lumped model's peak speed ``v``: ``N >= FRONT_STEPS T v / h_min``).
  A finer mesh needs a proportionally shorter implicit step, so refining never makes the implicit
  integrator's answer worse: it makes it dearer, until the explicit one is the cheaper;
- the elastic waves: the implicit integrator damps the waves it does not resolve (HHT), which is
  harmless only when the pulse is long against the elastic round trip of the whole radius, ``T >=``
  :data:`QUASI_STATIC` ``x 2 t_transit``; else the explicit integrator is taken whatever the cost.
  A trace counts by its fastest rise as well (:func:`load_time`): a sharp rise within a long pulse
  is a sudden load, whose waves the implicit integrator would damp;
- a trace's rise in time: the implicit integrator takes a trace's pressure at its step ends, so
  its step is at most 1 / :data:`RISE_STEPS` of the trace's fastest rise by half its peak
  (:func:`implicit_max_step`; a ``fem.dt`` too, and ``"implicit"`` forced: a sharp rise then costs
  many steps, and a run estimated beyond the limits is refused, :mod:`fem.cost`).

Then each run's work (:func:`fem.cost.estimate_model`: steps to the expected end times
:func:`fem.cost.step_cost`) decides. ``"explicit"`` and ``"implicit"`` force one (the implicit
at ``fem.dt``, else ``T/400``).
"""
import dataclasses
import math

import numpy as np

from lumped.pulse import SIN2, STEP, rise_time

from .end_rule import default_time_cap, window

#: Equal error (docs/fem.md, "Accuracy of the implicit integrator"): an integrator is as accurate
#: as the explicit one on the same mesh when its ``rho_end`` is within RHO_TOL (relative) and its
#: porosity at the rod (``theta_min``) within THETA_TOL of the explicit's.
RHO_TOL = 1e-3
THETA_TOL = 5e-3
#: The implicit integrator's ``rho_end`` error in the step: ``C / N^p`` at ``N`` steps per period,
#: ``(C, p)``: first order (the return mapping's backward Euler), ``C`` an upper bound of
#: ``N |error|`` against the explicit run of the same mesh over the steps and meshes that
#: benchmarks/bench_auto.py measures (with some room: docs/results.md, section 7).
TIME_ERROR = (0.4, 1.0)
#: Implicit steps in which the compaction front may cross the smallest powder element at the
#: lumped model's peak speed (benchmarks/bench_auto.py: on the pulses the implicit integrator is
#: trusted with, the porosity at the rod stays within THETA_TOL of the explicit run's on every
#: mesh measured when the front crosses an element in about one step).
FRONT_STEPS = 1.0
#: The pulse period over the elastic round trip of the whole radius below which the implicit
#: integrator's damping of unresolved waves changes the answer (the elastic rebound and the
#: recompaction it drives).
QUASI_STATIC = 100.0


def element_transit_time(model):
    """The smallest elastic transit time ``h_e / c_e`` of an element, initial state, s."""
    return float(np.min(model.element_transit_times()))


def _period(model):
    """The pulse's period or time scale (:data:`lumped.pulse.Load`'s ``T``; the rest window under a step)."""
    return window(model) if model.pulse.shape == STEP else model.pulse.T


#: Implicit steps over a trace's fastest rise by half its peak (:func:`lumped.pulse.rise_time`),
#: at least. Binding only for sharp rises: a hump of sin^2 rises so in T/6, 67 steps of the
#: default T/400 (measured on the default scene under a 1 ns rise to 0.5 GPa: at T/400 the implicit
#: rho_end 0.04 % below the explicit one, its energy residual 8e-4; at 5 ns 0.009 %, 8e-8).
RISE_STEPS = 4
#: A ``sin2`` period holds six of its rises by half the peak (:func:`lumped.pulse.rise_time`:
#: ``T/6``): a trace's fastest rise counts as a pulse of six times its length (:func:`load_time`).
RISES_PER_PERIOD = 6.0


def is_trace(model):
    return model.pulse.shape not in (SIN2, STEP)


def load_time(model):
    """The time the load changes over, which the quasi-static test of the implicit integrator
    weighs against the elastic round trip: the period (the rest window under a step), for a trace
    also :data:`RISES_PER_PERIOD` times its fastest rise (a sampled sin^2 trace: its period)."""
    period = _period(model)
    if is_trace(model):
        period = min(period, RISES_PER_PERIOD * rise_time(model.pulse))
    return period


def implicit_max_step(model):
    """The longest implicit step: :func:`max_step`, for a trace at most 1 / :data:`RISE_STEPS` of
    its fastest rise by half its peak (the implicit integrator takes the pressure at its step
    ends: a longer step would jump the rise)."""
    dt = max_step(model)
    if is_trace(model):
        dt = min(dt, rise_time(model.pulse) / RISE_STEPS)
    return dt


def equal_error_steps(model, v_peak):
    """Implicit steps per period (the rest window under a step) for the explicit run's accuracy on
    this mesh (see the module), or None where the implicit integrator is not trusted at any step
    (a pulse short against the elastic round trip)."""
    period = _period(model)
    if load_time(model) < QUASI_STATIC * 2.0 * model.transit_time():
        return None
    C, p = TIME_ERROR
    n_time = (C / RHO_TOL) ** (1.0 / p)
    pw = model.powder
    h = model.r0[model.left + 1] - model.r0[model.left]
    h_min = float(h[pw].min()) if pw.any() else float(h.min())
    return max(n_time, FRONT_STEPS * period * v_peak / h_min)


@dataclasses.dataclass(frozen=True)
class Choice:
    """What ``"auto"`` weighed: the explicit and implicit work to the expected end (explicit
    element-steps), the implicit steps per period at equal error (None: not trusted), the choice."""

    integrator: str
    explicit_work: float
    implicit_work: float
    implicit_steps_per_period: float | None


def weigh(model, settings, t_expected, v_peak=0.0, dt_max=math.inf, theta_end=0.0):
    """The :class:`Choice` of ``"auto"`` for ``model`` expected to run until ``t_expected``
    (``v_peak``, ``theta_end``: the lumped model's peak speed and end porosity)."""
    from .cost import estimate_model

    ex = estimate_model(model, settings, "explicit", t_expected, dt_max=dt_max, v_peak=v_peak,
                        theta_end=theta_end).work
    N = equal_error_steps(model, v_peak)
    if N is None:
        return Choice("explicit", ex, math.inf, None)
    dt = min(_period(model) / N, dt_max, implicit_max_step(model))
    im = estimate_model(model, settings, "implicit", t_expected, dt=dt).work
    return Choice("implicit" if im < ex else "explicit", ex, im, N)


#: Fewest steps per pulse period (rest window under a step) either integrator takes.
MIN_STEPS_PER_WINDOW = 20


def max_step(model):
    """The longest step either integrator takes: 1/:data:`MIN_STEPS_PER_WINDOW` of the pulse period
    (of the rest window under a step)."""
    return _period(model) / MIN_STEPS_PER_WINDOW


def implicit_dt(model, settings):
    """The implicit step: ``fem.dt``, else ``T/400`` (the pulse's time scale) or 1/100 of the rest
    window (step)."""
    if settings.dt is not None:
        return settings.dt
    return window(model) / 100.0 if model.pulse.shape == STEP else model.pulse.T / 400.0


def resolve(model, settings, integrator=None, t_expected=None, v_peak=0.0, theta_end=0.0):
    """``(integrator, settings)`` of a run: ``integrator or settings.integrator``, and for
    ``"auto"`` the :func:`weigh` choice (to ``t_expected``, default the pulse's default cap), the
    settings then with the implicit step at equal error (``fem.dt`` when set instead)."""
    asked = integrator or settings.integrator
    if asked != "auto":
        return asked, settings
    t_expected = default_time_cap(model) if t_expected is None else t_expected
    choice = weigh(model, settings, t_expected, v_peak, max_step(model), theta_end)
    if choice.integrator == "implicit" and settings.dt is None:
        dt = min(_period(model) / choice.implicit_steps_per_period, implicit_max_step(model))
        settings = dataclasses.replace(settings, dt=dt)
    return choice.integrator, settings
