"""What lumped runs cost, before they run: the steps of one run from its period's ratio to the
motion's inertial time (:func:`run_steps`), and a run's cost in typical runs (:func:`run_weight`),
with which the searches' estimates (:mod:`lumped.design`, :mod:`lumped.design_chart`) count what
their runs cost rather than how many there are.

The steps of a ``sin2`` run, measured on four scenes (the default; no shell; no rod and a 10 mm
shell; alpha-AM) at 0.1 to 3 GPa over periods from 1e-5 to 1e5 inertial times
``t_in = R0 sqrt(rho0/p_m)``: some 15-60 when the period is near the inertial time; up to
``20 t_in / T`` for short periods (every period is resolved over the few inertial times the motion
takes: 6.9e5 steps at ``T = 1e-5 t_in``); and for long periods, where an endless train creeps towards
the quasi-static state one period at a time, up to ``5 (T / t_in)^0.92`` (6.6e4 at ``1e5 t_in``;
1.3e7 steps, 30-55 s, at ``4e7 t_in``). :func:`run_steps` is the sum of the three, an upper estimate
within a factor of a few (``tests/test_estimates.py`` holds it to the steps taken).
"""
from .sections import inertial_time

#: The steps of a typical run (a period within a decade of the inertial time): the unit of
#: :func:`run_weight`.
TYPICAL_STEPS = 100.0


def run_steps(scene, p_m, T):
    """An upper estimate of the steps of the run of ``scene`` at amplitude ``p_m`` (Pa) and period
    ``T`` (s) (see the module; a step pulse: a typical run)."""
    if scene.pulse.shape != "sin2":
        return TYPICAL_STEPS
    ratio = T / inertial_time(scene.geometry.powder_radius, scene.powder.rho0, p_m)
    return 30.0 + 20.0 / ratio + 5.0 * ratio ** 0.92


def run_weight(scene, T, amplitudes=None):
    """The cost of one run at period ``T`` in typical runs (at least 1): the most :func:`run_steps`
    over ``amplitudes`` (default: those a design's searches meet, from a tenth of the scene's
    amplitude to ten times it) over :data:`TYPICAL_STEPS`."""
    p = scene.pulse.amplitude
    amplitudes = (0.1 * p, p, min(10.0 * p, 1e12)) if amplitudes is None else amplitudes
    return max(1.0, max(run_steps(scene, a, T) for a in amplitudes) / TYPICAL_STEPS)
