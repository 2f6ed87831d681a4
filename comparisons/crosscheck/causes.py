"""The difference between the FE and the lumped model, split by cause (docs/fem.md, "Recompaction
under a pulse train").

``rel_diff = (fem - lumped) / lumped`` of the unloaded end density mixes three things, which
:func:`split` keeps apart by running, besides the scene as given (its pulse train), both models on
one pulse and the FE in the stiff limit on one pulse (``fem.elastic_scale`` raised until the answer
no longer moves). The one pulse of any shape is its first hump, ``0 <= t <= T``
(:func:`comparisons.crosscheck.runs.one_pulse`, :meth:`lumped.sections.Pulse.first_hump`): one
period of ``sin2`` at the scene's decrement (``pulse.cycles = 1``), a trace cut at the end of its
first hump; a step, or a pulse that is its own first hump, has no later humps:

- ``uniformity``: stiff FE against lumped, one pulse: what the uniform-compaction assumption alone
  costs (the rigid-plastic limit of the FE is exactly the lumped model's law);
- ``elastic``: (elastic FE against lumped, one pulse) minus the above: springback within a pulse;
- ``recompaction``: (the scene's train) minus (one pulse): what the later humps add, where the
  elastic compact springs back, lifts off rod and shell and is pressed again (0 for one pulse).
  A difference of relative differences: where the lumped model's own compaction goes on into the
  later humps (a thick shell's inertia carries it past the first), it is what they add to the FE
  less what they add to the lumped model, and may be negative.

The three add up to ``rel_diff`` (to round-off): each is a difference of relative differences.
Each FE value is extrapolated over refined meshes (:func:`fem.refine.richardson`); the errors of
the parts are the sums of the errors of the values they combine (the stiff value's includes the
change to the next elastic scale). Runs a scene does not need are left out: a one-pulse scene's
train is its one pulse; the stiff limit runs on the coarsest meshes its error needs.
"""
import math
from dataclasses import dataclass

from . import runs

CAUSES = ("uniformity", "elastic", "recompaction")
#: Below this relative size a part counts as no cause ("none"), whatever its error.
NEGLIGIBLE = 1e-3
#: The elastic scales tried for the stiff limit, in turn, until the next one changes the answer by
#: less than the tolerance (the last allowed value of ``fem.elastic_scale`` is the end).
STIFF_SCALES = (10.0, 100.0, 1e3, 1e4, 1e5)

#: What each cause means, for the verdict (a process engineer's words).
MEANING = {
    "uniformity": "the powder does not compact uniformly: a compaction front runs through the layer, "
                  "which the lumped model assumes away",
    "elastic": "the compact's elasticity within the pulse: it springs back and may stretch in tension, "
               "which the rigid-plastic lumped model leaves out",
    "recompaction": "the later pulses of the train: the elastic compact springs back between pulses and "
                    "each later pulse presses it a little denser, while the rigid-plastic lumped model "
                    "rests after the first",
    "none": "no cause stands out: the two models agree to 0.1 % or within the FE's numerical uncertainty",
}


@dataclass(frozen=True)
class Split:
    """The runs of a split and its parts (relative, SI elsewhere).

    ``scene``: the scene compared (with ``pulse.cycles`` set where the endless train is compared on
    a finite one); ``lumped``, ``lumped_one``: :class:`lumped.solver.LumpedResult` of the train and
    of one pulse (the same object for a one-pulse scene); ``train``, ``one``, ``stiff``:
    :class:`comparisons.crosscheck.runs.Ladder` (``one is train`` for a one-pulse scene; ``stiff`` None
    when skipped, ``quick``); ``stiff_limit``: :class:`comparisons.crosscheck.runs.StiffLimit`;
    ``notes``: what the comparison did differently from the scene as given, in words;
    ``lumped_runtime_s``: the run time of the lumped model on the train compared (s)."""

    scene: object
    lumped: object
    lumped_one: object
    train: runs.Ladder
    one: runs.Ladder
    stiff: runs.Ladder | None
    stiff_limit: runs.StiffLimit | None
    notes: tuple = ()
    lumped_runtime_s: float = 0.0

    # -- the relative differences of the three comparisons ---------------------------------
    @property
    def rel_diff(self):
        return (self.train.value - self.lumped.rho_end) / self.lumped.rho_end

    @property
    def rel_err(self):
        return self.train.error / self.lumped.rho_end

    @property
    def one_pulse_rel_diff(self):
        return (self.one.value - self.lumped_one.rho_end) / self.lumped_one.rho_end

    @property
    def one_pulse_rel_err(self):
        return self.one.error / self.lumped_one.rho_end

    # -- the parts --------------------------------------------------------------------------
    def parts(self):
        """``{cause: (value, error)}``; ``(None, None)`` for a part that was not computed."""
        L1 = self.lumped_one.rho_end
        if self.stiff is None:
            u = e = (None, None)
        else:
            d_s = (self.stiff.value - L1) / L1
            err_s = (self.stiff.error + self.stiff_limit.change * L1) / L1
            u = (d_s, err_s)
            e = (self.one_pulse_rel_diff - d_s, self.one_pulse_rel_err + err_s)
        if self.one is self.train:
            r = (0.0, 0.0)
        else:
            r = (self.rel_diff - self.one_pulse_rel_diff, self.rel_err + self.one_pulse_rel_err)
        return {"uniformity": u, "elastic": e, "recompaction": r}

    @property
    def dominant_cause(self):
        return dominant_cause(self.parts())

    def summary(self):
        """The split's JSON keys (``rel_diff_<cause>``, ``rel_diff_<cause>_err``, ``dominant_cause``)."""
        out = {}
        for c, (v, err) in self.parts().items():
            out[f"rel_diff_{c}"] = None if v is None else float(v)
            out[f"rel_diff_{c}_err"] = None if err is None else float(err)
        out["dominant_cause"] = self.dominant_cause
        return out


def negligible(value, error):
    """A part that is no cause: within its error of 0, or below :data:`NEGLIGIBLE`."""
    return abs(value) <= max(error, NEGLIGIBLE)


def dominant_cause(parts):
    """The largest part that is not :func:`negligible`; ``"none"`` if all are; None when a part
    that could be the largest was not computed."""
    if any(v is None for v, _ in parts.values()):
        return None
    live = {c: abs(v) for c, (v, err) in parts.items() if not negligible(v, err)}
    return max(live, key=live.get) if live else "none"


def split(scene, levels=3, finest=None, quick=False, scales=STIFF_SCALES, progress=None, max_steps=None,
          max_work=None, warm=None):
    """Run what the split of ``scene`` needs (module docstring); returns a :class:`Split`.

    ``levels`` FE meshes refined by 2, the finest with ``finest`` powder elements (default the
    scene's own mesh, or where that is automatic and too coarse for the levels, the least that is:
    :func:`comparisons.crosscheck.runs.ladder_finest`); ``quick``: no stiff-limit runs (the
    uniformity and elastic parts are then None); ``scales``: the elastic scales of
    :data:`STIFF_SCALES`; ``progress``: a callable ``progress(label)`` called before each FE run;
    ``max_steps``, ``max_work``: a run estimated above ``max_steps`` steps to its time cap or
    ``max_work`` element-steps to its expected end is refused
    (:func:`comparisons.crosscheck.runs.limits`: by default the expected work alone); ``warm``: a
    callable ``warm(scene, lumped)`` called with the scene compared and its lumped result before the
    first FE run (the cross-check's warm-up of the compiled kernels)."""
    lim = runs.limits(max_steps, max_work)
    finest, note = runs.ladder_finest(scene, levels, finest)
    notes = [note] if note else []
    lum, scene, note, t_lum = runs.lumped_train(scene)
    if note:
        notes.append(note)
    if warm is not None:
        warm(scene, lum)
    try:
        train = runs.ladder(runs.plans_of(scene, levels, lum, finest, *lim), "train", progress)
    except runs.TrainRefused as why:  # an endless train the FE cannot bring to rest: a finite one
        scene, lum, note, t_lum = runs.finite_train(scene, str(why))
        notes.append(note)
        train = runs.ladder(runs.plans_of(scene, levels, lum, finest, *lim), "train", progress)
    note = runs.unrest_note(train, scene)
    if note:
        notes.append(note)
    if runs.is_one_pulse(scene):
        lum_one, one = lum, train
    else:
        one_scene = runs.one_pulse(scene)
        lum_one = runs.lumped(one_scene)
        one = runs.ladder(runs.plans_of(one_scene, levels, lum_one, finest, *lim), "one pulse", progress)
    if quick:
        notes.append("Quick run: the stiff limit was not run, so the one-pulse difference is not split into "
                     "uniformity and elastic parts.")
        return Split(scene, lum, lum_one, train, one, None, None, tuple(notes), t_lum)
    tol = max(one.error if math.isfinite(one.error) else 0.0, 0.5 * NEGLIGIBLE * lum_one.rho_end)
    stiff, limit = runs.stiff_ladder(one, lum_one, tol, scales, progress, *lim)
    if not limit.converged:
        notes.append(limit.describe())
    return Split(scene, lum, lum_one, train, one, stiff, limit, tuple(notes), t_lum)


def verdict(sp):
    """One paragraph: the total, the parts with their errors, the dominant cause in words."""
    parts = sp.parts()
    dom = sp.dominant_cause
    txt = [f"{c} {100 * v:+.3f} % +- {100 * e:.3f} %" for c, (v, e) in parts.items() if v is not None]
    out = (f"Split by cause of the difference {100 * sp.rel_diff:+.3f} % +- {100 * sp.rel_err:.3f} %: "
           + ", ".join(txt) + ".")
    if dom is None:
        return out + " The dominant cause is not known without the stiff limit (quick run)."
    if dom == "none":
        return out + f" Dominant cause: none ({MEANING['none']})."
    return out + f" Dominant cause: {dom} ({MEANING[dom]})."
