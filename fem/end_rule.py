"""When an FE run ends (docs/fem.md, "End of a run").

The quantity compared with the lumped model is the powder's unloaded density
(:func:`fem.result.unloaded_density`), so the rule is on it:

- ``"rest"``: over one whole window, the unloaded density changed by less than ``fem.rest_tol``
  (relative, default 1e-4), in more than one step. Under ``sin2`` the window is a period of the
  pulse (a zero of ``p_c`` to the next, ``k T .. (k+1) T``), or as many whole periods as span five
  elastic transit times when the pulse is shorter (:func:`window`); the elastic ringing of compact and
  shell after the compaction goes on undamped and may still yield a point a little without
  changing the answer. Under a ``step`` (the pressure never returns to zero) the window is five
  elastic transit times of the whole radius and the compaction's motion must also have ceased:
  the largest kinetic energy sampled in the window below :data:`KINETIC_REST` of the work (the
  elastic ringing that stays, undamped, carries ~0.3 % of it on the default geometry; the
  compaction's motion 20-25 %). ``rho_end`` is the unloaded density there too; ``rho_loaded``
  the density under the load.
- ``"zero_porosity"``: the unloaded density within 1e-3 of ``rho_max``
  (:func:`fem.result.reached_zero_porosity`; a criterion on every point could hang on one
  element, ``Psi ~ 1/theta``).
- ``"time_cap"``: a safety net only, at ``fem.t_max`` or else :func:`time_cap`, which lies beyond
  the time the lumped model needs to come to rest in the same scene.

A field model cannot follow the lumped model's creep through millions of periods (docs/model.md):
where the lumped run ends by ``creep`` the FE is compared on a finite pulse train
(``pulse.cycles``); with an endless train it ends by rest once a period changes the unloaded
density by less than ``rest_tol``, or by the cap. An endless train on a shell thicker than one
period's elastic transit is refused (:func:`endless_train_refusal`).
"""
import math

import numpy as np

from lumped.pulse import SIN2, STEP

from .mesh import SHELL
from .result import unloaded_density

#: Kinetic energy (fraction of the work of ``p_c``) below which motion has ceased (step pulse).
KINETIC_REST = 1e-2
#: The cap is at least this many times the lumped model's time to rest.
CAP_OVER_LUMPED = 10.0
#: Elastic transit times of the whole radius a window spans at least.
WINDOW_TRANSITS = 5.0


def window(model):
    """The window over which rest is judged: whole periods ``k T`` spanning at least
    :data:`WINDOW_TRANSITS` elastic transit times (one period unless the pulse is shorter than
    that; a 0.5 us train compacts by creeping over many periods, each changing the density by less
    than ``rest_tol``), or that many transit times under a step."""
    transits = WINDOW_TRANSITS * model.transit_time()
    if model.shape == STEP:
        return transits
    if not math.isfinite(transits):  # a broken model: the run reports it at its first step
        return model.T
    return model.T * max(1, math.ceil(transits / model.T - 1e-9))


#: Rest windows the cap spans at least (rest is first possible at the end of the second).
CAP_WINDOWS = 3


def default_time_cap(model):
    """The cap from the pulse alone: 100 transit times (step), ``cycles + 30`` periods (a finite
    train), 30 periods (endless); at least :data:`CAP_WINDOWS` rest windows (a 1 m shell: its
    window of 38 periods exceeded 30 periods, and the run could only end by the cap)."""
    if model.shape == STEP:
        return max(100.0 * model.transit_time(), CAP_WINDOWS * window(model))
    if math.isfinite(model.cycles):
        return max((model.cycles + 30.0) * model.T, CAP_WINDOWS * window(model))
    return max(30.0 * model.T, CAP_WINDOWS * window(model))


#: An endless train is refused when the shell's elastic transit time exceeds this many periods.
ECHO_PERIODS = 1.0


def endless_train_refusal(model):
    """Why the FE cannot bring an endless sin^2 train to rest on this model, or None.

    When the shell's elastic transit time exceeds the period (:data:`ECHO_PERIODS`), its echoes
    return under later pulses and the powder keeps compacting from window to window: measured on
    a 0.3 m shell (transit 62 us, T = 29 us), the unloaded density rose 2763, 2914, 3009, 3067,
    3110, 3144, 3175, 3199 kg/m^3 over eight 348 us windows, still +0.75 % per window at 3 ms. A
    finite train (``pulse.cycles``) comes to rest (one pulse: at 696 us)."""
    if model.shape != SIN2 or math.isfinite(model.cycles) or not (model.region == SHELL).any():
        return None
    shell = model.region == SHELL
    t_shell = float(np.sum(model.element_transit_times()[shell]))
    if t_shell <= ECHO_PERIODS * model.T:
        return None
    return (f"an endless pulse train with a shell whose elastic transit time ({t_shell * 1e6:.3g} us) "
            f"exceeds the period ({model.T * 1e6:.3g} us) does not come to rest in the FE model (the shell's "
            f"echoes keep compacting the powder under later pulses); set pulse.cycles")


def time_cap(model, settings, lumped=None):
    """``fem.t_max`` if set, else the larger of :func:`default_time_cap` and
    :data:`CAP_OVER_LUMPED` times ``lumped.t_end`` when the lumped result ``lumped`` (of the same
    scene, solved by the caller: :func:`fem.plan.prepare`) ended by rest or zero porosity; a
    creeping or capped lumped run, or none, does not set the cap."""
    if settings.t_max is not None:
        return settings.t_max
    cap = default_time_cap(model)
    if lumped is not None and lumped.ended_by in ("rest", "zero_porosity") and math.isfinite(lumped.t_end):
        cap = max(cap, CAP_OVER_LUMPED * lumped.t_end)
    return cap


class EndRule:
    """The rest test at the end of each window (state: the unloaded density and step count at
    the start of the current window)."""

    def __init__(self, model, rest_tol):
        self.model = model
        self.rest_tol = rest_tol
        self.window = window(model)
        self.next_check = self.window
        self._rho = None
        self._steps = 0
        self._kinetic = 0.0  # largest kinetic energy observed in the window

    def observe(self, kinetic):
        """A sample of the kinetic energy within the current window."""
        self._kinetic = max(self._kinetic, kinetic)

    def start(self, theta, steps):
        self._rho = unloaded_density(self.model, theta)
        self._steps = steps

    def check(self, theta, steps, kinetic, work):
        """At the end of a window: at rest? Starts the next window either way."""
        self.observe(kinetic)
        rho = unloaded_density(self.model, theta)
        change = abs(rho - self._rho) / rho
        rest = change < self.rest_tol and steps - self._steps > 1
        if rest and self.model.shape == STEP:
            rest = self._kinetic <= KINETIC_REST * max(work, 1e-300)
        self._rho, self._steps, self._kinetic = rho, steps, 0.0
        self.next_check += self.window
        return rest
