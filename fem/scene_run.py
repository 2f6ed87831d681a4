"""``run(scene)``: the FE model of a scene, end to end (docs/fem.md), optionally written to a directory.

Before anything is allocated the run is prepared (:func:`fem.plan.prepare`: model, integrator,
time cap, estimate) and refused above the limits; a custom powder must give the FE's elastic
data. With ``out``, the result directory is written beside ``out`` and moved into place as one
unit (:class:`fem.output.ResultDir`); a run that fails or is interrupted (Ctrl-C) still leaves a
readable result of what it computed: the XDMF series of the frames written and ``summary.json``
with ``"ended_by": "error"`` (and ``"error"``) or ``"interrupted"``.
"""
import os
import sys

from base.errors import WriteFailed
from base.interrupt import deferred_interrupt, plain_interrupt
from lumped.scene import Scene

from .cost import MAX_MEMORY, MAX_OUTPUT, MAX_OUTPUT_OPTION, MAX_STEPS, MAX_WORK, check_output
from .output import FrameWriter, ResultDir
from .plan import RunPlan, prepare
from .result import FemResult, loaded_density, reached_zero_porosity, unloaded_density
from .solver import FemRunError, integrate


def run(plan: RunPlan | Scene, out: str | os.PathLike | None = None, progress: bool = False,
        force: bool = False, max_steps: float = MAX_STEPS, max_memory: float = MAX_MEMORY,
        max_work: float = MAX_WORK, max_output: float = MAX_OUTPUT) -> FemResult:
    """Run the FE model to the run's end (docs/fem.md, "End of a run").

    Raises :class:`fem.solver.FemRunError` (message naming time and element) if the run goes wrong
    and ``KeyboardInterrupt`` on Ctrl-C; with ``out`` both carry ``.out``, the directory holding the
    frames written (``out``, or ``out.incomplete`` if ``out`` held an older result).

    Parameters
    ----------
    plan : RunPlan or Scene
        A :class:`fem.plan.RunPlan` (:func:`fem.prepare`), or a validated scene, prepared here with
        the limits ``max_steps``, ``max_memory`` (bytes), ``max_work`` (element-steps): a run above
        them is refused before anything is written.
    out : str or os.PathLike, optional
        Directory for ``result.xdmf`` (+ ``result.h5``) and ``summary.json`` (:mod:`fem.output`);
        a run whose frames would exceed ``max_output`` bytes is refused
        (:func:`fem.cost.check_output`).
    progress : bool
        A progress bar on stderr.
    force : bool
        Replace the result ``out`` holds (once this run is complete).
    max_steps, max_memory, max_work, max_output : float
        The limits above.

    Returns
    -------
    FemResult
        ``rho_end`` (kg/m^3, unloaded), ``theta_min``/``theta_max``/``theta_std``, ``ended_by``,
        ``t_end``, ``steps``, ``energy_residual``, the history ...; ``.summary()`` is the JSON dict.

    Examples
    --------
    >>> import fem
    >>> plan = fem.prepare(fem.load_scene("scenes/default.toml", {"fem.refinement": 0.125}))
    >>> r = fem.run(plan)
    >>> print(f"rho_end {r.rho_end:.1f} kg/m^3, theta {r.theta_min:.3f} to {r.theta_max:.3f}, {r.ended_by}")
    rho_end 2913.1 kg/m^3, theta 0.127 to 0.232, rest
    >>> abs(r.energy_residual) < 1e-4
    True
    """
    max_output = MAX_OUTPUT_OPTION(max_output)
    if not isinstance(plan, RunPlan):
        plan = prepare(plan, max_steps=max_steps, max_memory=max_memory, max_work=max_work)
    if out is not None:
        check_output(plan.estimate, max_output)
    scene, model = plan.scene, plan.model
    if progress:
        print(f"fem: {plan.estimate.describe()}", file=sys.stderr)
    place = ResultDir(out, force=force) if out is not None else None
    try:
        if place is not None:
            check_output_space(plan, place.dir)
        writer = FrameWriter(place.dir, model.r0, model.region, model.left) if place is not None else None
    except BaseException as err:
        if place is not None:
            place.abandon()
            if isinstance(err, WriteFailed):
                raise _named(err, place) from None
        raise
    options = {"progress": progress, "integrator": plan.integrator, "t_max": plan.t_max}
    if writer is None:
        with plain_interrupt():  # Ctrl-C inside numba's return path: a plain KeyboardInterrupt
            return integrate(model, plan.settings, writer=None, **options)
    with deferred_interrupt() as interrupt:  # Ctrl-C surfaces between frames (FrameWriter.write)
        writer.interrupt = interrupt
        try:
            result = integrate(model, plan.settings, writer=writer, **options)
        except WriteFailed as err:  # a full disk: nothing of the run is kept (the older result stays)
            _discard(writer, place)
            raise _named(err, place) from None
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
        try:
            writer.close()
            writer.write_summary(result.summary(), scene.to_dict())
        except WriteFailed as err:
            _discard(writer, place)
            raise _named(err, place) from None
        assert place is not None  # a writer has its place
        place.finish(complete=True)
        interrupt.pending = False  # a Ctrl-C after the last step: the result is complete and kept
    return result


def check_output_space(plan, directory):
    """Refuse (:class:`base.errors.WriteFailed`) a run whose frames, to the end it is expected to
    reach, would not fit on the file system of ``directory`` (or under the file-size limit):
    before its first step (:class:`fem.output.FrameWriter` checks each frame again)."""
    import math

    from base import outputs

    est = plan.estimate
    per_frame = est.output / max(est.frames, 1)
    steps = min(est.steps_expected, est.steps)
    frames = (steps // plan.settings.output_every + 2) if math.isfinite(steps) else est.frames
    outputs.check_space(directory, per_frame * frames, f"the FE result (~{frames:.3g} frames expected, "
                        f"fem.output_every = {plan.settings.output_every})")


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
    """Finish the files of a run that did not complete and move them into place (a full disk
    meanwhile: nothing is kept, :class:`base.errors.WriteFailed`)."""
    with deferred_interrupt():
        writer.interrupt = None
        try:
            writer.close()
            writer.write_summary(summary, scene.to_dict(), complete=False)
        except WriteFailed as err:
            _discard(writer, place)
            raise _named(err, place) from None
        where = place.finish(complete=False)
    if err is not None:
        err.out = str(where)


def _named(err, place):
    """``err`` naming the result directory asked for, not the hidden one the run wrote into."""
    return WriteFailed(str(err).replace(str(place.dir), str(place.final)))


def _discard(writer, place):
    """A full disk: close the files unfinished and remove them, file by file; ``out`` keeps what it
    held before the run."""
    with deferred_interrupt():
        writer.interrupt = None
        writer.discard()
        place.abandon()
