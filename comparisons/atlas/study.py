"""The validity atlas of the lumped model: the split by cause (:mod:`comparisons.crosscheck.causes`)
over the parameters that decide it, per powder, on the sweep runner.

Panels (per powder): ``(T, r_m/R0)`` without a shell and with the paper's shell ``R_c0/R0 = 1.1``;
``(T, R_c0/R0)`` at ``r_m/R0 = 0.1``; ``(T, p_m/p_m0*)`` at ``r_m/R0 = 0.1``, ``R_c0/R0 = 1.1``
(``p_m0*``: the powder's lowest threshold amplitude, :func:`threshold_minimum`); ``(T, r_m/R0)``
with the shell at :data:`LOW` ``p_m0*`` (the paper's amplitudes). The first three are driven at
:data:`FRACTION` of ``p_m0*``. ``R0 = 10 mm`` throughout (scale law 1 of docs/model.md).

Each point is one case of :func:`point_model`: the split at two FE meshes (:func:`elements_powder`, the
second twice as fine), the explicit integrator throughout (the FE's primary one); the endless
train (the paper's signal), compared on a finite one where the lumped model creeps (the column
``cycles``); where the FE under it ends ``recompacting``, the columns ``fem_ended_by``,
``train_gain_per_period`` and ``train_rho_limit`` say so.
"""
import math
from typing import Any

import numpy as np

from lumped.atlas_data import decrement_of
from lumped.scene import Scene

from ..errors import BadInput

R0 = 10e-3
POINT = "comparisons.atlas.study:point_model"
#: The periods (us): log-spaced over the short pulses (14, 2-50 us), then every
#: :data:`PERIOD_STEP_US` up to 300 us. The uniformity part swings with the period, evenly in T, about
#: 3.5 compaction-wave transit times apart (``period_wave``, :mod:`lumped.groups`; docs/results.md,
#: "The uniformity part's swings with the period"): a step of 10 us is 0.55 transit times on the
#: thickest layer at 0.45 ``p_m0*`` and 0.9 at 0.9 ``p_m0*`` (AM), a quarter of a swing or less
#: where they live (``period_wave`` > 4, T > 50 us on thick layers). The 2026-12 atlas had 10 periods
#: log-spaced over 2-300 us (:data:`PERIODS_US_2026_12`).
PERIOD_STEP_US = 10.0
PERIODS_US = (tuple(float(x) for x in np.round(np.geomspace(2.0, 50.0, 14), 3))
              + tuple(float(x) for x in np.arange(60.0, 300.0 + 1e-9, PERIOD_STEP_US)))
PERIODS_US_2026_12 = tuple(float(x) for x in np.round(np.geomspace(2.0, 300.0, 10), 3))
#: The long periods (> 50 us) of the panels with a shell other than the (T, r_m/R0) one at the
#: paper's: every 50 us (and 60), a subset of :data:`PERIODS_US` (their points cost 5-10 times a
#: point without a shell: the whole axis there would take an hour on 2 shared cores).
LONG_SPARSE_US = (60.0, 100.0, 150.0, 200.0, 250.0, 300.0)
RODS = (0.0, 0.1, 0.3, 0.5, 0.7, 0.85, 0.95, 0.99)
#: The shells: 2.5 and 4 added to the 2026-12 atlas's (:data:`SHELLS_2026_12`), where the thick
#: shells' parts change fastest (the issue's R_c0/R0 3.6 lay between 3 and 5).
SHELLS = (1.0, 1.05, 1.1, 1.25, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0)
SHELLS_2026_12 = (1.0, 1.05, 1.1, 1.25, 1.5, 2.0, 3.0, 5.0)
FRACTIONS = (0.1, 0.15, 0.2, 0.3, 0.45, 0.6, 0.75, 0.9)
#: The damped trains' decrements (``pulse.decrement``: each hump's envelope that times the
#: previous one's, a capacitor bank's discharge; docs/model.md): the atlas's grid is run again at
#: each (:func:`damped_points`), beside the endless train (decrement 1). The held-out scenes' grid
#: (:data:`comparisons.atlas.heldout.GRID`) is drawn off 0.3, 0.6, 0.9; 0.95 was added where the
#: recompaction part changes fastest, between 0.9 and the endless train (docs/results.md, "Damped
#: trains in the atlas").
DECREMENTS = (0.3, 0.6, 0.9, 0.95)
#: The prefix of a damped point's panel names.
DAMPED = "damped "
FRACTION = 0.45  # p_m / p_m0* of the r_m and R_c0 panels (the default scene's AM at 0.5 GPa)
LOW = 0.15  # p_m / p_m0* of the low-amplitude r_m panel (the paper's Figs. 3-6: AM 0.2, alpha-AM 0.3 GPa)
MAP_SHELL = 1.1  # the shell of the second (T, r_m/R0) panel
RC_ROD = 0.1  # r_m/R0 of the (T, R_c0/R0) and (T, p_m/p_m0*) panels
#: Powder elements of the finer mesh across a thick layer; elements are of one size,
#: ``0.9 R0 / ELEMENTS_POWDER``, across thinner layers, but never fewer than
#: :data:`ELEMENTS_POWDER_MIN`.
ELEMENTS_POWDER = 16
ELEMENTS_POWDER_MIN = 4
#: The FE runs' step limit, estimated to their time cap (the FE's default refuses a few slow points
#: on thin layers, whose cap lies 30 periods out while they come to rest in two or three).
MAX_STEPS = 1e8
#: The dominant causes, in the order of their code (``dominant_code``, for maps).
DOMINANT = ("none", "uniformity", "elastic", "recompaction")

#: (name, x key, y key, fixed values) of the panels; y is r_m/R0, R_c0/R0 or p_m/p_m0*.
PANELS = (("rod, no shell", "r_m_R0", {"R_c0_R0": 1.0, "fraction": FRACTION}),
          (f"rod, shell {MAP_SHELL:g}", "r_m_R0", {"R_c0_R0": MAP_SHELL, "fraction": FRACTION}),
          (f"shell, rod {RC_ROD:g}", "R_c0_R0", {"r_m_R0": RC_ROD, "fraction": FRACTION}),
          (f"amplitude, rod {RC_ROD:g}, shell {MAP_SHELL:g}", "fraction",
           {"r_m_R0": RC_ROD, "R_c0_R0": MAP_SHELL}),
          (f"rod, shell {MAP_SHELL:g}, p_m {LOW:g} p_m0*", "r_m_R0", {"R_c0_R0": MAP_SHELL, "fraction": LOW}))


def elements_powder(r_m_R0, elements=ELEMENTS_POWDER):
    """Powder elements of a point's finer mesh (its ``fem.elements_powder``): ``elements`` across a
    layer of ``0.9 R0``, the same element size across thinner ones, at least
    :data:`ELEMENTS_POWDER_MIN`."""
    return max(ELEMENTS_POWDER_MIN, min(elements, round(elements * (1.0 - r_m_R0) / 0.9)))


def point_model(scene: Scene) -> dict:
    """One point of the atlas: the cross-check's split by cause
    (:func:`comparisons.crosscheck.causes.split`) at two meshes, the scene's and half of it.

    Parameters
    ----------
    scene : lumped.scene.Scene
        The point's scene (as validated by ``fem.load_scene``: its ``[fem]`` mesh is the finer one).

    Returns
    -------
    dict
        JSON-able (SI): ``rel_diff`` and ``rel_err`` (FE against lumped), the parts by cause
        (``uniformity``, ``elastic``, ``recompaction`` and their errors), ``dominant_cause``, the
        lumped and FE densities of the train, the one pulse and the stiff limit, the meshes'
        convergence (``conv_*``), the FE's porosity spread, what the stiff limit took.

    Examples
    --------
    The default scene on 8 powder elements (the atlas's own coarse meshes):

    >>> import fem
    >>> from comparisons.atlas import point_model
    >>> p = point_model(fem.load_scene("scenes/default.toml", {"fem.elements_powder": 8}))
    >>> f"{100 * p['rel_diff']:+.2f} %", p["lumped_ended_by"]
    ('+0.81 %', 'rest')
    """
    from ..crosscheck import causes

    sp = causes.split(scene, levels=2, max_steps=MAX_STEPS)
    tr, one, st = sp.train, sp.one, sp.stiff
    L, L1 = sp.lumped.rho_end, sp.lumped_one.rho_end

    def conv(lad, ref):
        return abs(lad.rows[-1]["rho_end"] - lad.rows[0]["rho_end"]) / ref

    fin = tr.rows[-1]
    runs = [tr] + [x for x in (one, st) if x is not tr]
    summ = sp.summary()
    out = {"rel_diff": sp.rel_diff, "rel_err": sp.rel_err, **summ,
           "dominant_code": DOMINANT.index(summ["dominant_cause"]),
           "one_pulse_rel_diff": sp.one_pulse_rel_diff,
           "lumped_rho_end": L, "lumped_rho_one": L1, "lumped_ended_by": sp.lumped.ended_by,
           "lumped_reached_zero": bool(sp.lumped.reached_zero), "lumped_theta_end": sp.lumped.theta_end,
           "fem_rho_end": tr.value, "fem_rho_one": one.value, "fem_rho_stiff": st.value,
           "conv_train": conv(tr, L), "conv_one": conv(one, L1), "conv_stiff": conv(st, L1),
           "theta_spread": fin["theta_max"] - fin["theta_min"], "theta_std": fin["theta_std"],
           "stiff_theta_spread": st.rows[-1]["theta_max"] - st.rows[-1]["theta_min"],
           "stiff_scale": sp.stiff_limit.scale, "stiff_change": sp.stiff_limit.change,
           "stiff_converged": sp.stiff_limit.converged,
           "fem_ended_by": fin["ended_by"], "fem_t_end": fin["t_end"], "max_tension": fin["max_tension"],
           "cycles": sp.scene.pulse.cycles or 0, "elements_powder": fin["elements_powder"],
           "fem_runs": sum(len(x.rows) for x in runs) + sp.stiff_limit.search_runs - 1,
           "fem_steps": sum(r["steps"] for x in runs for r in x.rows),
           "notes": " ".join(sp.notes)}
    from ..crosscheck.runs import gain_per_period

    last = tr.results[-1]
    out["train_gain_per_period"] = (0.0 if fin["ended_by"] in ("rest", "zero_porosity") else
                                    last.recompaction_rate if fin["ended_by"] == "recompacting" else
                                    gain_per_period(last, scene.pulse.period))
    out["train_rho_limit"] = last.rho_limit
    return out


def threshold_minimum(powder):
    """(T*, p_m0*): the minimum over the period of the lumped threshold ``p_m0(T)`` of the powder in
    the paper's reference geometry (Fig. 1: r_m = 1 mm, R_c0 = 11 mm; docs/model.md)."""
    from scipy.optimize import minimize_scalar

    from fem.settings import scene_from_dict
    from lumped.solver import Prepared
    from lumped.threshold import p_m0

    s = scene_from_dict(raw_scene(powder, 29e-6, 0.1, 1.1, 1e9))
    prep = Prepared(s)
    f = minimize_scalar(lambda T: p_m0(s, T=T * 1e-6, rtol=1e-5, prepared=prep), bounds=(5.0, 80.0),
                        method="bounded", options={"xatol": 0.2})
    return f.x * 1e-6, float(f.fun)


def raw_scene(powder, T, r_m_R0, R_c0_R0, p_m, elements=ELEMENTS_POWDER, decrement=1.0):
    """The scene of a point (plain data, SI): R0 = 10 mm, the endless train (damped by
    ``decrement`` below 1), :func:`elements_powder`."""
    pulse = {"amplitude": p_m, "period": T}
    if decrement != 1.0:
        pulse["decrement"] = decrement
    return {"geometry": {"rod_radius": r_m_R0 * R0, "powder_radius": R0, "shell_radius": R_c0_R0 * R0},
            "powder": {"name": powder}, "pulse": pulse,
            "fem": {"elements_powder": elements_powder(r_m_R0, elements), "integrator": "explicit"}}



def row_scene(row):
    """The lumped scene of a row of the atlas's table or of the held-out scenes' (its coordinates,
    SI, as numbers or strings): the scene whose validity is measured against the row's parts."""
    from lumped.scene import scene_from_dict

    raw = raw_scene(row["powder"], float(row["T"]), float(row["r_m_R0"]), float(row["R_c0_R0"]),
                    float(row["p_m"]), decrement=decrement_of(row))
    return scene_from_dict({k: v for k, v in raw.items() if k != "fem"})


def panel_periods(name, decrement=1.0):
    """The atlas's periods (us) on the panel ``name``: the whole :data:`PERIODS_US` on the two
    (T, r_m/R0) panels at 0.45 ``p_m0*`` (no shell, the paper's shell: where the uniformity part
    swings with the period) of the endless train, the short periods (<= 50 us) and
    :data:`LONG_SPARSE_US` on the others and on every panel of a damped train (``decrement`` below
    1, :func:`damped_points`: the endless train's swings are resolved by its own points, which a
    damped scene's estimate draws on too; the whole axis on the damped layers would cost 2432 more
    points, some 5 min of the atlas's 30 on 2 cores, for no better estimate off the grid:
    docs/results.md, "Damped trains in the atlas")."""
    if decrement == 1.0 and name in (PANELS[0][0], PANELS[1][0]):
        return PERIODS_US
    return tuple(T for T in PERIODS_US if T <= 50.0) + LONG_SPARSE_US


def points(powders, periods_us=None, rods=RODS, shells=SHELLS, fractions=FRACTIONS, panels=None,
           decrement=1.0):
    """The atlas's points: ``[(powder, T, r_m/R0, R_c0/R0, p_m/p_m0*, panel names)]``, each point
    once (a point on two panels names both); ``periods_us``: the periods of every panel (default
    the atlas's, :func:`panel_periods` at ``decrement``); ``panels``: the panel names to include
    (default all)."""
    axes = {"r_m_R0": rods, "R_c0_R0": shells, "fraction": fractions}
    seen: dict = {}
    for p in powders:
        for name, ykey, fixed in PANELS:
            if panels is not None and name not in panels:
                continue
            for T in (panel_periods(name, decrement) if periods_us is None else periods_us):
                for y in axes[ykey]:
                    pt = {**fixed, ykey: y}
                    key = (p, float(T), float(pt["r_m_R0"]), float(pt["R_c0_R0"]), float(pt["fraction"]))
                    seen.setdefault(key, []).append(name)
    return [(*k, tuple(v)) for k, v in seen.items()]


def damped_points(powders, decrements=DECREMENTS):
    """The atlas's grid (:func:`points`, on the damped layers' periods: :func:`panel_periods`)
    again at each of ``decrements``: ``[(powder, T, r_m/R0, R_c0/R0, p_m/p_m0*, panel names,
    decrement)]``, the panels named ``damped <panel>``."""
    return [(*pt[:5], tuple(DAMPED + n for n in pt[5]), float(d)) for d in decrements
            for pt in points(powders, decrement=d)]


def _unpack(pt):
    """``(powder, T, r_m/R0, R_c0/R0, p_m/p_m0*, names, decrement)`` of a point of :func:`points`
    (decrement 1) or :func:`damped_points`."""
    return (*pt[:6], float(pt[6]) if len(pt) > 6 else 1.0)


def cases(pts, amplitudes, elements=ELEMENTS_POWDER):
    """The sweep cases (:class:`comparisons.sweeps.spec.Case`) of the points; ``amplitudes``: ``{powder:
    p_m0*}`` (Pa)."""
    from fem.settings import scene_from_dict
    from lumped.scene import SceneError

    from ..sweeps.spec import Case, case_key

    out = []
    for k, pt in enumerate(pts):
        p, T, x, rc, f, _, dec = _unpack(pt)
        raw = raw_scene(p, T * 1e-6, x, rc, f * amplitudes[p], elements, dec)
        axes = {"powder.name": p, "pulse.period": raw["pulse"]["period"],
                "pulse.amplitude": raw["pulse"]["amplitude"],
                "geometry.rod_radius": raw["geometry"]["rod_radius"],
                "geometry.shell_radius": raw["geometry"]["shell_radius"],
                "fem.elements_powder": raw["fem"]["elements_powder"]}
        if dec != 1.0:  # the endless train's cases keep their keys (and their stored results)
            axes["pulse.decrement"] = dec
        try:
            scene, err = scene_from_dict(raw, source="atlas"), None
        except SceneError as e:
            scene, err = None, str(e)
        out.append(Case(k, axes, case_key(axes), raw, scene, err))
    return out


def run(case_list, store_path, workers=None, scheduler=None, progress=True, allow_mixed_versions=False,
        name="atlas"):
    """Run the cases on the sweep runner (resumable store) as the sweep ``name``; returns
    (SweepReport, stored row per case)."""
    from ..sweeps.caselist import CaseList
    from ..sweeps.runner import run_sweep
    from ..sweeps.store import Store

    with Store(store_path) as st:
        report = run_sweep(CaseList(name, tuple(case_list)), st, POINT, workers=workers,
                           scheduler=scheduler, progress=progress, allow_mixed_versions=allow_mixed_versions)
        rows = {(r["case_key"], r["scene_hash"]): r for r in st.rows(POINT)}
    return report, [rows.get((c.key, c.scene_hash)) for c in case_list]


#: The atlas table's leading columns (the point's coordinates); the point model's keys follow.
COORDS = ("powder", "panels", "T", "r_m_R0", "R_c0_R0", "fraction", "decrement", "p_m", "status", "error")


def table(pts, stored, amplitudes):
    """One row per point: its coordinates (:data:`COORDS`, SI) and the point model's results."""
    out = []
    for pt, r in zip(pts, stored, strict=True):
        p, T, x, rc, f, names, dec = _unpack(pt)
        res = (r or {}).get("results") or {}
        row = {"powder": p, "panels": ";".join(names), "T": T * 1e-6, "r_m_R0": x, "R_c0_R0": rc,
               "fraction": f, "decrement": dec, "p_m": f * amplitudes[p],
               "status": (r or {}).get("status", "not run"), "error": (r or {}).get("error")}
        row.update(res)
        out.append(row)
    return out


def ok_rows(rows):
    return [r for r in rows if r["status"] == "ok" and all(
        isinstance(r.get(f"rel_diff_{c}"), (int, float)) and math.isfinite(r[f"rel_diff_{c}"])
        for c in ("uniformity", "elastic", "recompaction"))]


#: Default limit of the map's estimated FE cost, in element-steps (:func:`check_cost`): the atlas's
#: own grid (2128 points) lies below 8.5e10 and its damped trains (:func:`damped_points`, 8512
#: points) at about 3e11 (upper estimates).
MAX_ELEMENT_STEPS = 5e11


def check_cost(cases, max_element_steps=MAX_ELEMENT_STEPS):
    """Estimate the map's FE cost before anything runs and refuse (:class:`BadInput`) a map above
    ``max_element_steps``, naming the estimate and the largest point. Each point's split
    (:func:`comparisons.crosscheck.causes.split`) runs two ladders of two meshes, the scene's train and one
    pulse (:func:`fem.refine.refined_plans`: each level's step estimate, :mod:`fem.cost`, an
    upper estimate), and the stiff-limit search (not counted: the estimate is what the ladders alone
    need, so a map refused needs at least that). A point the FE refuses by its own limits is left to
    fail when run (at once). Returns the estimate (element-steps: steps x elements, summed)."""
    from base.errors import InputError
    from fem.refine import refined_plans
    from lumped.scene import with_overrides
    from lumped.solver import Prepared

    total, worst = 0.0, (0.0, None)
    c: Any = None
    prepared: dict = {}  # (powder, geometry) -> its lumped Prepared: shared by a panel's periods, amplitudes
    for c in cases:
        if c.scene is None:
            continue
        cost = 0.0
        for scene in (c.scene, with_overrides(c.scene, {"pulse.cycles": 1})):
            key = (scene.powder, scene.geometry)
            try:
                prep = prepared.get(key) or prepared.setdefault(key, Prepared(scene))
                lum = prep.result(scene.pulse.load())
            except (InputError, FloatingPointError, ValueError):
                lum = None  # as fem.plan.solve_lumped: the FE's plan does without it
            try:
                plans = refined_plans(scene, 2, finest=True, lumped=lum, max_steps=math.inf,
                                      command="uniformity")
            except InputError:
                continue
            cost += sum(p.estimate.steps * p.estimate.elements for p in plans)
        total += cost
        worst = max(worst, (cost, c), key=lambda w: w[0])
    if total > max_element_steps:
        c = worst[1]
        assert c is not None  # a positive total has a largest point
        raise BadInput(f"the map's FE ladders are estimated at {total:.3g} element-steps (steps x elements, "
                       f"{len(cases)} points at --elements {c.axes['fem.elements_powder']} and half of it, "
                       f"the train and one pulse), more than --max-element-steps {max_element_steps:.3g}; "
                       f"the largest point, T = {c.axes['pulse.period'] * 1e6:g} us, R_c0 = "
                       f"{c.axes['geometry.shell_radius'] * 1e3:g} mm, {worst[0]:.3g}: use fewer or shorter "
                       f"periods, fewer points, fewer elements, or raise the limit")
    return total
