"""Refinement study of ``rho_end`` (docs/fem.md, "Time integration": measure how ``rho_end`` converges,
report the observed order and an extrapolated value; with the viscosity of
:func:`fem.elements.bulk_viscosity` the mesh error of the default scene is at the 1e-4 level and
need not show a clean order).

``refinement_study(scene, levels=3)`` runs the scene with the element counts (and, implicit, the
step) refined by 2 per level and returns the values, the observed order and the Richardson
extrapolation of :func:`richardson` (the one definition of both, used by the comparisons too).
"""
import math
from dataclasses import dataclass

import numpy as np

from lumped.scene import with_overrides

from .auto import resolve
from .mesh import POWDER
from .model import build_model
from .scene_run import run
from .solver import implicit_dt


@dataclass(frozen=True)
class Extrapolation:
    """Richardson extrapolation of a sequence refined by a constant ``ratio`` (finest last).

    ``value``: the extrapolated value; ``error``: its estimated error; ``order``: the observed
    order (None if not measurable); ``kind``: ``"richardson"`` (observed order from the last
    three values), ``"assumed_order"`` (two values, ``order`` given), ``"non_monotone"``
    (differences of alternating sign or an order <= 0: no extrapolation, the finest value with the
    largest of the last differences as its error) or ``"single"`` (one value, error unknown: nan).
    """

    value: float
    error: float
    order: float | None
    kind: str


def richardson(values, ratio=2.0, order=None):
    """Extrapolate ``values`` (a sequence refined by ``ratio`` per level, finest last).

    Three or more values: the observed order ``p = log((b - a) / (c - b)) / log(ratio)`` of the
    last three ``a, b, c`` and ``c + (c - b) / (ratio^p - 1)``; two values (or ``order`` given):
    that order. The estimated error is the size of the correction ``|value - c|`` (for the
    extrapolated value a conservative bound: it is the estimated error of the finest value,
    of which the extrapolation removes the leading term).
    """
    v = [float(x) for x in values]
    if not v:
        raise ValueError("richardson: no values")
    if len(v) == 1:
        return Extrapolation(v[0], math.nan, order, "single")
    c, b = v[-1], v[-2]
    if order is None and len(v) >= 3:
        a = v[-3]
        d1, d2 = b - a, c - b
        if d2 == 0.0:  # converged to round-off (or the two finest agree by chance)
            return Extrapolation(c, abs(d1) if d1 != 0.0 else 0.0, None,
                                 "non_monotone" if d1 else "richardson")
        if d1 * d2 > 0:
            p = math.log(d1 / d2) / math.log(ratio)
            if p > 0:
                corr = d2 / (ratio ** p - 1.0)
                return Extrapolation(c + corr, abs(corr), p, "richardson")
            return Extrapolation(c, max(abs(d1), abs(d2)), p, "non_monotone")
        return Extrapolation(c, max(abs(d1), abs(d2)), None, "non_monotone")
    p = 1.0 if order is None else float(order)
    corr = (c - b) / (ratio ** p - 1.0)
    return Extrapolation(c + corr, abs(corr), p, "assumed_order")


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
        ex = richardson([row["rho_end"] for row in rows])
        out["order"] = ex.order
        if ex.kind == "richardson":
            out["rho_extrapolated"] = ex.value
            out["rho_error"] = ex.error
    return out
