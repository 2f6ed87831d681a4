"""Field-resolved FE model of radial magnetic-pulse compaction (docs/fem.md).

1D radial, axisymmetric, plane-strain, updated-Lagrangian P1 finite elements (scikit-fem mesh,
basis and forms; compiled kernels for the steps), with the material laws of :mod:`lumped`.

    import fem
    scene = fem.load_scene("scenes/default.toml")  # scene.fem: the [fem] section (FemSettings)
    plan = fem.prepare(scene)            # RunPlan: model, integrator, step, time cap, estimate
    result = fem.run(plan, out="out/")   # FemResult; result.summary() -> the JSON keys
                                         # (run(scene) prepares the scene itself)

Modules by concept: :mod:`fem.settings` (the scene's ``[fem]`` section), :mod:`fem.mesh`,
:mod:`fem.materials` (moduli, compiled hardening, copper's return mapping), :mod:`fem.skorokhod`
(the powder's return mapping), :mod:`fem.model` (a scene as arrays), :mod:`fem.elements` (element
loops, the stable step, bulk viscosity), :mod:`fem.stepper` (the stepper contract and the run's
state), :mod:`fem.status` (status codes, energy slots), :mod:`fem.explicit` (central differences),
:mod:`fem.implicit` (HHT-alpha stepper), :mod:`fem.contact` (rod and powder/shell contacts),
:mod:`fem.end_rule`, :mod:`fem.result`, :mod:`fem.solver` (a run: state, history, output),
:mod:`fem.plan` (a run prepared once), :mod:`fem.cost`, :mod:`fem.output`, :mod:`fem.refine`.
The names below load the compiled parts when first used (so that reading a scene's ``[fem]``
section does not).
"""
import importlib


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

_EXPORTS = {"run": "scene_run", "prepare": "plan", "RunPlan": "plan", "estimate": "plan",
            "refined_plans": "refine", "integrate": "solver", "FemRunError": "solver", "build_model": "model",
            "tube_model": "model", "Model": "model", "FemResult": "result", "JSON_KEYS": "result",
            "FemSettings": "settings", "load_scene": "settings", "scene_from_dict": "settings"}
__all__ = list(_EXPORTS)


def __getattr__(name):
    if name in _EXPORTS:
        return getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
    raise AttributeError(f"module 'fem' has no attribute {name!r}")
