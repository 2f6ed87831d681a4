"""Field-resolved FE model of radial magnetic-pulse compaction (docs/fem.md).

1D radial, axisymmetric, plane-strain, updated-Lagrangian P1 finite elements (scikit-fem mesh,
basis and forms; compiled kernels for the steps), with the material laws of :mod:`lumped`.

The public face (:data:`__all__`; each name loads its module, and the compiled parts, when first
used, so that reading a scene's ``[fem]`` section does not): :func:`load_scene` and
:func:`scene_from_dict` (a scene with its ``[fem]`` section, :mod:`fem.settings`), :func:`prepare`
and :func:`estimate` (a run prepared once: :mod:`fem.plan`), :func:`run` (:mod:`fem.scene_run`),
:func:`refinement_study` (``fem refine``: :mod:`fem.refine`).

    import fem
    scene = fem.load_scene("scenes/default.toml")  # scene.fem: the [fem] section (FemSettings)
    plan = fem.prepare(scene)            # RunPlan: model, integrator, step, time cap, estimate
    result = fem.run(plan, out="out/")   # FemResult; result.summary() -> the JSON keys
                                         # (run(scene) prepares the scene itself)

The modules, one line each: docs/layout.md.
"""
from base.face import lazy_face


def _refresh_numba_cache():
    """The fem kernels compile in the laws of lumped/ (phi, Psi, sigma_y, p_c, cubic): drop fem's
    cached kernels whenever any of those sources changed (see base.jitcache)."""
    from pathlib import Path

    from base.jitcache import refresh

    here = Path(__file__).resolve().parent
    srcs = [here.parent / "lumped" / f for f in ("porosity.py", "copper.py", "pulse.py", "uniform.py")]
    srcs += [here / f for f in ("materials.py", "skorokhod.py", "mesh.py", "elements.py", "status.py",
                                "explicit.py", "contact.py", "series.py", "implicit.py", "result.py")]
    refresh(here, [s for s in srcs if s.exists()])


_refresh_numba_cache()

#: Each public name and the module that defines it (loaded when the name is first used).
_EXPORTS = {"load_scene": "settings", "scene_from_dict": "settings", "prepare": "plan", "estimate": "plan",
            "run": "scene_run", "refinement_study": "refine"}
__all__ = list(_EXPORTS)

__getattr__, __dir__ = lazy_face(__name__, _EXPORTS, globals())
