"""Lumped uniform-compaction model of radial magnetic-pulse compaction (docs/model.md, eqs. (1)-(14)).

The public face (:data:`__all__`; each name loads its module when first used, so that
``import lumped`` stays light):

- :func:`load_scene`, :func:`scene_from_dict`, :func:`with_overrides`: a validated, immutable
  scene (:mod:`lumped.scene`);
- :func:`solve`: the end state and trajectory of a scene (:mod:`lumped.solver`);
- :func:`p_m0`: the threshold amplitude of Fig. 1 (:mod:`lumped.threshold`);
- :func:`amplitude_for`, :func:`optimal_pulse`: the pulse for a target density
  (:mod:`lumped.amplitude`, :mod:`lumped.design`).

    import lumped

    scene = lumped.load_scene("scenes/default.toml")
    result = lumped.solve(scene)   # LumpedResult: rho_end, ended_by, trajectory ...
    lumped.p_m0(scene)             # threshold amplitude of Fig. 1 at the scene's period
"""
from pathlib import Path as _Path

from base.face import lazy_face
from base.jitcache import refresh as _refresh

_here = _Path(__file__).resolve().parent
# the sources that define compiled functions (editing another file, the CLI say, keeps the cache)
_refresh(_here, [p for p in sorted(_here.glob("*.py")) if b"njit" in p.read_bytes()])

#: Each public name and the module that defines it (loaded when the name is first used).
_EXPORTS = {"load_scene": "scene", "scene_from_dict": "scene", "with_overrides": "scene", "solve": "solver",
            "p_m0": "threshold", "amplitude_for": "amplitude", "optimal_pulse": "design"}
__all__ = list(_EXPORTS)

__getattr__, __dir__ = lazy_face(__name__, _EXPORTS, globals())
