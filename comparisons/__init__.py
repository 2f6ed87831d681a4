"""The studies that run both models and measure, one folder per study: :mod:`.crosscheck` (the main
job), :mod:`.atlas` (the validity atlas), :mod:`.claims` (the paper's claims), :mod:`.work_precision`
(error against run time), :mod:`.stability`, :mod:`.design` (FE-verified design); each the same inner
shape (its study, runs, report, plots, cli modules). They run on the sweep engine :mod:`.sweeps`;
what several share: :mod:`.report` (provenance, CSV, the report writer), :mod:`.fem_view` (the FE
result as the studies' rows), :mod:`.errors`. ``python -m comparisons COMMAND`` (:mod:`.cli`).

The public face: the study packages (:data:`__all__`), each loaded when first used, each with a
flat ``__all__`` of the functions a user calls (:func:`comparisons.crosscheck.crosscheck`,
:func:`comparisons.design.fe_design`, :func:`comparisons.design.lumped_design`,
:func:`comparisons.sweeps.load_spec`, :func:`comparisons.sweeps.run_sweep`,
:func:`comparisons.atlas.point_model`, :func:`comparisons.stability.both_models`,
:func:`comparisons.work_precision.work_precision`, :func:`comparisons.claims.claims`):

    import comparisons
    cc = comparisons.crosscheck.crosscheck(scene)   # a CrossCheck: rel_diff, rel_err, split ...
"""
import importlib

__all__ = ["atlas", "claims", "crosscheck", "design", "stability", "sweeps", "work_precision"]


def __getattr__(name):
    if name in __all__:
        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module 'comparisons' has no attribute {name!r}")
