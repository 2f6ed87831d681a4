"""Refinement study of ``rho_end`` (fem.md, "Time integration": the linear viscosity makes the
answer first order in the element size; measure the convergence, report the observed order and
an extrapolated value).

``refinement_study(scene, levels=3)`` runs the scene with the element counts (and, implicit, the
step) refined by 2 per level and returns the values, the observed order
``p = log2((rho_1 - rho_0) / (rho_2 - rho_1))`` of the last three levels and the Richardson
extrapolation ``rho_L + (rho_L - rho_{L-1}) / (2^p - 1)``.
"""
import math

from lumped.scene import with_overrides

from .model import build_model
from .scene_run import run
from .solver import implicit_dt


def refinement_study(scene, levels=3, progress=False):
    fs = scene.fem
    dt0 = implicit_dt(build_model(scene), fs) if fs.integrator == "implicit" else None
    rows = []
    for k in range(levels):
        f = 2 ** k
        over = {"fem.elements_powder": fs.elements_powder * f, "fem.elements_shell": fs.elements_shell * f}
        if fs.integrator == "implicit":
            over["fem.dt"] = dt0 / f
        r = run(with_overrides(scene, over), progress=progress)
        rows.append({"elements_powder": fs.elements_powder * f, "elements_shell": fs.elements_shell * f,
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
