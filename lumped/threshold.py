"""The threshold amplitude ``p_m0(T)`` of Fig. 1 (docs/model.md): the smallest amplitude from which
the compact reaches zero porosity (and so, above it, an elastic impact).

Found by bracketing and bisection of the boolean "reaches zero porosity" in ``p_m`` (geometric
midpoints), to a requested relative tolerance (:func:`least_amplitude`, the search itself, which
the FE's own threshold uses too). For shape ``"step"`` the amplitude is ``p_m``
(the step is ``p_m/2``), the ``T -> 0`` limit of the periodic pulse.
"""
import math
from typing import Protocol

from base.errors import InputError, RunFailed

from . import kernel
from .pulse import Load
from .scene import Scene
from .sections import AMPLITUDE_MAX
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
    """Threshold amplitude (Pa) at period ``T`` (default: the scene's), to relative ``rtol``.

    ``guess`` (Pa) starts the bracketing (default: the scene's amplitude); ``prepared`` reuses a
    :class:`lumped.solver.Prepared` of the same scene. Raises :class:`NoThreshold` (a failed
    search, exit code 1 at the CLI) if no amplitude up to ``p_max`` reaches zero porosity.
    """
    if not RTOL_MIN <= rtol < 1:
        raise InputError(f"rtol must lie in [{RTOL_MIN:g}, 1) (got {rtol!r}; below {RTOL_MIN:g} the "
                         f"bisection cannot resolve the amplitude in double precision)")
    prepared = prepared or Prepared(scene)
    T = scene.pulse.period if T is None else T
    if not T > 0:
        raise InputError(f"period must be > 0 (got {T!r})")
    base = scene.pulse.load(T=T)
    return least_amplitude(lambda p: reaches_zero(prepared, base._replace(p_m=p)),
                           guess or scene.pulse.amplitude, rtol=rtol, step=step, p_max=p_max,
                           what=f"at T = {T:.3g} s")


def least_amplitude(reaches, guess, *, rtol=1e-4, step=1.25, p_max=1e12, what=""):
    """The least amplitude (Pa) at which the boolean ``reaches(p)`` turns true, to relative ``rtol``:
    bracketed from ``guess`` by factors ``step``, then bisected at geometric midpoints (the
    threshold search of :func:`p_m0`, and of any model whose "reaches zero porosity" is monotone in
    the amplitude). Raises :class:`NoThreshold` if nothing up to ``p_max`` reaches it (``what``
    names the search in the message)."""
    if not RTOL_MIN <= rtol < 1:
        raise InputError(f"rtol must lie in [{RTOL_MIN:g}, 1) (got {rtol!r})")
    if not guess > 0 or not step > 1:
        raise InputError(f"the search needs guess > 0 and step > 1 (got {guess!r}, {step!r})")
    p = guess
    if reaches(p):
        hi = p
        lo = p / step
        while reaches(lo):
            hi, lo = lo, lo / step
    else:
        lo = p
        hi = p * step
        while not reaches(hi):
            if hi > p_max:
                raise NoThreshold(f"no amplitude up to {p_max:.3g} Pa reaches zero porosity {what}".rstrip())
            lo, hi = hi, hi * step
    while hi / lo - 1.0 > rtol:
        mid = math.sqrt(lo * hi)
        if reaches(mid):
            hi = mid
        else:
            lo = mid
    return math.sqrt(lo * hi)
