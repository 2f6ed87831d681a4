"""When an FE run ends (docs/fem.md, "End of a run").

The quantity compared with the lumped model is the powder's unloaded density
(:func:`fem.result.unloaded_density`), so the rule is on it:

- ``"rest"``: over one whole window, the unloaded density changed by less than ``fem.rest_tol``
  (relative, default 1e-4), in more than one step. Under ``sin2`` the window is a period of the
  pulse (a zero of ``p_c`` to the next, ``k T .. (k+1) T``), or as many whole periods as span
  :func:`window_span` when the pulse is shorter (:func:`window`); under a trace the same in its
  time scale ``T`` (its first hump's duration), and only a window after the trace's end counts
  (:func:`load_end`: the load is over); the elastic ringing of compact
  and shell after the compaction goes on undamped and may still yield a point a little without
  changing the answer. Under a ``step`` (the pressure never returns to zero) the window is that
  span itself and the compaction's motion must also have ceased: the largest kinetic energy in
  the window below :data:`KINETIC_REST` of the work, or no longer decaying from one window to the
  next (:data:`KINETIC_PLATEAU`: the undamped ringing under the constant load is what moves).
  ``rho_end`` is the unloaded density there too; ``rho_loaded`` the density under the load.
- ``"recompacting"``: an endless undamped ``sin2`` train whose per-period gain does not fall below
  ``rest_tol`` (:class:`EndRule`), with the measured rate (``recompaction_rate``) and, when the
  gains decay geometrically, their extrapolated limit (``rho_limit``). A damped train
  (``decrement < 1``) comes to rest: its humps, and so their recompaction, die away.
- ``"zero_porosity"``: the unloaded density within 1e-3 of ``rho_max``
  (:func:`fem.result.reached_zero_porosity`; a criterion on every point could hang on one
  element, ``Psi ~ 1/theta``), entered during the run (:func:`fem.result.zero_porosity_sum`: an
  end rule ends only a run that moved).
- ``"time_cap"``: a safety net only, at ``fem.t_max`` or else :func:`time_cap`, which lies beyond
  the time the lumped model needs to come to rest in the same scene.

A field model cannot follow the lumped model's creep through millions of periods (docs/model.md):
where the lumped run ends by ``creep`` the FE is compared on a finite pulse train
(``pulse.cycles``). Under an endless train the elastic compact springs back between humps and
every later hump recompacts it a little (docs/fem.md, "Recompaction under a pulse train"): the
run ends by rest once a window's gain falls below ``rest_tol``, or as ``"recompacting"`` with the
measured rate when the gains do not fall (:class:`EndRule`, :func:`recompaction`), never silently
by the cap.
"""
import math
from dataclasses import dataclass

import numpy as np

from lumped.pulse import SHAPES, SIN2, STEP, TRACES, duration, endless, envelope_end

from .result import unloaded_density

#: Kinetic energy (fraction of the work of ``p_c``) below which motion has ceased (step pulse).
KINETIC_REST = 1e-2
#: ... or the largest kinetic energy of a window at least this fraction of the previous window's:
#: it no longer decays, what moves is the elastic ringing under the constant load (undamped; in a
#: nearly dense compact it carries more than KINETIC_REST of the work, there being little plastic
#: work to compare with).
KINETIC_PLATEAU = 0.8
#: The cap is at least this many times the lumped model's time to rest.
CAP_OVER_LUMPED = 10.0
#: Elastic transit times of the powder a window spans at least (the compaction front's
#: reverberations between rod and shell, and the creep of a train of short pulses, are measured
#: over that many).
WINDOW_TRANSITS = 5.0
#: ... and round trips of the whole radius (inward through shell and powder and back out to the
#: free surface): an echo of the load trapped in a thick shell returns once per round trip, so a
#: window at least that long sees every echo come back.
WINDOW_ROUND_TRIPS = 1.0


def window_span(model):
    """The least time a rest window spans: :data:`WINDOW_TRANSITS` elastic transit times of the
    powder or :data:`WINDOW_ROUND_TRIPS` round trips of the whole radius, whichever is longer.
    The window follows the powder, whose unloaded density is what the rule judges, unless a thick
    shell's echoes take longer to come back."""
    tau = model.element_transit_times()
    powder = WINDOW_TRANSITS * float(np.sum(tau[model.powder]))
    return max(powder, WINDOW_ROUND_TRIPS * 2.0 * float(np.sum(tau)))


def window(model):
    """The window over which rest is judged: whole periods ``k T`` spanning at least
    :func:`window_span` (one period unless the pulse is shorter than that; a 0.5 us train compacts
    by creeping over many periods, each changing the density by less than ``rest_tol``), or that
    span itself under a step."""
    span = window_span(model)
    T = model.pulse.T
    if model.pulse.shape == STEP:
        return span
    if not math.isfinite(span):  # a broken model: the run reports it at its first step
        return T
    return T * max(1, math.ceil(span / T - 1e-9))


#: The compiled codes of the trace shapes.
TRACE_CODES = tuple(SHAPES[s] for s in TRACES)
#: Rest windows the cap spans at least (rest is first possible at the end of the second).
CAP_WINDOWS = 3
#: A damped train or a trace counts as over once its pressure stays below this fraction of
#: ``p_m``: a thousandth of the pressure moves the compact elastically only (a trace's quiet tail,
#: a scope's record after the pulse, then costs no run time).
ENVELOPE_FLOOR = 1e-3


def load_end(model):
    """When the pulse is over (s): a finite train's ``cycles T``; a damped train's first period
    whose envelope is below :data:`ENVELOPE_FLOOR`, a trace's first point after which its pressure
    stays below it (:func:`lumped.pulse.envelope_end`); ``inf`` for the undamped endless train and
    a step."""
    pulse = model.pulse
    if pulse.shape in TRACE_CODES or (pulse.shape == SIN2 and pulse.ln_decrement < 0.0):
        return envelope_end(pulse, ENVELOPE_FLOOR)
    return duration(pulse)


def default_time_cap(model):
    """The cap from the pulse alone: 100 transit times (step), 30 periods after the pulse's end
    (:func:`load_end`: a finite or damped train), 30 time scales ``T`` after a trace's end,
    30 periods (endless); at least :data:`CAP_WINDOWS` rest windows (after a trace's end: a window
    of many periods, a thick shell's, could otherwise exceed 30 periods and leave the cap as the
    only end), under an endless train as many as :class:`EndRule` may need to judge a
    recompaction."""
    pulse = model.pulse
    if pulse.shape == STEP:
        return max(100.0 * model.transit_time(), CAP_WINDOWS * window(model))
    if endless(pulse):
        # as many windows as the recompaction rule may need (its fit judged from the end of window
        # FIT_WINDOWS + 1 on, going on while it foresees rest within MORE_WINDOWS more)
        return max(30.0 * pulse.T, (FIT_WINDOWS + 1 + MORE_WINDOWS) * window(model))
    end = load_end(model)
    if pulse.shape in TRACE_CODES:
        return end + max(30.0 * pulse.T, CAP_WINDOWS * window(model))
    return max(end + 30.0 * pulse.T, CAP_WINDOWS * window(model))


def expected_end(model, lumped, t_max):
    """When a run is expected to end, for its cost estimate (:mod:`fem.cost`; the cap
    ``t_max`` bounds it): the lumped model's end (rest or zero porosity) delayed by the load's
    transit of the whole radius (the lumped shell is rigid), or a finite train's last period or a
    trace's last point if later, then the rest of that window and one more, the window that sees no
    change; an endless train (damped or not) at least the windows :class:`EndRule` needs to judge a
    recompaction or its end. Without a lumped end to go by, the cap."""
    if lumped is None or lumped.ended_by not in ("rest", "zero_porosity") or not math.isfinite(lumped.t_end):
        return t_max
    t = lumped.t_end + model.transit_time()
    pulse = model.pulse
    if pulse.shape in TRACE_CODES or (pulse.shape == SIN2 and math.isfinite(pulse.cycles)):
        t = max(t, load_end(model))
    w = window(model)
    windows = math.floor(t / w) + 2
    if pulse.shape == SIN2 and not math.isfinite(pulse.cycles):
        windows = max(windows, FIT_WINDOWS + 1)
    return min(windows * w, t_max)


def time_cap(model, settings, lumped=None):
    """``fem.t_max`` if set, else the larger of :func:`default_time_cap` and
    :data:`CAP_OVER_LUMPED` times the lumped end time (``t_end``) when the lumped result ``lumped``
    (of the same scene, solved by the caller: :func:`fem.plan.prepare`) ended by rest or zero porosity; a
    creeping or capped lumped run, or none, does not set the cap."""
    if settings.t_max is not None:
        return settings.t_max
    cap = default_time_cap(model)
    if lumped is not None and lumped.ended_by in ("rest", "zero_porosity") and math.isfinite(lumped.t_end):
        cap = max(cap, CAP_OVER_LUMPED * lumped.t_end)
    return cap


#: Per-window gains fitted when judging whether a train is still recompacting the compact.
FIT_WINDOWS = 3
#: A run whose fitted gains would fall below ``rest_tol`` within this many more windows goes on.
MORE_WINDOWS = 5
#: Fitted decay above which the gains are growing (the compaction itself still under way, e.g. a
#: load arriving late through a thick shell), not a steady recompaction: the run goes on.
GROWTH_MAX = 2.0
#: The limit of the gains' geometric series is reported only when each window's gain is at most
#: this fraction of the previous one's (nearer 1, ``1 / (1 - q)`` makes the limit ill-conditioned).
DECAY_EXTRAPOLATE = 0.5


@dataclass(frozen=True)
class Recompaction:
    """What the last windows of an endless train say: ``rate``, the gain of the unloaded density
    per period (relative, signed) over the last window; ``decay``, the ratio of one window's gain
    to the previous one fitted over the last :data:`FIT_WINDOWS` (None with fewer windows);
    ``windows_to_rest``, how many more windows the fitted decay needs to bring a window's gain
    below ``rest_tol`` (``inf`` if the gains do not decay); ``rho_limit``, the unloaded density the
    geometric series of the fitted gains tends to (None unless the last gains decrease
    monotonically with ``decay`` at most :data:`DECAY_EXTRAPOLATE`: only then is an extrapolation
    worth reporting)."""

    rate: float
    decay: float | None
    windows_to_rest: float
    rho_limit: float | None


def recompaction(rho, gains, periods_per_window, rest_tol):
    """:class:`Recompaction` of a run at unloaded density ``rho`` whose windows gave ``gains``
    (relative changes of the unloaded density, oldest first): a least-squares fit of
    ``log |gain|`` over the last :data:`FIT_WINDOWS` windows against the window index."""
    g = gains[-1]
    rate = (1.0 + g) ** (1.0 / periods_per_window) - 1.0
    if len(gains) < FIT_WINDOWS:
        return Recompaction(rate, None, math.inf, None)
    last = np.abs(np.asarray(gains[-FIT_WINDOWS:], dtype=float))
    slope = float(np.polyfit(np.arange(FIT_WINDOWS), np.log(np.maximum(last, 1e-300)), 1)[0])
    q = math.exp(slope)
    if last[-1] < rest_tol:
        more = 0.0
    else:
        more = math.log(rest_tol / last[-1]) / slope if slope < 0.0 else math.inf
    limit = None
    if q <= DECAY_EXTRAPOLATE and np.all(np.diff(last) < 0.0):
        limit = rho * (1.0 + g * q / (1.0 - q))
    return Recompaction(rate, q, max(more, 0.0), limit)


class EndRule:
    """The end test at the end of each window (docs/fem.md, "End of a run", "Recompaction under a
    pulse train"). State: the unloaded density and step count at the start of the current window,
    the largest kinetic energy sampled in it, the gains of the windows so far.

    :meth:`check` returns ``"rest"`` (the window's gain below ``rest_tol``, in more than one
    step; under a step pulse, motion ceased too; under a trace, a window after its end),
    ``"recompacting"`` (an endless undamped ``sin2`` train
    gaining at least ``rest_tol`` per period, whose gains, fitted over the last
    :data:`FIT_WINDOWS` windows after the first, are steady or decaying (a fitted ratio at most
    :data:`GROWTH_MAX`) but would not fall below ``rest_tol`` within :data:`MORE_WINDOWS` more
    windows: every later hump keeps
    recompacting the elastic compact, a physical effect the rigid-plastic lumped model leaves
    out; :attr:`recompaction` holds the measured rate) or None (go on). A window of many short
    periods whose gain is above ``rest_tol`` but each period's below is the slow creep of a train
    of short pulses, which ends by rest (or the cap), not as recompaction."""

    def __init__(self, model, rest_tol):
        self.model = model
        self.rest_tol = rest_tol
        self.window = window(model)
        self.next_check = self.window
        pulse = model.pulse
        self.periods_per_window = self.window / pulse.T if pulse.shape == SIN2 else None
        self.endless = endless(pulse)
        self.rest_from = load_end(model) if pulse.shape in TRACE_CODES else 0.0  # a window starting here
        self.gains = []
        self.recompaction = None
        self._rho = None
        self._steps = 0
        self._kinetic = 0.0  # largest kinetic energy observed in the window
        self._kinetic_before = math.inf  # the same in the previous window

    def observe(self, kinetic):
        """A sample of the kinetic energy within the current window."""
        self._kinetic = max(self._kinetic, kinetic)

    def start(self, theta, steps):
        self._rho = unloaded_density(self.model, theta)
        self._steps = steps

    def check(self, theta, steps, kinetic, work):
        """At the end of a window: ``"rest"``, ``"recompacting"`` or None; starts the next window."""
        self.observe(kinetic)
        rho = unloaded_density(self.model, theta)
        gain = (rho - self._rho) / rho
        self.gains.append(gain)
        if self.periods_per_window is not None:
            self.recompaction = recompaction(rho, self.gains[1:] or self.gains, self.periods_per_window,
                                             self.rest_tol)
        rest = abs(gain) < self.rest_tol and steps - self._steps > 1 and \
            self.next_check - self.window >= self.rest_from * (1.0 - 1e-12)
        if rest and self.model.pulse.shape == STEP:
            rest = (self._kinetic <= KINETIC_REST * max(work, 1e-300)
                    or self._kinetic >= KINETIC_PLATEAU * self._kinetic_before)
        self._rho, self._steps, self._kinetic_before, self._kinetic = rho, steps, self._kinetic, 0.0
        self.next_check += self.window
        if rest:
            return "rest"
        rc = self.recompaction
        if (self.endless and len(self.gains) > FIT_WINDOWS and abs(rc.rate) >= self.rest_tol
                and rc.decay <= GROWTH_MAX and rc.windows_to_rest > MORE_WINDOWS):
            return "recompacting"
        return None
