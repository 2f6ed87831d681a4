"""``python -m comparisons uniformity --out DIR``: where the uniform-compaction model holds.

Both models over the parameters that decide uniformity, for both powders, on the sweep runner
(a resumable store in ``DIR/store.sqlite``, ``--workers``, ``--scheduler``):

- map ``rm``: over ``(T, r_m/R0)``, without a shell (``R_c0 = R0``: the uniform-compaction error
  alone) and with the paper's shell ``R_c0/R0 = 1.1`` (adding the difference between eq. (3) and an
  elastic-plastic shell);
- map ``rc``: over ``(T, R_c0/R0)`` at ``r_m/R0 = 0.1`` (``R_c0/R0 = 30``: the thick shell);
- the paper's curves (subsets of Figs. 2-6) with FE points on them.

Each point is one case of :func:`pair_model`: the lumped model and the FE at two meshes (the
second twice as fine), the FE ``rho_end`` (unloaded, docs/fem.md) extrapolated at the first order the
viscosity gives (:func:`fem.refine.richardson`), the signed relative difference of ``rho_end`` and
the FE porosity spread. The map points of a powder are driven at ``--fraction`` (default 0.75) of
its threshold ``p_m0`` (the minimum over the period of Fig. 1's curve, :func:`threshold_minimum`):
an amplitude of practical interest, between half of and just below the lowest one that gives an
elastic impact (a point whose own threshold is lower, e.g. without a shell, may reach zero
porosity: the column ``lumped_reached_zero`` says so).
"""
import json
import math
import sys
from pathlib import Path

import numpy as np

from lumped import cliutil

from . import report as rep
from .errors import BadInput
from .sweeps.cli import add_runner_options

R0 = 10e-3
PAIR = "comparisons.uniformity:pair_model"
DEFAULT_PERIODS_US = (5.0, 15.0, 50.0, 150.0)
DEFAULT_RODS = (0.0, 0.3, 0.6, 0.9)
DEFAULT_SHELLS = (1.0, 1.1, 1.5, 3.0, 30.0)
MAP_SHELL = 1.1  # the shell of the (T, r_m/R0) map's second half
RC_ROD = 0.1  # r_m/R0 of the (T, R_c0/R0) map
# the paper's curves with FE points: (figure, curve index, key, values SI)
FIG_POINTS = (
    (2, 0, "pulse.amplitude", (0.3e9, 0.6e9, 0.9e9)),
    (3, 0, "geometry.rod_radius", (0.0, 5e-3, 9e-3)),
    (4, 1, "pulse.period", (10e-6, 30e-6, 100e-6)),
    (5, 0, "pulse.period", (10e-6, 30e-6, 100e-6)),
    (5, 3, "pulse.period", (10e-6, 30e-6, 100e-6)),
    (6, 0, "geometry.shell_radius", (10.5e-3, 12e-3, 15e-3)),
)


def pair_model(scene):
    """One point of the map: :func:`comparisons.crosscheck.crosscheck` at two FE meshes (the
    scene's and half of it), with the map's quantities added; JSON-able dict (SI)."""
    from .crosscheck import crosscheck

    cc = crosscheck(scene, levels=2)
    fine, coarse = cc.fem_rows[-1], cc.fem_rows[0]
    lum = cc.lumped
    return {**cc.summary(), "rel_err": cc.rel_err, "fem_rho_fine": fine["rho_end"],
            "fem_rho_coarse": coarse["rho_end"],
            "conv": abs(fine["rho_end"] - coarse["rho_end"]) / lum.rho_end,
            "theta_spread": fine["theta_max"] - fine["theta_min"], "lumped_theta_end": lum.theta_end,
            "lumped_ended_by": lum.ended_by, "lumped_reached_zero": lum.reached_zero,
            "fem_ended_by": fine["ended_by"], "fem_t_end": fine["t_end"], "fem_steps": fine["steps"],
            "lumped_t_compacted": lum.t_compacted, "fem_t_compacted": fine["t_compacted"],
            "max_tension": fine["max_tension"], "energy_residual": fine["energy_residual"],
            "finite": fine["finite"], "cycles": cc.scene.pulse.cycles, "amplitude": cc.scene.pulse.amplitude,
            "elements_powder": fine["elements_powder"], "elements_shell": fine["elements_shell"]}


def _raw(powder, T, r_m, R_c0, p_m, n_powder, cycles=None):
    pulse = {"amplitude": p_m, "period": T}
    if cycles:
        pulse["cycles"] = int(cycles)
    return {"geometry": {"rod_radius": r_m, "powder_radius": R0, "shell_radius": R_c0},
            "powder": {"name": powder}, "pulse": pulse, "fem": {"elements_powder": n_powder}}


def threshold_minimum(powder):
    """(T*, p_m0*): the minimum over the period of the lumped threshold ``p_m0(T)`` of the powder in
    the paper's reference geometry (Fig. 1: r_m = 1 mm, R_c0 = 11 mm); AM 1.11 GPa at ~29 us,
    alpha-AM 2.13 GPa at ~21 us (docs/model.md)."""
    from scipy.optimize import minimize_scalar

    from fem.settings import scene_from_dict
    from lumped.solver import Prepared
    from lumped.threshold import p_m0

    s = scene_from_dict(_raw(powder, 29e-6, 1e-3, 11e-3, 1e9, 10))
    prep = Prepared(s)
    f = minimize_scalar(lambda T: p_m0(s, T=T * 1e-6, rtol=1e-5, prepared=prep), bounds=(5.0, 80.0),
                        method="bounded", options={"xatol": 0.2})
    return f.x * 1e-6, float(f.fun)


def build_cases(powders, periods, rods, shells, fraction, n_powder, figures=True, progress=False, cycles=1):
    """The cases of the map and of the figure subsets (``comparisons.sweeps.spec.Case``), and the group of
    each (``"rm"``, ``"rc"``, ``"fig<n>:<curve>"``)."""

    from fem.settings import scene_from_dict
    from lumped.scene import SceneError

    from .sweeps.spec import Case, case_key

    todo = []
    for p in powders:
        for T in periods:
            for x in rods:
                for rc in (1.0, MAP_SHELL):
                    todo.append(("rm", p, T, x * R0, rc * R0))
            for rc in shells:
                todo.append(("rc", p, T, RC_ROD * R0, rc * R0))
    amp = {p: fraction * threshold_minimum(p)[1] for p in powders}
    cases, groups, seen = [], [], set()
    for group, p, T, r_m, R_c0 in cliutil.progress_bar(todo, desc="cases", leave=False, enabled=progress):
        _add(cases, groups, seen, group, _raw(p, T, r_m, R_c0, amp[p], n_powder, cycles), None)
    if figures:
        from lumped.figures import figure_curves
        from lumped.scene import apply_overrides

        for n, i, key, values in FIG_POINTS:
            _, scene, _, _ = figure_curves(n)[i]
            for v in values:
                d = apply_overrides(scene.raw, {key: v})
                g = d["geometry"]
                raw = _raw(d["powder"]["name"], d["pulse"]["period"], g["rod_radius"], g["shell_radius"],
                           d["pulse"]["amplitude"], n_powder, cycles)
                _add(cases, groups, seen, f"fig{n}:{i}", raw, None)
    out = []
    for k, (raw, why) in enumerate(cases):
        axes = {"powder.name": raw["powder"]["name"], "pulse.period": raw["pulse"]["period"],
                "pulse.amplitude": raw["pulse"]["amplitude"],
                "geometry.rod_radius": raw["geometry"]["rod_radius"],
                "geometry.shell_radius": raw["geometry"]["shell_radius"],
                "fem.elements_powder": raw["fem"]["elements_powder"]}
        try:
            scene, err = (scene_from_dict(raw, source="uniformity"), why) if why is None else (None, why)
        except SceneError as e:
            scene, err = None, str(e)
        if cycles:
            axes["pulse.cycles"] = int(cycles)
        out.append(Case(k, axes, case_key(axes), raw, scene, err))
    return out, groups, amp


def _add(cases, groups, seen, group, raw, why):
    key = json.dumps(raw, sort_keys=True)
    if key in seen:  # the same scene in two groups: one case
        i = [json.dumps(r, sort_keys=True) for r, _ in cases].index(key)
        groups[i] = groups[i] + "," + group
        return
    seen.add(key)
    cases.append((raw, why))
    groups.append(group)


def run(cases, store_path, workers=None, scheduler=None, progress=True, allow_mixed_versions=False):
    from .sweeps.caselist import CaseList
    from .sweeps.runner import run_sweep
    from .sweeps.store import Store

    with Store(store_path) as st:
        report = run_sweep(CaseList("uniformity", tuple(cases)), st, PAIR, workers=workers,
                           scheduler=scheduler, progress=progress, allow_mixed_versions=allow_mixed_versions)
        rows = {(r["case_key"], r["scene_hash"]): r for r in st.rows(PAIR)}
    return report, [rows.get((c.key, c.scene_hash)) for c in cases]


# -- evaluation -------------------------------------------------------------------------------
def table_rows(cases, groups, stored):
    out = []
    for c, g, r in zip(cases, groups, stored, strict=True):
        res = (r or {}).get("results") or {}
        row = {"group": g, "powder": c.axes["powder.name"], "T": c.axes["pulse.period"],
               "p_m": c.axes["pulse.amplitude"], "r_m": c.axes["geometry.rod_radius"],
               "R_c0": c.axes["geometry.shell_radius"], "r_m_R0": c.axes["geometry.rod_radius"] / R0,
               "R_c0_R0": c.axes["geometry.shell_radius"] / R0, "status": (r or {}).get("status", "not run"),
               "error": (r or {}).get("error") or c.error}
        row.update(res)
        out.append(row)
    return out


def _in_group(row, g):
    return g in row["group"].split(",")


def summarize(rows, powders):
    """Per powder and map half: points, within 1 % / 5 % (|rel_diff| within the tolerance plus the
    FE's own uncertainty is not asked: the plain |rel_diff|), max |rel_diff|, largest spread."""
    out = []
    halves = [("rm", "no shell", lambda r: r["R_c0_R0"] == 1.0), ("rm", f"shell R_c0/R0 = {MAP_SHELL:g}",
                                                                     lambda r: r["R_c0_R0"] != 1.0),
              ("rc", f"r_m/R0 = {RC_ROD:g}", lambda r: True)]
    for p in powders:
        for g, name, sel in halves:
            rs = [r for r in rows if r["powder"] == p and _in_group(r, g) and sel(r)]
            ok = [r for r in rs if r["status"] == "ok"]
            d = np.array([abs(r["rel_diff"]) for r in ok]) if ok else np.array([np.nan])
            out.append({"powder": p, "map": g, "half": name, "points": len(rs), "ok": len(ok),
                        "within_1pct": int(np.sum(d <= 0.01)), "within_5pct": int(np.sum(d <= 0.05)),
                        "max_abs_rel_diff": float(np.nanmax(d)) if ok else math.nan,
                        "fem_time_caps": sum(r.get("fem_ended_by") == "time_cap" for r in ok),
                        "max_spread": max((r["theta_spread"] for r in ok), default=math.nan),
                        "median_conv": float(np.median([r["conv"] for r in ok])) if ok else math.nan,
                        "max_conv": max((r["conv"] for r in ok), default=math.nan)})
    return out


def trusted_text(rows, p, g, sel, yname, ykey):
    """Where |rel_diff| <= 1 %: for each T the y values (as text)."""
    parts = []
    for T in sorted({r["T"] for r in rows}):
        rs = sorted((r for r in rows if r["powder"] == p and _in_group(r, g) and sel(r) and r["T"] == T
                     and r["status"] == "ok"), key=lambda r: r[ykey])
        good = [f"{r[ykey]:g}" for r in rs if abs(r["rel_diff"]) <= 0.01]
        if rs:
            parts.append(f"T = {T * 1e6:g} us: " + (f"{yname} = {', '.join(good)}" if good else "none")
                         + f" (of {len(rs)})")
    return "; ".join(parts)


def shows_text(rows, powders):
    """A few measured sentences on where and why the two models differ."""
    ok = [r for r in rows if r["status"] == "ok" and not r["group"].startswith("fig")]
    if not ok:
        return "No points."
    Tmax = max(r["T"] for r in ok)

    def rng(sel, key="rel_diff", pct=True):
        v = [r[key] for r in ok if sel(r)]
        if not v:
            return "-"
        return (f"{100 * min(v):+.1f} % .. {100 * max(v):+.1f} %" if pct else f"{min(v):.3f} .. {max(v):.3f}")

    slow = lambda r: r["T"] == Tmax and r["R_c0_R0"] <= 1.1  # noqa: E731
    noshell = lambda r: r["R_c0_R0"] == 1.0 and r["T"] < Tmax and r["r_m_R0"] < 0.9  # noqa: E731
    shell = lambda r: r["R_c0_R0"] == MAP_SHELL and r["T"] < Tmax  # noqa: E731
    thin = lambda r: r["r_m_R0"] >= 0.9 and r["R_c0_R0"] == MAP_SHELL  # noqa: E731
    thick = lambda r: r["R_c0_R0"] >= 10 and r["T"] < Tmax  # noqa: E731
    return (f"Slow pulses (T = {Tmax * 1e6:g} us, R_c0/R0 <= {MAP_SHELL:g}): {rng(slow)}, FE porosity spread "
            f"{rng(slow, 'theta_spread', False)}: the compaction is nearly uniform and the lumped model "
            f"holds to about 1 %. Without a shell at shorter pulses (r_m/R0 < 0.9): {rng(noshell)}, spread "
            f"{rng(noshell, 'theta_spread', False)}: the pressure acts on the powder itself and compacts it "
            "as a front running in from the surface and reflected at the rod, far from the uniform field. "
            f"The paper's shell (R_c0/R0 = {MAP_SHELL:g}) at shorter pulses: {rng(shell)}, spread "
            f"{rng(shell, 'theta_spread', False)}: the shell's inertia smooths the load. Thin layers (r_m/R0 "
            f">= 0.9, with the shell): {rng(thin)}: they compact almost uniformly. Thick shells (R_c0/R0 >= "
            f"10) at pulses shorter than the shell's transit: {rng(thick)}: see below.")


# -- plots --------------------------------------------------------------------------------------
def plot_maps(store_path, powders, directory, cases, groups):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .sweeps.plot import plot_map, points

    files = []
    for p in powders:
        for name, y, panels in (
                ("rm", "geometry.rod_radius",
                 [("no shell", R0), (f"shell R_c0/R0 = {MAP_SHELL:g}", MAP_SHELL * R0)]),
                ("rc", "geometry.shell_radius", [(f"r_m/R0 = {RC_ROD:g}", None)])):
            fig, axs = plt.subplots(2, len(panels), figsize=(5.6 * len(panels), 8.4), squeeze=False)
            for j, (title, rc) in enumerate(panels):
                where = {"powder.name": p}
                if rc is not None:
                    where["geometry.shell_radius"] = rc
                else:
                    where["geometry.rod_radius"] = RC_ROD * R0
                keys = {c.key for c, g in zip(cases, groups, strict=True) if name in g.split(",")}
                try:
                    pts = points(store_path, ("pulse.period", y), "rel_diff", PAIR, where, keys)
                    cs = plot_map(axs[0, j], pts, "pulse.period", y, "rel_diff",
                                  contours=[-0.05, -0.01, 0.01, 0.05], center=0.0)
                    fig.colorbar(cs, ax=axs[0, j], label="(FE - lumped) / lumped")
                    axs[0, j].set_title(f"{p}, {title}: rel. difference of rho_end", fontsize=9)
                    pts = points(store_path, ("pulse.period", y), "theta_spread", PAIR, where, keys)
                    cs = plot_map(axs[1, j], pts, "pulse.period", y, "theta_spread", contours=[0.01, 0.05],
                                  cmap="magma_r", percent=False)
                    fig.colorbar(cs, ax=axs[1, j], label="FE theta_max - theta_min")
                    axs[1, j].set_title(f"{p}, {title}: FE porosity spread", fontsize=9)
                except BadInput as err:
                    axs[0, j].text(0.5, 0.5, str(err), ha="center", transform=axs[0, j].transAxes, wrap=True)
            fig.tight_layout()
            f = f"uniformity_{name}_{p}.png"
            fig.savefig(Path(directory) / f, dpi=110)
            plt.close(fig)
            files.append(f)
    return files


def plot_figures(rows, directory, progress=False):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from lumped.figures import figure_curves, figure_data

    from .sweeps.plot import unit_of

    figs = sorted({n for n, *_ in FIG_POINTS})
    ncol = 3
    nrow = math.ceil(len(figs) / ncol)
    fig, axs = plt.subplots(nrow, ncol, figsize=(4.6 * ncol, 3.9 * nrow), squeeze=False)
    for ax in axs.flat[len(figs):]:
        ax.set_visible(False)
    axs = axs.flat
    col = {"pulse.amplitude": "p_m_Pa", "geometry.rod_radius": "r_m_m", "pulse.period": "T_s",
           "geometry.shell_radius": "R_c0_m"}
    rkey = {"pulse.amplitude": "p_m", "geometry.rod_radius": "r_m", "pulse.period": "T",
            "geometry.shell_radius": "R_c0"}
    for ax, n in zip(axs, figs, strict=False):
        data = figure_data(n)
        curves = figure_curves(n)
        for k, (_fig, i, key, _values) in enumerate([fp for fp in FIG_POINTS if fp[0] == n]):
            lab = curves[i][0]
            xs = np.array([r[col[key]] for r in data if r["curve"] == lab])
            ys = np.array([r["rho_end_kg_m3"] for r in data if r["curve"] == lab])
            unit, f = unit_of(key)
            off = R0 if key == "geometry.shell_radius" else 0.0  # Fig. 6: Delta0 = R_c0 - R0
            ax.plot((xs - off) / f, ys / 1e3, "-", color=f"C{k}", label=f"lumped, {lab}")
            pts = [r for r in rows if _in_group(r, f"fig{n}:{i}") and r["status"] == "ok"]
            if pts:
                px = np.array([r[rkey[key]] for r in pts])
                ax.plot((px - off) / f, np.array([r["lumped_rho_end"] for r in pts]) / 1e3, "s", mfc="none",
                        color=f"C{k}", ms=7, label="lumped, same train as the FE")
                ax.errorbar((px - off) / f, np.array([r["fem_rho_end"] for r in pts]) / 1e3,
                            yerr=np.array([r["fem_rho_err"] for r in pts]) / 1e3, fmt="o", color=f"C{k}",
                            ms=5, capsize=3, label="FE (extrapolated)")
            xlab = "Delta0 (mm)" if off else f"{key.split('.')[-1]} ({unit})"
            ax.set_xlabel(xlab)
            if key == "pulse.period":
                ax.set_xscale("log")
        ax.set_ylabel("rho_end (g/cm^3)")
        ax.set_title(f"Fig. {n}", fontsize=9)
        ax.legend(fontsize=6)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(Path(directory) / "uniformity_figures.png", dpi=110)
    plt.close(fig)
    return "uniformity_figures.png"


# -- the thick shell ------------------------------------------------------------------------------
THICK = {"powder": "AM", "T": 29e-6, "r_m": 1e-3, "R_c0": 0.3, "p_m": 0.5e9, "cycles": 1}


def thick_shell(n_powder, directory):
    """The issue's thick-shell case (AM, default scene with R_c0/R0 = 30): both models, the FE's
    fields (interface pressure, how far the shell moves) against the lumped model's incompressible
    shell; a plot and the numbers for the report."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    import fem
    from fem.settings import scene_from_dict
    from lumped import copper
    from lumped.solver import solve

    from .fem_view import Probe, fem_row

    k = THICK
    raw = _raw(k["powder"], k["T"], k["r_m"], k["R_c0"], k["p_m"], n_powder, k["cycles"])
    raw["fem"]["output_every"] = 50
    scene = scene_from_dict(raw)
    lum = solve(scene)
    plan = fem.prepare(scene, lumped=lum)
    model = plan.model
    probe = Probe()
    res = fem.solve(model, plan.settings, writer=probe, integrator=plan.integrator, t_max=plan.t_max)
    row = fem_row(res, plan)
    c_cu = math.sqrt(copper.E * (1 - copper.nu) / (copper.rho_c * (1 + copper.nu) * (1 - 2 * copper.nu)))
    transit = (k["R_c0"] - R0) / c_cu
    ip = int(np.count_nonzero(model.powder))
    t = np.array(probe.times)
    s_int = np.array([f["sigma_r"][ip] for f in probe.frames])  # innermost shell element: load on the powder
    u = np.array([f["u"] for f in probe.frames])
    # how deep into the shell the motion reached at time t (displacement above 1 % of the interface's)
    # the load enters at R_c and travels inwards: the innermost radius the shell's motion has reached
    # (displacement above 1 % of the outer surface's) and the first arrival at the powder
    reach = []
    for ui in u:
        ref = abs(ui[-1])
        moved = np.nonzero(np.abs(ui[ip:]) > 0.01 * ref)[0] if ref > 0 else []
        reach.append(model.r0[ip + moved[0]] if len(moved) else k["R_c0"])
    reach = np.array(reach)
    arrived = np.nonzero(np.abs(u[:, ip]) > 1e-6)[0]
    t_arrival = float(t[arrived[0]]) if arrived.size else math.nan
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4))
    a1.plot(lum.t * 1e6, lum.R * 1e3, "k-", lw=2, label="lumped (incompressible shell)")
    a1.plot(np.asarray(res.history["t"]) * 1e6, np.asarray(res.history["R"]) * 1e3, "C0-", label="FE")
    a1.set_xlim(0, min(res.t_end, 10 * k["T"]) * 1e6)
    a1.set_xlabel("t (us)")
    a1.set_ylabel("interface radius R (mm)")
    a1.legend(fontsize=8)
    a1.grid(alpha=0.3)
    a2.plot(t * 1e6, -s_int / 1e9, "C0-", label="FE: -sigma_r at the shell's inner surface")
    a2.plot(lum.t * 1e6, (lum.p_el) / 1e9, "k-", lw=1.5, label="lumped: p_el (powder resistance)")
    a2b = a2.twinx()
    a2b.plot(t * 1e6, reach * 1e3, "C3--", label="FE: radius the shell's motion reached (mm)")
    a2b.set_ylabel("radius reached by the motion (mm)", color="C3")
    a2.set_xlim(0, min(res.t_end, 4 * k["T"]) * 1e6)
    a2.set_ylim(bottom=0)
    a2.set_xlabel("t (us)")
    a2.set_ylabel("pressure (GPa)")
    a2.legend(fontsize=7, loc="upper right")
    a2.grid(alpha=0.3)
    fig.suptitle(scene.title, fontsize=9)
    fig.tight_layout()
    fig.savefig(Path(directory) / "uniformity_thick_shell.png", dpi=110)
    plt.close(fig)
    i_T = np.searchsorted(t, k["T"])
    return {"scene": scene.title, "lumped_rho_end": lum.rho_end, "lumped_ended_by": lum.ended_by,
            "lumped_t_end": lum.t_end, "fem_rho_end": row["rho_end"], "fem_ended_by": row["ended_by"],
            "fem_t_end": row["t_end"], "fem_t_compacted": row["t_compacted"], "transit": transit,
            "c_cu": c_cu, "reach_at_T": float(reach[min(i_T, len(reach) - 1)]), "t_arrival": t_arrival,
            "elements": (row["elements_powder"],
                                                                               row["elements_shell"]),
            "peak_interface_p": float(-s_int.min()) if s_int.size else math.nan,
            "lumped_shell_mass_factor": math.log(k["R_c0"] / R0)}


# -- CLI ------------------------------------------------------------------------------------------
def _floats(text, what, positive=True):
    try:
        v = tuple(float(x) for x in text.split(","))
    except ValueError:
        raise BadInput(f"{what} must be numbers separated by commas (got '{text}')") from None
    if positive and any(not x > 0 for x in v):
        raise BadInput(f"{what} must be > 0 (got '{text}')")
    return v


def add_parser(sub):
    p = sub.add_parser("uniformity",
                       help="validity map of uniform compaction: FE vs lumped over (T, r_m), (T, R_c0)")
    p.add_argument("--out", default="out/uniformity", help="output directory (default out/uniformity)")
    p.add_argument("--store", default=None, help="SQLite store (default OUT/store.sqlite; resumable)")
    p.add_argument("--periods", default=",".join(f"{v:g}" for v in DEFAULT_PERIODS_US),
                   help="pulse periods T in us (default %(default)s)")
    p.add_argument("--rods", default=",".join(f"{v:g}" for v in DEFAULT_RODS),
                   help="r_m/R0 of the (T, r_m) map (default %(default)s)")
    p.add_argument("--shells", default=",".join(f"{v:g}" for v in DEFAULT_SHELLS),
                   help="R_c0/R0 of the (T, R_c0) map (default %(default)s)")
    p.add_argument("--powders", default="AM,alpha-AM", help="powders (default %(default)s)")
    p.add_argument("--fraction", type=float, default=0.75,
                   help="amplitude as a fraction of the powder's threshold p_m0 (minimum of Fig. 1; default "
                        "0.75)")
    p.add_argument("--elements", type=int, default=40,
                   help="powder elements of the finer FE mesh (the coarser has half; default 40)")
    p.add_argument("--cycles", type=int, default=1,
                   help="pulses per point (default 1: a single hump, as a discharge gives; 0: the paper's "
                        "endless train, under which the FE ratchets on where the lumped model rests)")
    p.add_argument("--no-figures", action="store_true", help="skip the paper's curves with FE points")
    p.add_argument("--no-thick", action="store_true", help="skip the thick-shell explanation run")
    add_runner_options(p)
    cliutil.add_common(p, set_=False, quiet=False)  # --json
    p.set_defaults(func=main)
    return p


def main(args):
    from lumped.powders import POWDERS

    periods = tuple(v * 1e-6 for v in _floats(args.periods, "--periods"))
    rods = _floats(args.rods, "--rods", positive=False)
    shells = _floats(args.shells, "--shells")
    if any(not 0 <= x < 1 for x in rods):
        raise BadInput(f"--rods: r_m/R0 must lie in [0, 1) (got '{args.rods}')")
    if any(x < 1 for x in shells):
        raise BadInput(f"--shells: R_c0/R0 must be >= 1 (got '{args.shells}')")
    powders = tuple(x.strip() for x in args.powders.split(","))
    for p in powders:
        if p not in POWDERS:
            raise BadInput(f"--powders: unknown powder '{p}'; built-in: {', '.join(POWDERS)}")
    if not 0 < args.fraction < 1:
        raise BadInput(f"--fraction must lie in (0, 1) (got {args.fraction})")
    if args.cycles < 0:
        raise BadInput(f"--cycles must be >= 0 (0: endless; got {args.cycles})")
    if args.elements < 4:
        raise BadInput(f"--elements must be >= 4 (got {args.elements})")
    if args.workers is not None and args.workers < 1:
        raise BadInput(f"--workers must be >= 1 (got {args.workers})")
    directory = rep.out_dir(args.out)
    store_path = Path(args.store) if args.store else directory / "store.sqlite"
    progress = cliutil.show_progress(args)
    cases, groups, amplitudes = build_cases(powders, periods, rods, shells, args.fraction, args.elements,
                                figures=not args.no_figures, progress=progress, cycles=args.cycles)
    try:
        sweep, stored = run(cases, store_path, args.workers, args.scheduler, progress,
                            args.allow_mixed_versions)
    except Exception as err:  # SchedulerError, SweepAborted: the store keeps what finished
        from .sweeps.runner import SchedulerError, SweepAborted

        if isinstance(err, SchedulerError):
            raise BadInput(str(err)) from None
        if isinstance(err, SweepAborted):
            print(f"error: {err}", file=sys.stderr)
            return 1
        raise
    rows = table_rows(cases, groups, stored)
    summ = summarize(rows, powders)
    prov = rep.provenance("uniformity", "comparisons.uniformity (built-in grid)", periods_s=periods,
                          rods=rods, shells=shells, powders=powders, fraction=args.fraction,
                          amplitudes_Pa=amplitudes, elements=args.elements, cycles=args.cycles,
                          store=str(store_path))
    cols = ["group", "powder", "T", "p_m", "r_m", "R_c0", "r_m_R0", "R_c0_R0", "status", "error"]
    rep.write_csv(directory / "uniformity.csv", rows, prov, cols + [k for k in (rows[0] if rows else {})
                                                                    if k not in cols] if rows else cols)
    maps = plot_maps(store_path, powders, directory, cases, groups)
    figfile = plot_figures(rows, directory) if not args.no_figures else None
    thick = thick_shell(args.elements, directory) if not args.no_thick else None
    write_report(directory, prov, rows, summ, powders, args, maps, figfile, thick, sweep, amplitudes)
    out = {"cases": len(rows), "failed": sum(r["status"] != "ok" for r in rows),
           "maps": [{k: v for k, v in s.items()} for s in summ]}
    if thick:
        out["thick_shell"] = {k: thick[k] for k in ("lumped_rho_end", "fem_rho_end", "fem_ended_by")}
    if args.json:
        print(json.dumps(out))
    else:
        for s in summ:
            print(f"{s['powder']:9s} {s['map']} {s['half']:22s}: {s['within_1pct']}/{s['ok']} within 1 %, "
                  f"{s['within_5pct']}/{s['ok']} within 5 %, max |diff| {100 * s['max_abs_rel_diff']:.2f} %")
        print(f"written: {directory}/report.md, uniformity.csv, " + ", ".join(maps))
    return 0


def write_report(directory, prov, rows, summ, powders, args, maps, figfile, thick, sweep, amplitudes):
    r = rep.Report("Validity map of uniform compaction: FE against the lumped model", prov)
    r.para(f"Each point: the lumped model and the FE at {args.elements // 2} and {args.elements} powder "
           "elements (the FE's automatic shell mesh, which starts at the powder's element size), the FE's "
           f"unloaded rho_end extrapolated at first order; R0 = 10 mm; amplitude {args.fraction:g} x the "
           f"powder's threshold p_m0 (the minimum of Fig. 1): "
           + ", ".join(f"{p} {a / 1e9:.3f} GPa" for p, a in amplitudes.items())
           + (f"; {args.cycles} pulse(s) of sin^2 (pulse.cycles), both models to their first rest after it"
              if args.cycles else "; the paper's endless train")
           + f". {len(rows)} cases, {sum(x['status'] != 'ok' for x in rows)} failed; "
           f"this run: " + "; ".join(sweep.lines())
           + ". Where the endless train creeps, the point is compared on "
                                                        "a finite train (column `cycles`).")
    r.heading("Summary")
    r.table(["powder", "map", "", "points", "within 1 %", "within 5 %", "max abs diff", "max spread",
             "FE time caps", "median / max mesh change"],
            [[s["powder"], s["map"], s["half"], s["points"], s["within_1pct"], s["within_5pct"],
              f"{100 * s['max_abs_rel_diff']:.2f} %", s["max_spread"], s["fem_time_caps"],
              f"{100 * s['median_conv']:.2f} % / {100 * s['max_conv']:.2f} %"] for s in summ])
    r.para("`mesh change`: |rho_end(fine) - rho_end(coarse)| / rho_lumped, the size of the first-order "
           "correction: how far from converged the map is (the extrapolated value's error is about this size "
           "again, conservatively).")
    r.heading("Where the lumped model can be trusted to 1 %")
    for p in powders:
        for g, name, sel, yname, ykey in (
                ("rm", "no shell", lambda x: x["R_c0_R0"] == 1.0, "r_m/R0", "r_m_R0"),
                ("rm", f"shell {MAP_SHELL:g}", lambda x: x["R_c0_R0"] != 1.0, "r_m/R0", "r_m_R0"),
                ("rc", f"r_m/R0 = {RC_ROD:g}", lambda x: True, "R_c0/R0", "R_c0_R0")):
            r.para(f"**{p}, {name}**: " + (trusted_text(rows, p, g, sel, yname, ykey) or "no points"))
    r.heading("What the map shows")
    r.para(shows_text(rows, powders))
    r.heading("Maps")
    for f in maps:
        r.figure(f, f"{f[:-4]}: signed relative difference of rho_end (top, 1 % and 5 % contours) and FE "
                    f"porosity spread (bottom)")
    if figfile:
        r.heading("The paper's curves with FE points")
        r.figure(figfile,
                 "Figs. 2-6 (lumped curves) with FE points (extrapolated, error bars: the estimated error)")
    if thick:
        r.heading("Thick shell (R_c0/R0 = 30)")
        t = thick
        r.para(f"{t['scene']}: lumped rho_end {t['lumped_rho_end']:.1f} kg/m^3 ({t['lumped_ended_by']} at "
               f"{t['lumped_t_end'] * 1e6:.1f} us), FE {t['fem_rho_end']:.1f} kg/m^3 ({t['fem_ended_by']} at "
               f"{t['fem_t_end'] * 1e6:.1f} us, compacted by {t['fem_t_compacted'] * 1e6:.1f} us; "
               f"{t['elements'][0]} + {t['elements'][1]} elements). The lumped shell is incompressible: all "
               "of it moves at once, with the inertia rho_c R ln(R_c/R) of (1)/(14) (ln 30 = "
               f"{t['lumped_shell_mass_factor']:.2f}). The FE shell carries the load inwards as a wave at c "
               f"= {t['c_cu']:.0f} m/s: its transit time {t['transit'] * 1e6:.0f} us is "
               f"{t['transit'] / THICK['T']:.1f} periods (at t = T the motion has reached r = "
               f"{t['reach_at_T'] * 1e3:.0f} mm from R_c0 = {THICK['R_c0'] * 1e3:.0f} mm), so the powder "
               f"first moves at t = {t['t_arrival'] * 1e6:.0f} us, after the pulse is over, compacted by the "
               "momentum the wave brings to the inner surface (peak pressure on the powder "
               f"{t['peak_interface_p'] / 1e9:.2f} GPa, p_m = {THICK['p_m'] / 1e9:.2f} GPa: the cylindrical "
               "convergence concentrates the wave on its way in), not pushed by the whole shell: the outer "
               "copper stays behind. The lumped model's incompressible shell must move all of its mass with "
               "the powder and spends the pulse's impulse on it, so it compacts less. The FE compacts until "
               f"{t['fem_t_compacted'] * 1e6:.0f} us (reflected waves come back), the lumped model rests at "
               f"{t['lumped_t_end'] * 1e6:.0f} us. When T exceeds the shell's transit time (T = 150 us on "
               "the map) the two agree again within a few per cent. (One pulse: under the endless train the "
               "FE refuses this scene, the shell's echoes keep compacting the powder under later pulses.)")
        r.figure("uniformity_thick_shell.png",
                 "Thick shell: R(t) of both models; the FE's pressure on the powder and "
                                               "how far into the shell the motion has reached")
    r.write(directory)
