"""The automatic choice of the integrator, ``fem.integrator = "auto"`` (docs/fem.md, "Time integration").

The explicit integrator takes ``T / dt`` steps per pulse period, ``dt`` about the smallest elastic
transit time of an element, ``tau_min = min h_e / c_e`` (:func:`element_transit_time`); the
implicit one a fixed number (``T / 400``, a Newton solve each). ``"auto"`` picks the implicit
integrator when ``T / tau_min`` exceeds :data:`CROSSOVER`, measured where the implicit one becomes
the faster at equal error (within 1e-3 of the time-converged ``rho_end``):
``benchmarks/bench_integrators.py``, numbers in the README ("Integrators"). At equal error: the
implicit run it picks takes ``T /`` :data:`AUTO_STEPS_PER_PERIOD` unless ``fem.dt`` is set (the
default T/400 is 1.5e-3 to 4.6e-3 off, first order in the step).
"""
import dataclasses

import numpy as np

from lumped.pulse import SIN2

#: ``T / tau_min`` above which the implicit integrator is the faster at equal error: measured by
#: benchmarks/bench_integrators.py on the default geometry (200 + 20 elements), explicit faster at
#: T / tau_min = 18650 (T = 120 us), implicit at 38855 (250 us); geometric mean (README "Integrators").
CROSSOVER = 2.7e4
#: Implicit steps per period when "auto" picks the implicit integrator: T/1600 is within 1.1e-3 of
#: the converged rho_end from T = 29 us to 500 us (T/800: 2.2e-3), the step the crossover was measured at.
AUTO_STEPS_PER_PERIOD = 1600


def element_transit_time(model):
    """The smallest elastic transit time ``h_e / c_e`` of an element, initial state, s."""
    return float(np.min(model.element_transit_times()))


def choose_integrator(model, integrator="auto"):
    """``"explicit"`` or ``"implicit"``: ``integrator`` itself unless ``"auto"``; then implicit iff
    ``T / tau_min > CROSSOVER`` (a step pulse: its rest window in place of ``T``)."""
    if integrator != "auto":
        return integrator
    from .end_rule import window

    T = model.T if model.shape == SIN2 else window(model)
    return "implicit" if T / element_transit_time(model) > CROSSOVER else "explicit"


def resolve(model, settings, integrator=None):
    """``(integrator, settings)`` of a run: the integrator :func:`choose_integrator` gives for
    ``integrator or settings.integrator``, and the settings with ``dt = T /``
    :data:`AUTO_STEPS_PER_PERIOD` when ``"auto"`` picked the implicit one under a sin^2 pulse and
    ``fem.dt`` is unset."""
    asked = integrator or settings.integrator
    chosen = choose_integrator(model, asked)
    if asked == "auto" and chosen == "implicit" and settings.dt is None and model.shape == SIN2:
        settings = dataclasses.replace(settings, dt=model.T / AUTO_STEPS_PER_PERIOD)
    return chosen, settings
