"""Field-resolved FE model of radial magnetic-pulse compaction (fem.md, issue 3).

1D radial, axisymmetric, plane-strain, updated-Lagrangian P1 finite elements (scikit-fem mesh,
basis and forms; compiled kernels for the steps), with the material laws of :mod:`lumped`.

    from fem import run
    result = run(scene, out="out/")      # FemResult; result.summary() -> the JSON keys
"""
from .model import Model, build_model, tube_model
from .run import run
from .solver import JSON_KEYS, FemResult, FemRunError, solve

__all__ = ["run", "solve", "build_model", "tube_model", "Model", "FemResult", "FemRunError", "JSON_KEYS"]
