"""Field-resolved FE model of radial magnetic-pulse compaction (fem.md, issue 3).

1D radial, axisymmetric, plane-strain, updated-Lagrangian P1 finite elements (scikit-fem mesh,
basis and forms; compiled kernels for the steps), with the material laws of :mod:`lumped`.

    from fem import run
    result = run(scene, out="out/")      # FemResult; result.summary() -> the JSON keys
"""
def _refresh_numba_cache():
    """The fem kernels compile in the laws of lumped/ (phi, Psi, sigma_y, p_c): drop fem's cached
    kernels whenever any of those sources changed (see lumped.jitcache)."""
    from pathlib import Path

    from lumped.jitcache import refresh

    here = Path(__file__).resolve().parent
    srcs = [here.parent / "lumped" / f for f in ("porosity.py", "copper.py", "pulse.py")]
    srcs += [here / f for f in ("materials.py", "mesh.py", "kernels.py", "viscosity.py")]
    refresh(here, srcs)


_refresh_numba_cache()

from .model import Model, build_model, tube_model  # noqa: E402
from .run import run  # noqa: E402
from .result import JSON_KEYS, FemResult  # noqa: E402
from .solver import FemRunError, solve  # noqa: E402

__all__ = ["run", "solve", "build_model", "tube_model", "Model", "FemResult", "FemRunError", "JSON_KEYS"]
