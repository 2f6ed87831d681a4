"""The paper's curves the claims are checked on, and the FE cases along them.

Each curve is one of :func:`lumped.figures.figure_curves` (the paper's settings, docs/model.md
"Figures of the paper": ``R0 = 10 mm``, the base scene, the label and the swept key) with the
points of a grid (:data:`GRIDS`): the FE runs there, the lumped model there too (so that every
model is judged on the same points). Fig. 5's shell curves run on one grid of
``T_r = T (ln R_c0/R0)^(-1/2)`` (eq. (14)), so that their rescaled abscissas coincide.

Each FE case is one point (its scene with the paper's endless train, at the grid's mesh
``fem.elements_powder``, the finer of two): :mod:`comparisons.claims.compute` runs it under each
pulse train of :data:`comparisons.claims.runs.TRAINS` at both meshes.
"""
import math
from dataclasses import dataclass

import numpy as np

R0 = 10e-3
US = 1e-6

#: The points of each figure's curves. ``T_us``: Fig. 1's periods (the FE's threshold at each);
#: ``x3``: Fig. 3's ``r_m/R0``; ``T4_us``: Fig. 4's periods (one grid for all rods, so that the
#: curves compare at equal T); ``T5_us``: Fig. 5 without a shell, ``Tr5_us``: the shells' grid in
#: ``T_r``; ``d6_mm``: Fig. 6's ``Delta0``; ``elements``: the finer FE mesh's powder elements across a
#: layer of ``R0`` (:func:`elements_for`), at least ``elements_powder_min``; ``rods4`` (optional): Fig. 4's
#: curves to keep (the quick grid leaves out the thinnest layer, whose endless train is the FE's
#: slowest run).
GRIDS = {
    "full": {
        "T_us": (10, 14, 17, 20, 22, 24, 26, 28, 30, 33, 38, 46),
        "x3": (0, 0.05, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.85, 0.9, 0.95, 0.99),
        "T4_us": tuple(float(f"{t:.3g}") for t in np.geomspace(1.5, 200, 20)),
        "T5_us": tuple(float(f"{t:.3g}") for t in np.geomspace(5, 150, 14)),
        "Tr5_us": tuple(float(f"{t:.3g}") for t in np.geomspace(15, 300, 14)),
        "d6_mm": (0, 0.05, 0.1, 0.25, 0.5, 0.75, 1, 1.5, 2, 2.5, 3, 4, 5, 6, 8, 10),
        "elements": 40,
        "elements_powder_min": 8,
    },
    "quick": {
        "T_us": (20, 29, 40),
        "x3": (0, 0.1, 0.2, 0.8, 0.9),
        "T4_us": (3, 10, 30, 80),
        "rods4": (0, 0.4, 0.8, 0.95),
        "T5_us": (10, 30, 100),
        "Tr5_us": (30, 100, 250),
        "d6_mm": (0, 2, 10),
        "elements": 8,
        "elements_powder_min": 4,
    },
}


@dataclass(frozen=True)
class PaperCurve:
    """One curve of the paper on a grid. ``figure``, ``index`` (in
    :func:`lumped.figures.figure_curves`), ``label``; ``raw``: the base scene's data (SI);
    ``key``: the swept scene key; ``values``: its values (SI); ``quantity``: ``"rho_end"`` or
    ``"p_m0"`` (Fig. 1); ``param``: what tells the curve apart (Fig. 1: the powder; 3 and 6:
    ``T``, s; 4: ``r_m/R0``; 5: ``R_c0/R0``)."""

    figure: int
    index: int
    label: str
    raw: dict
    key: str
    values: tuple
    quantity: str
    param: object

    @property
    def powder(self):
        return self.raw["powder"]["name"]

    def point_raw(self, value, elements=None):
        """The scene data of the point ``value`` (with the FE mesh ``elements``, if given)."""
        from lumped.scene import apply_overrides

        over = {self.key: float(value)}
        if elements is not None:
            over["fem.elements_powder"] = int(elements)
        return apply_overrides(self.raw, over)


def elements_for(raw, elements, elements_powder_min):
    """Powder elements of the finer FE mesh of a point: ``elements`` across a layer of ``R0``, in
    proportion to the layer ``R0 - r_m`` (the element size of the thick layer: a thin layer compacts
    nearly uniformly, and the explicit step is the thinnest element's transit), at least
    ``elements_powder_min``; even, so that the coarser mesh has half."""
    g = raw["geometry"]
    n = math.ceil(elements * (g["powder_radius"] - g["rod_radius"]) / R0 - 1e-9)
    n = max(int(elements_powder_min), n)
    return n + n % 2


def _values(grid, figure, param):
    if figure == 1:
        return tuple(t * US for t in grid["T_us"])
    if figure == 3:
        return tuple(x * R0 for x in grid["x3"])
    if figure == 4:
        return tuple(t * US for t in grid["T4_us"])
    if figure == 5:
        if param == 1.0:
            return tuple(t * US for t in grid["T5_us"])
        s = math.sqrt(math.log(param))
        return tuple(float(f"{t * s:.6g}") * US for t in grid["Tr5_us"])
    return tuple(R0 + d * 1e-3 for d in grid["d6_mm"])


def paper_curves(grid_name="full", decrement=1.0):
    """The curves of Figs. 1 and 3-6 on grid ``grid_name`` (a key of :data:`GRIDS`); ``decrement``
    below 1: each under the damped train of that decrement in place of the paper's endless one
    (``pulse.decrement``; the one pulse is then its first hump, docs/model.md)."""
    from lumped.figures import figure_curves

    grid = GRIDS[grid_name]
    out = []
    for n in (1, 3, 4, 5, 6):
        for i, (label, scene, key, _) in enumerate(figure_curves(n)):
            raw = scene.raw
            if decrement != 1.0:
                raw = {**raw, "pulse": {**raw["pulse"], "decrement": float(decrement)}}
            g, p = raw["geometry"], raw["pulse"]
            param = {1: raw["powder"]["name"], 3: p["period"], 4: g["rod_radius"] / R0,
                     5: g["shell_radius"] / R0, 6: p["period"]}[n]
            param = round(param, 12) if isinstance(param, float) else param
            if n == 4 and "rods4" in grid and not any(abs(param - r) < 1e-9 for r in grid["rods4"]):
                continue
            out.append(PaperCurve(n, i, label, raw, key, _values(grid, n, param),
                                  "p_m0" if n == 1 else "rho_end", param))
    return out


def fem_cases(curves, elements, elements_powder_min):
    """The FE cases of ``curves``: ``{(figure, index, value): Case}`` (``comparisons.sweeps.spec.Case``;
    a point two curves share is one case) and the list of distinct cases; the mesh of
    :func:`elements_for`."""
    from fem.settings import scene_from_dict
    from lumped.scene import SceneError

    from ..sweeps.spec import Case, case_key

    at, made = {}, {}
    for c in curves:
        for v in c.values:
            raw = c.point_raw(v)
            raw = c.point_raw(v, elements_for(raw, elements, elements_powder_min))
            g, p = raw["geometry"], raw["pulse"]
            axes = {"powder.name": raw["powder"]["name"], "pulse.period": p["period"],
                    "pulse.amplitude": p["amplitude"], "geometry.rod_radius": g["rod_radius"],
                    "geometry.shell_radius": g["shell_radius"],
                    "fem.elements_powder": raw["fem"]["elements_powder"]}
            key = case_key(axes)
            if key not in made:
                try:
                    scene, err = scene_from_dict(raw, source="claims"), None
                except SceneError as e:
                    scene, err = None, str(e)
                made[key] = Case(len(made), axes, key, raw, scene, err)
            at[(c.figure, c.index, v)] = made[key]
    return at, list(made.values())
