"""``run(scene)``: the FE model of a scene, end to end (docs/fem.md), optionally written to a directory.

Before anything is allocated the run is estimated (:mod:`fem.estimate`) and refused above the
limits; a custom powder must give the FE's elastic data. With ``out``, the result directory is
written beside ``out`` and moved into place as one unit (:class:`fem.output.ResultDir`); a run
that fails or is interrupted (Ctrl-C) still leaves a readable result of what it computed: the
XDMF series of the frames written and ``summary.json`` with ``"ended_by": "error"`` (and
``"error"``) or ``"interrupted"``.
"""
import sys

from lumped.cliutil import InputError
from lumped.interrupt import deferred_interrupt, plain_interrupt
from lumped.scene import SceneError

from .end_rule import endless_train_refusal, time_cap
from .estimate import MAX_MEMORY, MAX_STEPS, check, estimate
from .model import build_model
from .output import FrameWriter, ResultDir
from .result import loaded_density, reached_zero_porosity, unloaded_density
from .solver import FemRunError, solve

#: Largest matrix Poisson ratio the FE accepts (ceramics: 0.2-0.3).
NU_S_MAX = 0.45


def check_elastic(scene):
    """The FE needs the powder's elastic data (a custom powder has none by default), with a
    Poisson ratio of at most :data:`NU_S_MAX`."""
    pw = scene.powder
    for key, value in (("E_s", pw.E_s), ("nu_s", pw.nu_s)):
        if value is None:
            raise InputError(f"the FE model needs scene key 'powder.{key}' (the solid's "
                             f"{'Young modulus, Pa' if key == 'E_s' else 'Poisson ratio, in (-1, 0.5)'}) "
                             f"for the custom powder '{pw.name}'")
    if pw.nu_s > NU_S_MAX:
        raise InputError(f"scene key 'powder.nu_s' must be at most {NU_S_MAX} for the FE model (got "
                         f"{pw.nu_s!r}): a near-incompressible matrix makes the bulk wave, and so the "
                         f"explicit step count, grow without bound (nu_s = 0.49 ran 1.5e6 steps to the "
                         f"time cap; 0.499 did not finish in 100 s); the built-in powders have 0.23")


def run(scene, out=None, progress=False, force=False, max_steps=MAX_STEPS, max_memory=MAX_MEMORY):
    """Run the FE model of ``scene`` (a validated :class:`lumped.scene.Scene`).

    ``out``: directory for ``result.xdmf`` (+ ``result.h5``) and ``summary.json`` (see
    :mod:`fem.output`); ``force``: replace the result ``out`` holds (once this run is complete).
    ``max_steps``, ``max_memory`` (bytes): refuse the run above these estimates
    (:class:`lumped.cliutil.InputError`, with the estimate). The time cap is
    :func:`fem.end_rule.time_cap`; a scene the FE cannot bring to rest is refused
    (:func:`fem.end_rule.endless_train_refusal`, :class:`lumped.scene.SceneError`). Returns a
    :class:`fem.result.FemResult`; ``.summary()`` is the JSON dict. Raises
    :class:`fem.solver.FemRunError` (message naming time and element) if the run goes wrong and
    ``KeyboardInterrupt`` on Ctrl-C; with ``out`` both carry ``.out``, the directory holding the
    frames written (``out``, or ``out.incomplete`` if ``out`` held an older result).
    """
    check_elastic(scene)
    est = check(estimate(scene), max_steps, max_memory, scene)
    if progress:
        print(f"fem: {est.describe()}", file=sys.stderr)
    place = ResultDir(out, force=force) if out is not None else None
    try:
        model = build_model(scene)
        refusal = endless_train_refusal(model)
        if refusal is not None:  # a scene the FE cannot bring to rest: refused up front
            raise SceneError(refusal)
        t_max = time_cap(scene, model)
        writer = FrameWriter(place.dir, model.r0, model.region, model.left) if place is not None else None
    except BaseException:
        if place is not None:
            place.abandon()
        raise
    if writer is None:
        with plain_interrupt():  # Ctrl-C inside numba's return path: a plain KeyboardInterrupt
            return solve(model, scene.fem, writer=None, progress=progress, t_max=t_max)
    with deferred_interrupt() as interrupt:  # Ctrl-C surfaces between frames (FrameWriter.write)
        writer.interrupt = interrupt
        try:
            result = solve(model, scene.fem, writer=writer, progress=progress, t_max=t_max)
        except FemRunError as err:
            summary = partial_summary(model, writer, "error", error=str(err), t_end=err.t)
            _keep(writer, scene, place, summary, err)
            raise
        except KeyboardInterrupt as err:
            _keep(writer, scene, place, partial_summary(model, writer, "interrupted"), err)
            raise
        except BaseException as err:
            _keep(writer, scene, place, partial_summary(model, writer, "error", error=f"stopped by {err!r}"))
            raise
        writer.interrupt = None
        writer.close()
        writer.write_summary(result.summary(), scene.to_dict())
        place.finish(complete=True)
        interrupt.pending = False  # a Ctrl-C after the last step: the result is complete and kept
    return result


def partial_summary(model, writer, ended_by, **extra):
    """The summary of a run that did not finish, from its last written frame: ``ended_by``,
    ``t_end``, ``rho_end`` (unloaded), ``rho_loaded``, ``theta_end``, ``reached_zero`` as a
    finished run defines them (:mod:`fem.result`; ``t_compacted`` is null), and ``extra``."""
    out = {"rho_end": None, "rho_loaded": None, "theta_end": None, "reached_zero": False, "t_end": None,
           "t_compacted": None, "ended_by": ended_by}
    if writer.last is not None:
        t, u, theta = writer.last
        rho_end = unloaded_density(model, theta)
        out.update(rho_end=rho_end, rho_loaded=loaded_density(model, model.r0 + u), t_end=t,
                   theta_end=1.0 - rho_end / model.rho_max,
                   reached_zero=bool(reached_zero_porosity(model, rho_end)))
    out.update(extra)
    return out


def _keep(writer, scene, place, summary, err=None):
    """Finish the files of a run that did not complete and move them into place."""
    with deferred_interrupt():
        writer.interrupt = None
        writer.close()
        writer.write_summary(summary, scene.to_dict())
        where = place.finish(complete=False)
    if err is not None:
        err.out = str(where)
