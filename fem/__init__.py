"""Field-resolved FE model of radial magnetic-pulse compaction (fem.md, issue 3).

1D radial, axisymmetric, plane-strain, updated-Lagrangian P1 finite elements (scikit-fem mesh,
basis and forms; compiled kernels for the steps), with the material laws of :mod:`lumped`.

    from fem import run
    result = run(scene, out="out/")      # FemResult; result.summary() -> the JSON keys
"""
def _refresh_numba_cache():
    """numba's on-disk cache of a kernel is keyed to its own source file only, yet the fem kernels
    compile in the laws of lumped/ (phi, Psi, sigma_y, p_c). Drop fem's cached kernels whenever any
    of those sources changed, so that the one definition in lumped/ is always the one used."""
    import hashlib
    from pathlib import Path

    here = Path(__file__).resolve().parent
    srcs = [here.parent / "lumped" / f for f in ("porosity.py", "copper.py", "pulse.py")]
    srcs += [here / f for f in ("materials.py", "mesh.py", "kernels.py")]
    digest = hashlib.sha256(b"".join(p.read_bytes() for p in srcs if p.exists())).hexdigest()
    cache = here / "__pycache__"
    stamp = cache / "numba-sources.sha256"
    try:
        if stamp.exists() and stamp.read_text() == digest:
            return
        for f in list(cache.glob("*.nbi")) + list(cache.glob("*.nbc")):
            f.unlink(missing_ok=True)
        cache.mkdir(exist_ok=True)
        stamp.write_text(digest)
    except OSError:  # read-only install: numba then recompiles in memory
        pass


_refresh_numba_cache()

from .model import Model, build_model, tube_model  # noqa: E402
from .run import run  # noqa: E402
from .solver import JSON_KEYS, FemResult, FemRunError, solve  # noqa: E402

__all__ = ["run", "solve", "build_model", "tube_model", "Model", "FemResult", "FemRunError", "JSON_KEYS"]
