"""The threshold amplitude ``p_m0(T)`` of Fig. 1 (docs/model.md): the smallest amplitude from which
the compact reaches zero porosity (and so, above it, an elastic impact).

Found by bracketing and bisection of the boolean "reaches zero porosity" in ``p_m`` (geometric
midpoints), to a requested relative tolerance (:func:`least_amplitude`, the search itself, which
the FE's own threshold uses too). For shape ``"step"`` the amplitude is ``p_m``
(the step is ``p_m/2``), the ``T -> 0`` limit of the periodic pulse.
"""
import math
from typing import Protocol

from base.checks import Number
from base.errors import InputError, RunFailed

from . import kernel
from .pulse import Load, with_scales
from .scene import Scene
from .sections import AMPLITUDE, AMPLITUDE_MAX, check_pulse
from .solver import Prepared


class Runs(Protocol):
    """What the search runs: a :class:`lumped.solver.Prepared`, or a wrapper of one with its
    ``run`` (:class:`lumped.amplitude.CountedRuns`): a pulse bundle in, a :data:`lumped.kernel.End`
    out."""

    scene: Scene

    def run(self, pulse: Load) -> kernel.End: ...

#: The smallest relative tolerance of the bisection: below it the midpoints of a geometric
#: bisection no longer differ in double precision (and the runs themselves are integrated to 1e-10).
RTOL_MIN = 1e-12
#: The options of the threshold search (``p_m0`` and ``threshold --rtol``; :func:`least_amplitude`),
#: each read by the one number reader wherever it is given.
RTOL = Number("rtol", RTOL_MIN, 1.0, hi_open=True,
              why=f"below {RTOL_MIN:g} the bisection cannot resolve the amplitude in double precision")
STEP = Number("step", 1.0, 100.0, lo_open=True, why="the bracketing's factor between amplitudes")
P_MAX = AMPLITUDE.named("p_max")
GUESS = Number("guess", 0.0, AMPLITUDE_MAX, lo_open=True, unit="Pa")


class NoThreshold(RunFailed):
    """No amplitude up to the search's limit reaches zero porosity (a result, not bad input)."""


def reaches_zero(prepared: Runs, pulse: Load) -> bool:
    """Does the run under ``pulse`` reach zero porosity? A run ended by the time cap has no answer:
    :class:`RunFailed` (never taken for "no")."""
    end = prepared.run(pulse)
    if end.code == kernel.END_CAP:
        raise RunFailed(f"threshold search: the run at p_m = {pulse.p_m:.6g} Pa, T = {pulse.T:.6g} s ended "
                        f"by the time cap (t = {end.t_end:.3g} s, {end.attempts} steps) before an end state; "
                        f"{prepared.scene.title}")
    return end.code == kernel.END_ZERO


def p_m0(scene: Scene, *, T: float | None = None, rtol: float = 1e-4, guess: float | None = None,
         prepared: Runs | None = None, step: float = 1.25, p_max: float = AMPLITUDE_MAX) -> float:
    """Threshold amplitude ``p_m0`` (Pa): the least amplitude whose run reaches zero porosity.

    Parameters
    ----------
    scene : Scene
        The scene (its geometry, powder and pulse shape).
    T : float, optional
        The period (s); default the scene's.
    rtol : float
        Relative tolerance of the bisection.
    guess : float, optional
        Starts the bracketing (Pa); default the scene's amplitude.
    prepared : Prepared, optional
        A :class:`lumped.solver.Prepared` of the same scene to reuse (a curve over periods).
    step : float
        The bracketing's factor between amplitudes.
    p_max : float
        The largest amplitude tried (Pa).

    Returns
    -------
    float
        ``p_m0`` (Pa). Raises :class:`NoThreshold` (a failed search, exit code 1 at the CLI) if no
        amplitude up to ``p_max`` reaches zero porosity.

    Examples
    --------
    The AM powder's published minimum, 1.11 GPa at 29 us (docs/model.md, Fig. 1):

    >>> import lumped
    >>> scene = lumped.load_scene("scenes/default.toml")
    >>> print(f"{lumped.p_m0(scene, rtol=1e-3) / 1e9:.2f} GPa")
    1.11 GPa
    """
    rtol, step, p_max = RTOL(rtol), STEP(step), P_MAX(p_max)
    guess = GUESS.optional(guess)
    if prepared is not None and prepared.scene != scene:
        raise InputError("p_m0: prepared was built for another scene")
    T = scene.pulse.period if T is None else T
    T = check_pulse(guess or scene.pulse.amplitude, T, scene.geometry, scene.powder, scene.pulse.shape,
                    what="p_m0: ", error=InputError)[1]
    prepared = prepared or Prepared(scene)
    base = scene.pulse.load(T=T)
    return least_amplitude(lambda p: reaches_zero(prepared, with_scales(base, p, T)),
                           guess or scene.pulse.amplitude, rtol=rtol, step=step, p_max=p_max,
                           what=f"at T = {T:.3g} s")


def least_amplitude(reaches, guess, *, rtol=1e-4, step=1.25, p_max=1e12, what=""):
    """The least amplitude (Pa) at which the boolean ``reaches(p)`` turns true, to relative ``rtol``:
    bracketed from ``guess`` by factors ``step``, then bisected at geometric midpoints (the
    threshold search of :func:`p_m0`, and of any model whose "reaches zero porosity" is monotone in
    the amplitude). Raises :class:`NoThreshold` if nothing up to ``p_max`` reaches it (``what``
    names the search in the message)."""
    rtol, step = RTOL(rtol), STEP(step)
    p_max = Number("p_max", 0.0, lo_open=True)(p_max)
    p = GUESS(guess)
    if reaches(p):
        hi = p
        lo = p / step
        while reaches(lo):
            hi, lo = lo, lo / step
    else:
        lo = p
        hi = min(p * step, max(p_max, p))  # never beyond the search's ceiling
        while not reaches(hi):
            if hi >= p_max:
                raise NoThreshold(f"no amplitude up to {p_max:.3g} Pa reaches zero porosity {what}".rstrip())
            lo, hi = hi, min(hi * step, p_max)
    while hi / lo - 1.0 > rtol:
        mid = math.sqrt(lo * hi)
        if reaches(mid):
            hi = mid
        else:
            lo = mid
    return math.sqrt(lo * hi)
