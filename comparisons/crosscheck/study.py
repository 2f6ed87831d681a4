"""The cross-check (``python -m comparisons crosscheck [SCENE] --out DIR [--json] [--quick]``): both
models on one scene, and where their difference comes from.

The lumped model once; the FE at ``levels`` meshes refined by 2 (finest: the scene's own mesh;
the implicit step refined with it), its ``rho_end`` (the unloaded density, docs/fem.md) extrapolated
by :func:`fem.refine.richardson` with the observed order and an estimated error; the verdict:
the signed relative difference ``(fem - lumped) / lumped`` with its numerical uncertainty
(``fem_rho_err / lumped``) and the FE's porosity spread against the uniform value; and the split of
the difference by cause (:mod:`comparisons.crosscheck.causes`: uniformity, elastic, recompaction), from the
runs it adds (one pulse, the stiff limit; ``--quick`` leaves the stiff limit out).

Where the lumped run ends by creep (an endless train, docs/model.md) the FE cannot follow it: both are
then run on a finite train of ``cycles`` periods (:data:`comparisons.crosscheck.runs.CREEP_CYCLES` at most),
as the report says (:mod:`comparisons.crosscheck.report`, its plots :mod:`comparisons.crosscheck.plots`).
"""
from dataclasses import dataclass
from pathlib import Path

from base.checks import Number
from base.progress import progress_bar
from lumped.scene import Scene

from ..fem_view import warm_fem
from . import causes
from .plots import ladders

DEFAULT_SCENE = Path(__file__).resolve().parents[2] / "scenes" / "default.toml"
JSON_KEYS = ("lumped_rho_end", "fem_rho_end", "fem_rho_err", "rel_diff", "fem_theta_min", "fem_theta_max",
             "fem_theta_std", "lumped_runtime_s", "fem_runtime_s", "rel_diff_uniformity",
             "rel_diff_uniformity_err", "rel_diff_elastic", "rel_diff_elastic_err", "rel_diff_recompaction",
             "rel_diff_recompaction_err", "dominant_cause")


@dataclass(frozen=True)
class CrossCheck:
    """The comparison of one scene: ``split`` (:class:`comparisons.crosscheck.causes.Split`, all the runs) and
    the lumped model's run time (s). The names below are those of the scene's train."""

    split: causes.Split
    lumped_runtime_s: float

    @property
    def scene(self):
        return self.split.scene

    @property
    def lumped(self):
        return self.split.lumped

    @property
    def fem_rows(self):
        return list(self.split.train.rows)

    @property
    def fem_results(self):
        return list(self.split.train.results)

    @property
    def extrapolation(self):
        return self.split.train.extrapolation

    @property
    def notes(self):
        return self.split.notes

    @property
    def rel_diff(self):
        return self.split.rel_diff

    @property
    def rel_err(self):
        return self.split.rel_err

    def summary(self):
        fin = self.fem_rows[-1]
        runs = ladders(self.split)
        out = {"lumped_rho_end": float(self.lumped.rho_end), "fem_rho_end": float(self.extrapolation.value),
               "fem_rho_err": float(self.extrapolation.error), "rel_diff": float(self.rel_diff),
               "fem_theta_min": fin["theta_min"], "fem_theta_max": fin["theta_max"],
               "fem_theta_std": fin["theta_std"], "lumped_runtime_s": float(self.lumped_runtime_s),
               "fem_runtime_s": float(sum(r["runtime_s"] for lad in runs for r in lad.rows))}
        out.update(self.split.summary())
        return {k: out[k] for k in JSON_KEYS}


def warm_lumped(scene):
    """Load the lumped model's compiled kernel (the first call in a process loads it from the cache,
    which is not the model's cost): one step of the scene's run, no result, compiled from now on
    (:func:`lumped.kernel.load_compiled`: no run timed after it is interpreted)."""
    from lumped.kernel import load_compiled
    from lumped.solver import Prepared

    load_compiled()
    Prepared(scene, max_steps=1).result()


#: The cross-check's options (``crosscheck --levels``, ``--elements`` and :func:`crosscheck`).
LEVELS = Number("levels", 2, 50, integer=True, why="FE mesh levels, refined by 2")
ELEMENTS = Number("elements", 4, 1e9, integer=True, why="powder elements of the finest FE mesh")


def crosscheck(scene: Scene, levels: int = 3, finest: int | None = None, progress: bool = False,
               quick: bool = False, max_steps: float | None = None,
               max_work: float | None = None) -> CrossCheck:
    """Run the comparison (see the module docstring): the lumped model once, the FE on ``levels``
    meshes, and the runs that split the difference by cause.

    Parameters
    ----------
    scene : Scene
        A validated scene (:func:`fem.load_scene`).
    levels : int
        FE meshes, refined by 2, the finest ``finest``.
    finest : int, optional
        Powder elements of the finest mesh (default: the scene's own mesh; a thin layer's automatic
        mesh too coarse for ``levels`` is raised to the least that is,
        :func:`comparisons.crosscheck.runs.ladder_finest`).
    progress : bool
        A progress bar of the FE runs on stderr.
    quick : bool
        Leave the stiff limit out (``split.dominant_cause`` is then ``None``).
    max_steps : float, optional
        Refuse an FE run estimated above this many steps to its time cap (default: no limit; the
        runs end by their end rule long before the cap).
    max_work : float, optional
        Refuse an FE run estimated above this many element-steps of work to its expected end
        (default 3e9, :data:`fem.cost.MAX_WORK`); both read by the one number reader
        (:func:`comparisons.crosscheck.runs.limits`).

    Returns
    -------
    CrossCheck
        ``lumped``, ``fem_rows``, ``fem_results``, ``extrapolation``, ``rel_diff`` (``(fem - lumped) /
        lumped``) and ``rel_err`` (its numerical uncertainty), ``split`` (by cause), ``summary()``
        (the JSON keys); :func:`comparisons.crosscheck.write` writes its report.

    Examples
    --------
    Coarse meshes (8 and 16 powder elements) so that it takes a fraction of a second:

    >>> import fem
    >>> from comparisons.crosscheck import crosscheck
    >>> cc = crosscheck(fem.load_scene("scenes/default.toml"), levels=2, finest=16)
    >>> print(f"lumped {cc.lumped.rho_end:.1f}, FE {cc.extrapolation.value:.1f} kg/m^3: "
    ...       f"{100 * cc.rel_diff:+.2f} % +- {100 * cc.rel_err:.2f} %, {cc.split.dominant_cause}")
    lumped 2908.2, FE 2918.0 kg/m^3: +0.34 % +- 0.20 %, uniformity
    """
    from .runs import limits

    levels, finest = LEVELS(levels), ELEMENTS.optional(finest)
    max_steps, max_work = limits(max_steps, max_work)
    if not isinstance(scene, Scene):
        from base.errors import InputError

        raise InputError(f"crosscheck needs a lumped.scene.Scene (got {type(scene).__name__})")
    warm_lumped(scene)  # the lumped kernel loaded: its run time is the compiled model's
    bar = progress_bar(desc="FE runs", unit="run", leave=False, enabled=progress)

    def tick(label):
        bar.set_postfix_str(label)
        bar.update(1)

    try:
        # every FE run time compiled code, warm: the kernels loaded first, with the lumped result solved once
        sp = causes.split(scene, levels=levels, finest=finest, quick=quick, progress=tick,
                          max_steps=max_steps, max_work=max_work,
                          warm=lambda sc, lum: warm_fem(sc, lumped=lum))
    finally:
        bar.close()
    return CrossCheck(sp, sp.lumped_runtime_s)


# -- output --------------------------------------------------------------------------------------
