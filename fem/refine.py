"""Refinement study of ``rho_end`` (fem.md, "Time integration": measure how ``rho_end`` converges,
report the observed order and an extrapolated value; with the viscosity of
:func:`fem.kernels.bulk_viscosity` the mesh error of the default scene is at the 1e-4 level and
need not show a clean order).

``refinement_study(scene, levels=3)`` runs the scene with the element counts (and, implicit, the
step) refined by 2 per level and returns the values, the observed order
``p = log2((rho_1 - rho_0) / (rho_2 - rho_1))`` of the last three levels and the Richardson
extrapolation ``rho_L + (rho_L - rho_{L-1}) / (2^p - 1)``.
"""
import math

import numpy as np

from lumped.scene import with_overrides

from .auto import resolve
from .mesh import POWDER
from .model import build_model
from .scene_run import run
from .solver import implicit_dt


def refinement_study(scene, levels=3, progress=False):
    """Element sizes (and the implicit step) halved per level: counts that are set are doubled,
    the automatic mesh gets ``fem.refinement`` doubled; the integrator is the one the first level
    uses (``"auto"`` would switch as the elements shrink)."""
    fs = scene.fem
    model = build_model(scene)
    integrator, fs_run = resolve(model, fs)
    dt0 = implicit_dt(model, fs_run) if integrator == "implicit" else None
    rows = []
    for k in range(levels):
        f = 2 ** k
        over = {"fem.integrator": integrator, "fem.refinement": fs.refinement * f}
        for key in ("elements_powder", "elements_shell"):
            if getattr(fs, key) is not None:
                over[f"fem.{key}"] = getattr(fs, key) * f
        if integrator == "implicit":
            over["fem.dt"] = dt0 / f
        r = run(with_overrides(scene, over), progress=progress)
        n_p = int(np.count_nonzero(r.region == POWDER))
        rows.append({"elements_powder": n_p, "elements_shell": int(r.region.size - n_p),
                     "rho_end": r.rho_end, "ended_by": r.ended_by, "t_end": r.t_end, "steps": r.steps,
                     "runtime_s": r.runtime_s})
    out = {"levels": rows, "order": None, "rho_extrapolated": None}
    if levels >= 3:
        a, b, c = (row["rho_end"] for row in rows[-3:])
        if (b - a) != 0 and (c - b) != 0 and (b - a) * (c - b) > 0:
            p = math.log2((b - a) / (c - b))
            out["order"] = p
            if p > 0:
                out["rho_extrapolated"] = c + (c - b) / (2 ** p - 1)
    return out
