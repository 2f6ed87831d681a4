"""Compute the claims' curves: the FE points on the sweep runner (a resumable store, workers or a
Dask cluster), the lumped model in this process (milliseconds a point), assembled into one
:class:`comparisons.claims.measures.Curve` per model and paper curve.

Models (:data:`comparisons.claims.catalog.MODELS`): ``lumped`` (the paper's endless train; where
it ends by creep its value is the quasi-static limit of infinitely many periods, the paper's),
``fem`` (the FE under the endless train, to its own end: rest, or ``recompacting`` with a rate),
``fem_one_pulse``, ``lumped_one_pulse`` (the like-for-like comparison on a finite train).
"""
from dataclasses import dataclass

import numpy as np

from .cases import fem_cases, paper_curves
from .measures import Curve
from .runs import TRAINS

POINT = "comparisons.claims.runs:fem_point"
THRESHOLD = "comparisons.claims.runs:fem_threshold"
LOG_KEYS = ("pulse.period",)
#: What the points CSV keeps of an FE point besides its value and error.
FEM_COLUMNS = ("recompaction_rate", "rho_limit", "elements", "integrator", "theta_spread", "runs", "steps",
               "fem_runtime_s")


@dataclass(frozen=True)
class Computed:
    """``curves``: the :class:`comparisons.claims.cases.PaperCurve` list; ``data``: ``{model:
    {(figure, index): (PaperCurve, Curve)}}``; ``rows``: one dict per curve, point and model (the
    points CSV); ``sweeps``: the sweep runner's reports (or None for a store read as is)."""

    curves: list
    data: dict
    rows: list
    sweeps: tuple


def run_fem(curves, elements, elements_powder_min, store_path, workers=None, scheduler=None, progress=True,
            allow_mixed_versions=False, run=True):
    """The FE results ``{(figure, index, value): {train: result}}`` of the curves' points, run on
    the sweep runner where the store lacks them (``run=False``: only what the store holds)."""
    from ..sweeps.caselist import CaseList
    from ..sweeps.runner import run_sweep
    from ..sweeps.store import Store

    reports, out = [], {}
    groups = ((POINT, [c for c in curves if c.quantity == "rho_end"]),
              (THRESHOLD, [c for c in curves if c.quantity == "p_m0"]))
    with Store(store_path) as st:
        for target, cs in groups:
            if not cs:
                continue
            at, cases = fem_cases(cs, elements, elements_powder_min)
            if run:
                reports.append(run_sweep(CaseList(f"claims:{target.rpartition(':')[2]}", tuple(cases)), st,
                                         target, workers=workers, scheduler=scheduler, progress=progress,
                                         allow_mixed_versions=allow_mixed_versions))
            stored = {(r["case_key"], r["scene_hash"]): r for r in st.rows(target)}
            for where, case in at.items():
                r = stored.get((case.key, case.scene_hash))
                if r is None or r["status"] != "ok":
                    why = "not run" if r is None else f"failed: {r['error']}"
                    out[where] = {t: {"status": "failed", "why": why} for t in TRAINS}
                else:
                    out[where] = r["results"]
    return out, tuple(reports)


def _lumped_curves(pc, train_cycles):
    """The lumped model along a paper curve: per point ``(value, error, cruder, ended_by)``."""
    from fem.settings import scene_from_dict
    from lumped.scene import with_overrides

    from .runs import lumped_point, lumped_threshold

    out, shared, guess = [], {}, None
    for v in pc.values:
        scene = scene_from_dict(pc.point_raw(v))
        if train_cycles is not None:
            scene = with_overrides(scene, {"pulse.cycles": train_cycles})
        if pc.quantity == "p_m0":
            val, err, alt = lumped_threshold(scene, guess=guess)
            guess = val
            out.append((val, err, alt, "threshold"))
        else:
            prepared = shared if pc.key in ("pulse.period", "pulse.amplitude") else {}
            out.append(lumped_point(prepared, scene))
    return out


def _fem_flag(res):
    if res.get("status") != "ok":
        return f"{res.get('status', 'failed')}: {res.get('why', '')}"
    ended = res.get("ended_by")
    if ended in ("rest", "zero_porosity", None):
        return ""
    if ended == "recompacting" and res.get("recompaction_rate") is not None:
        return f"recompacting {100 * res['recompaction_rate']:.2g} %/period"
    return ended


def assemble(curves, fem):
    """``(data, rows)`` of :class:`Computed` from the FE results ``fem`` and the lumped model."""
    data = {m: {} for m in ("lumped", "fem", "fem_one_pulse", "lumped_one_pulse")}
    rows = []
    q = {"rho_end": ("rho_end", "rho_err", "rho_coarse"), "p_m0": ("p_m0", "p_m0_err", "p_m0_coarse")}
    for pc in curves:
        key = (pc.figure, pc.index)
        x = np.array(pc.values)
        for model, cycles in (("lumped", None), ("lumped_one_pulse", 1)):
            pts = _lumped_curves(pc, cycles)
            flags = tuple("creep" if e == "creep" else "" for *_, e in pts)
            data[model][key] = (pc, Curve(x, [p[0] for p in pts], [p[1] for p in pts], [p[2] for p in pts],
                                          flags, pc.key in LOG_KEYS))
            for v, (y, err, alt, ended), flag in zip(pc.values, pts, flags, strict=True):
                rows.append(_row(pc, v, model, y, err, alt, ended, flag))
        for model in TRAINS:
            vk, ek, ak = q[pc.quantity]
            res = [fem.get((pc.figure, pc.index, v), {}).get(model, {"status": "failed", "why": "not run"})
                   for v in pc.values]
            ok = [r.get("status") == "ok" for r in res]
            y = [r[vk] if k else np.nan for r, k in zip(res, ok, strict=True)]
            e = [r[ek] if k else np.nan for r, k in zip(res, ok, strict=True)]
            a = [r[ak] if k else np.nan for r, k in zip(res, ok, strict=True)]
            flags = tuple(_fem_flag(r) for r in res)
            data[model][key] = (pc, Curve(x, y, e, a, flags, pc.key in LOG_KEYS))
            for v, r, yy, ee, aa, flag in zip(pc.values, res, y, e, a, flags, strict=True):
                rows.append({**_row(pc, v, model, yy, ee, aa, r.get("ended_by"), flag),
                             **{k: r.get(k) for k in FEM_COLUMNS}})
    return data, rows


def _row(pc, v, model, y, err, alt, ended_by, flag):
    return {"figure": pc.figure, "curve": pc.label, "key": pc.key, "value": float(v), "model": model,
            "quantity": pc.quantity, "y": y, "err": err, "y_cruder": alt, "ended_by": ended_by, "flag": flag}


def compute(grid="full", store_path=None, elements=None, workers=None, scheduler=None, progress=True,
            allow_mixed_versions=False, run=True, decrement=1.0):
    """Everything the claims need on ``grid`` (:data:`comparisons.claims.cases.GRIDS`): a
    :class:`Computed`. ``elements``: the finer FE mesh across a layer of ``R0`` (default the
    grid's; :func:`comparisons.claims.cases.elements_for`); ``decrement``: a damped train's in
    place of the endless train (:func:`comparisons.claims.cases.paper_curves`)."""
    from .cases import GRIDS

    curves = paper_curves(grid, decrement)
    g = GRIDS[grid]
    fem, reports = run_fem(curves, elements or g["elements"], g["elements_powder_min"], store_path, workers,
                           scheduler, progress, allow_mixed_versions, run)
    data, rows = assemble(curves, fem)
    return Computed(curves, data, rows, reports)
