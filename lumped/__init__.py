"""Lumped uniform-compaction model of radial magnetic-pulse compaction (docs/model.md, eqs. (1)-(14)).

    from lumped.scene import load_scene
    from lumped.solver import solve
    from lumped.threshold import p_m0

    scene = load_scene("scenes/default.toml")
    result = solve(scene)          # LumpedResult: rho_end, ended_by, trajectory ...
    p_m0(scene)                    # threshold amplitude of Fig. 1 at the scene's period
"""
from pathlib import Path as _Path

from base.jitcache import refresh as _refresh

_here = _Path(__file__).resolve().parent
# the sources that define compiled functions (editing another file, the CLI say, keeps the cache)
_refresh(_here, [p for p in sorted(_here.glob("*.py")) if b"njit" in p.read_bytes()])
